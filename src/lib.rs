//! siloflow: a discrete-element simulator of granular flow in silos, after the paper in
//! `shared/seeds` (its eq. 1-26 and Table 1). One source builds the 2-D and the 3-D engine
//! (the crates `siloflow2d` and `siloflow3d`, the second with `cfg(dim3)`); the `siloflow`
//! binary picks one from a scenario's `dimension`.
//!
//! Layers, from the bottom (docs/architecture.md shows the data flow):
//! - [`math`]: dimension aliases (rapier/parry style), SIMD lanes, a seeded generator;
//! - [`parallel`]: the thread team whose threads live across steps, and the balance of its cuts;
//! - [`contact`]: the contact law (normal, tangential, damping sub-models), written once;
//! - [`pairs`]: the neighbour list and the pair kernel; [`walls`]: wall shapes and contacts;
//! - [`integrate`]: the time integrators; [`engine`]: the world and its step;
//! - [`config`]: scenario files; [`scene`]: a scene built from one, its processes, run loop
//!   and guard; [`measure`]: pressure, arches, flow rate; [`io`]: snapshots, summaries and the
//!   recorder (the only part that knows Rerun, feature `rerun`);
//! - [`app`]: the command line, the benchmarks and the validation studies.
#![warn(missing_docs)]

pub mod app;
pub mod config;
pub mod contact;
pub mod engine;
pub mod integrate;
pub mod io;
pub mod math;
pub mod measure;
pub mod pairs;
pub mod parallel;
pub mod scene;
pub mod walls;
