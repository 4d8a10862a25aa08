//! Wall-force records: the force each particle-wall contact exerts, kept for the wall pressure.

use crate::engine::particles::MAX_WALL_CONTACTS;
use crate::math::{Real, Vector, ZERO};

/// One particle-wall contact force, kept for wall-pressure measurements.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WallForce {
    /// Wall index, or `u32::MAX` for an empty entry.
    pub wall: u32,
    /// Position of the contact along the wall from its end `a` (m).
    pub s: Real,
    /// Force the particle exerts on the wall (N), the negative of the force on the particle.
    pub force: Vector,
    /// Its component into the wall (N), eq. 13 (positive when pushing).
    pub normal: Real,
    /// Its component along the wall, from a towards b (N), eq. 14.
    pub shear: Real,
}

impl WallForce {
    /// The entries of a particle's records that hold a contact (the others follow them).
    pub fn live(rec: &[WallForce; MAX_WALL_CONTACTS]) -> impl Iterator<Item = &WallForce> {
        rec.iter().take_while(|r| r.wall != u32::MAX)
    }

    /// An empty entry.
    pub const NONE: WallForce = WallForce {
        wall: u32::MAX,
        s: 0.0,
        force: ZERO,
        normal: 0.0,
        shear: 0.0,
    };
}

/// One thread's wall forces in the steps of a job of several steps ([`World::run_deferring`]
/// with [`World::record_wall_forces`]): the records of its slots' wall contacts, step after step,
/// and where each step ends.
#[derive(Clone, Debug, Default)]
pub(crate) struct WallLog {
    pub(crate) forces: Vec<WallForce>,
    /// Per step made, the end of its records in `forces`.
    pub(crate) ends: Vec<usize>,
}
