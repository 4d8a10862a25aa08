//! Strata: when the discharge starts, particles are coloured in horizontal layers of two
//! alternating colours (the paper's shaded strata, Fig. 6 and 8) and keep their colour, so the
//! recording shows the interfaces turning into a V and the zig-zag flow.

use crate::engine::World;
use crate::math::{Real, UP};
use crate::scene::process::{Process, RunLog};

/// Stratum of a particle at height `y` (m) for layers of `layer_height` (m): 1 or 2.
pub fn stratum_of(y: Real, layer_height: Real) -> u8 {
    1 + ((y / layer_height).floor().rem_euclid(2.0)) as u8
}

/// Colours the particles by height at t = 0.
pub struct Strata {
    /// Layer height (m).
    pub layer_height: Real,
    done: bool,
}

impl Strata {
    /// Strata of the given layer height (m).
    pub fn new(layer_height: Real) -> Self {
        Strata {
            layer_height,
            done: false,
        }
    }
}

impl Process for Strata {
    fn quiet_below(&self, _w: &World) -> Option<Real> {
        self.done.then_some(Real::NEG_INFINITY)
    }
    fn before_step(&mut self, w: &mut World, log: &mut RunLog) {
        if !self.done && w.time >= -0.5 * w.dt {
            for i in 0..w.particles.len() {
                w.particles.stratum[i] = stratum_of(w.particles.pos[i][UP], self.layer_height);
            }
            self.done = true;
            log.events.push((
                w.time,
                format!("strata coloured: layers of {} m", self.layer_height),
            ));
        }
    }
    fn save(&self) -> serde_json::Value {
        serde_json::json!(self.done)
    }
    fn load(&mut self, v: &serde_json::Value) -> Result<(), String> {
        self.done = v.as_bool().ok_or("strata state")?;
        Ok(())
    }
}

#[cfg(all(test, not(dim3)))]
mod tests {
    use super::*;

    #[test]
    fn alternating_layers() {
        assert_eq!(stratum_of(0.01, 0.05), 1);
        assert_eq!(stratum_of(0.06, 0.05), 2);
        assert_eq!(stratum_of(0.11, 0.05), 1);
        assert_eq!(stratum_of(-0.01, 0.05), 2);
    }
}
