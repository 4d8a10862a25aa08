//! The application layer: the command line ([`cli`]), the benchmarks ([`bench`],
//! [`work_precision`]), the validation studies ([`validate`], its poured Janssen column
//! [`janssen`]), parameter sweeps ([`sweep`]) and PNG figures
//! ([`figure`]). Nothing below depends on it.
//!
//! The benchmarks, studies, sweeps and figures are the 2-D crate's only (the poured Janssen
//! column and the kernel timings, [`kernels`], build in both): a sweep runs its points as child processes of the `siloflow`
//! binary, which picks each point's engine itself.

#[cfg(not(dim3))]
pub mod bench;
pub mod cli;
#[cfg(not(dim3))]
pub mod figure;
pub mod janssen;
pub mod kernels;
#[cfg(not(dim3))]
pub mod sweep;
#[cfg(not(dim3))]
pub mod validate;
#[cfg(not(dim3))]
pub mod work_precision;

pub use cli::main;
