//! Discharge below the outlet: particles falling below the removal height are counted and
//! removed, and in constant mass-flow mode put back at the top (keeping size and stratum).

use crate::config::DischargeMode;
use crate::engine::particles::{MassModel, ParticleInit};
use crate::engine::World;
use crate::math::rng::Rng;
use crate::math::{ang_zero, Real, Vector, UP};
use crate::scene::inflow::{find_free_spot, Band};
use crate::scene::process::{Process, RunLog};

/// Discharge below the outlet: particles falling below `y_remove` are counted and removed, and in
/// constant mass-flow mode queued to re-enter at the top (keeping size and stratum).
pub struct Outflow {
    /// Removal height (m, along `UP`: below the outlet plane).
    pub y_remove: Real,
    /// Varied or constant mass flow.
    pub mode: DischargeMode,
    /// Top band where particles re-enter (constant mode).
    pub band: Band,
    /// Density and mass model of re-entering particles.
    pub density: Real,
    /// Mass model.
    pub mass_model: MassModel,
    queue: Vec<(Real, u16, u8)>,
    rng: Rng,
}

impl Outflow {
    /// A discharge process.
    pub fn new(
        y_remove: Real,
        mode: DischargeMode,
        band: Band,
        density: Real,
        mass_model: MassModel,
        seed: u64,
    ) -> Self {
        Outflow {
            y_remove,
            mode,
            band,
            density,
            mass_model,
            queue: Vec::new(),
            rng: Rng::new(seed ^ 0x5EED),
        }
    }
}

impl Process for Outflow {
    /// Quiet while no bean waits to re-enter and none falls below the removal depth.
    fn quiet_below(&self, _w: &World) -> Option<Real> {
        self.queue.is_empty().then_some(self.y_remove)
    }
    fn before_step(&mut self, w: &mut World, log: &mut RunLog) {
        if self.queue.is_empty() {
            return;
        }
        let mut added = false;
        let mut k = 0;
        while k < self.queue.len() {
            let (r, class, stratum) = self.queue[k];
            match find_free_spot(&w.particles, &w.walls, r, &self.band, &mut self.rng) {
                Some(pos) => {
                    let slot = w.particles.len();
                    w.particles.push(
                        &ParticleInit {
                            radius: r,
                            pos,
                            vel: Vector::zeros(),
                            omega: ang_zero(),
                            class,
                        },
                        self.density,
                        self.mass_model,
                    );
                    w.particles.stratum[slot] = stratum;
                    log.reinserted += 1;
                    added = true;
                    self.queue.swap_remove(k);
                }
                None => {
                    log.insert_retries += 1;
                    k += 1;
                }
            }
        }
        if added {
            w.mark_changed();
        }
    }

    fn after_step(&mut self, w: &mut World, log: &mut RunLog) {
        if w.lowest_y() >= self.y_remove {
            return; // nobody is low enough: skip the scan
        }
        for i in 0..w.particles.len() {
            if w.particles.pos[i][UP] < self.y_remove && !w.particles.remove[i] {
                if w.time >= 0.0 && self.mode != DischargeMode::Closed {
                    log.discharged += 1;
                    log.discharged_mass += w.particles.mass[i];
                } else {
                    log.escaped += 1;
                }
                if self.mode == DischargeMode::Constant {
                    self.queue.push((
                        w.particles.radius[i],
                        w.particles.class[i],
                        w.particles.stratum[i],
                    ));
                }
                w.remove_particle(i);
            }
        }
    }
    fn save(&self) -> serde_json::Value {
        serde_json::json!({ "queue": self.queue, "rng": self.rng })
    }
    fn load(&mut self, v: &serde_json::Value) -> Result<(), String> {
        self.queue = serde_json::from_value(v["queue"].clone()).map_err(|e| e.to_string())?;
        self.rng = serde_json::from_value(v["rng"].clone()).map_err(|e| e.to_string())?;
        Ok(())
    }
}
