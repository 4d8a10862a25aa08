//! The application layer: the command line ([`cli`]), the benchmarks ([`bench`]) and the
//! validation studies ([`validate`]). Nothing below depends on it.

#[cfg(not(dim3))]
pub mod bench;
pub mod cli;
#[cfg(not(dim3))]
pub mod validate;

pub use cli::main;
