//! What leaves the simulation: the snapshots sent over the channel ([`snapshot`]), the run's
//! summary ([`summary`]), the beans' colours ([`colours`], shared by the recorder and the PNG
//! figures), the mid-plane slice of a 3-D scene ([`slice`]) and the recorder thread that writes them to Rerun ([`recorder`], with its default
//! layout in [`blueprint`]; feature `rerun`, the only code that knows Rerun).

#[cfg(feature = "rerun")]
pub mod blueprint;
pub mod colours;
#[cfg(feature = "rerun")]
pub mod recorder;
pub mod slice;
pub mod snapshot;
pub mod summary;
