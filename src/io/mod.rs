//! What leaves the simulation: the snapshots sent over the channel ([`snapshot`]), the run's
//! summary ([`summary`]) and the recorder thread that writes them to Rerun ([`recorder`],
//! feature `rerun`, the only code that knows Rerun).

#[cfg(feature = "rerun")]
pub mod recorder;
pub mod snapshot;
pub mod summary;
