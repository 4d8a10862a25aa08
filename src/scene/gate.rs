//! The gate across the outlet, open from t = 0.

use crate::engine::World;
use crate::math::Real;
use crate::scene::process::{Process, RunLog};

/// The gate across the outlet opens at t = 0.
pub struct Gate {
    /// Index of the gate wall.
    pub wall: usize,
}

impl Process for Gate {
    fn quiet_below(&self, w: &World) -> Option<Real> {
        (!w.walls.list[self.wall].active).then_some(Real::NEG_INFINITY)
    }
    fn before_step(&mut self, w: &mut World, log: &mut RunLog) {
        if w.walls.list[self.wall].active && w.time >= -0.5 * w.dt {
            w.walls.list[self.wall].active = false;
            log.events
                .push((w.time, "gate opened: discharge starts".into()));
        }
    }
}
