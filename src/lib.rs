//! siloflow: a discrete-element simulator of granular flow in silos (2-D now, 3-D from the
//! same source later), after the paper in `shared/seeds` (its eq. 1-26 and Table 1).
//!
//! The engine ([`world`] and the modules it uses) knows nothing of Rerun; the recorder thread
//! (feature `rerun`) is the only part that does.
#![warn(missing_docs)]

pub mod arch;
pub mod balance;
pub mod bench;
pub mod boundary;
pub mod check;
pub mod cli;
pub mod contact;
pub mod driver;
pub mod fill;
pub mod grid;
pub mod inflow;
pub mod integrator;
pub mod math;
pub mod pair_kernel;
pub mod parallel;
pub mod particles;
pub mod placement;
pub mod pressure;
#[cfg(feature = "rerun")]
pub mod recorder;
pub mod scenario;
pub mod silo;
pub mod snapshot;
pub mod strata;
pub mod summary;
pub mod validate;
pub mod walls;
pub mod world;
