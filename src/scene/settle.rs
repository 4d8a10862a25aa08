//! Settling: a lattice fill relaxes under its settling damping until t = 0.

use crate::contact::ContactLaw;
use crate::engine::World;
use crate::math::Real;
use crate::scene::process::{Process, RunLog};

/// Settling: the fill relaxes under a (usually stronger) settling damping until t = 0, then the
/// production contact laws are restored.
pub struct Settle {
    /// Production particle-particle law.
    pub pp: ContactLaw,
    /// Production particle-wall law.
    pub pw: ContactLaw,
    pub(crate) done: bool,
}

impl Process for Settle {
    fn quiet_below(&self, _w: &World) -> Option<Real> {
        self.done.then_some(Real::NEG_INFINITY)
    }
    fn before_step(&mut self, w: &mut World, log: &mut RunLog) {
        if !self.done && w.time >= -0.5 * w.dt {
            w.pp = self.pp;
            w.pw = self.pw;
            self.done = true;
            log.events
                .push((w.time, "fill settled: production damping on".into()));
        }
    }
}
