//! The run guard: a blow-up, a runaway overlap, energy that grows with no input, or a bean
//! through a wall stop the run with their true cause.

use crate::engine::World;
use crate::math::{Real, Vector};
use crate::scene::process::RunLog;

use super::Scene;

/// Energy watch of the guard: with no particle added or removed and static walls, the total
/// mechanical energy (kinetic + gravitational + elastic) of a dissipative system cannot grow.
/// Growth beyond 5 % of the kinetic plus elastic energy on three checks in a row, or a jump by
/// more than half the previous kinetic plus elastic energy at once, stops the run.
#[derive(Debug, Default)]
pub struct EnergyGuard {
    last: Option<(Real, (usize, usize, usize, usize))>,
    last_kinetic_elastic: Option<Real>,
    strikes: u32,
}

impl EnergyGuard {
    /// Checks one frame whose elastic energy is `el` (J); returns the reason to stop, if any.
    pub fn check(&mut self, w: &World, log: &RunLog, el: Real) -> Option<String> {
        if w.walls.list.iter().any(|wl| wl.vel != Vector::zeros()) {
            return None;
        }
        let key = (
            w.particles.len(),
            log.inserted,
            log.reinserted,
            log.discharged,
        );
        let ke = w.particles.kinetic_energy();
        let e = ke + el + w.potential_energy();
        let mut out = None;
        if let (Some((e0, k0)), true) = (self.last, self.last_kinetic_elastic.is_some()) {
            let kel0 = self.last_kinetic_elastic.unwrap_or(0.0);
            if k0 == key && e - e0 > 0.5 * kel0 + 1e-9 {
                return Some(format!(
                    "step {}: the total energy jumped with no input, from {e0:.6e} J to {e:.6e} J (t = {:.6} s): the integrator is unstable at this dt",
                    w.steps, w.time
                ));
            }
        }
        self.last_kinetic_elastic = Some(ke + el);
        if let Some((e0, k0)) = self.last {
            if k0 == key && e > e0 + 0.05 * (ke + el) + 1e-12 {
                self.strikes += 1;
                if self.strikes >= 3 {
                    out = Some(format!(
                        "step {}: the total energy grew with no input, from {e0:.6e} J to {e:.6e} J over three frames (t = {:.6} s): the integrator is unstable at this dt",
                        w.steps, w.time
                    ));
                }
            } else {
                self.strikes = 0;
            }
        }
        self.last = Some((e, key));
        out
    }
}

/// Beans that went through a wall or the closed gate between two steps (tunnelling: the time
/// step is too large for the contacts), if any. Beans that leave through an open boundary are
/// not this: they are removed with a warning ([`crate::scene::boundary`]).
pub fn escape_check(scene: &Scene) -> Option<String> {
    let w = &scene.world;
    if let Some(c) = w.crossing() {
        let wall = w.walls.list.get(c.wall).map_or("?", |wl| wl.name.as_str());
        let at =
            w.nl.slot_of(c.id)
                .filter(|&s| s < w.particles.len() && w.particles.id[s] == c.id)
                .or_else(|| w.particles.id.iter().position(|&id| id == c.id))
                .map(|s| {
                    let x = w.particles.pos[s];
                    format!(" (now at {} m)", crate::math::show(&x, 4))
                })
                .unwrap_or_default();
        return Some(format!(
            "step {}: particle {}{at} went through the wall \"{wall}\" between two steps, by t = {:.6} s: tunnelling, the time step is too large for the contacts (or the contact too soft for the impact): run `siloflow check` for the stable dt and lower `time.dt_s`",
            w.steps, c.id, w.time
        ));
    }
    if scene.log.escaped > 0 {
        return Some(format!(
            "step {}: {} particle(s) went through the closed gate (t = {:.6} s): tunnelling, the time step is too large for the contacts: run `siloflow check` for the stable dt and lower `time.dt_s`",
            scene.world.steps, scene.log.escaped, scene.world.time
        ));
    }
    None
}

/// The whole run guard: [`guard`], the [`EnergyGuard`] and [`escape_check`] together.
#[derive(Debug)]
pub struct Guard {
    /// Largest overlap / radius accepted.
    pub max_overlap_ratio: Real,
    energy: EnergyGuard,
}

impl Guard {
    /// A guard accepting overlaps up to `max_overlap_ratio` of a radius.
    pub fn new(max_overlap_ratio: Real) -> Self {
        Guard {
            max_overlap_ratio,
            energy: EnergyGuard::default(),
        }
    }

    /// Checks the scene; `scan` is its current largest overlap / radius and elastic energy (J)
    /// ([`World::overlap_and_elastic_energy`]).
    pub fn check(&mut self, scene: &Scene, scan: (Real, Real)) -> Option<String> {
        let (overlap, elastic) = scan;
        // A bean through a wall first: it is the cause of the overlaps and energy that follow.
        escape_check(scene)
            .or_else(|| guard(&scene.world, self.max_overlap_ratio, overlap))
            .or_else(|| self.energy.check(&scene.world, &scene.log, elastic))
    }
}

/// The guard: a non-finite state or an overlap beyond `max_ratio` of a radius stops the run.
pub fn guard(w: &World, max_ratio: Real, overlap: Real) -> Option<String> {
    let p = &w.particles;
    for i in 0..p.len() {
        if !(p.pos[i].iter().all(|v| v.is_finite()) && p.vel[i].iter().all(|v| v.is_finite())) {
            return Some(format!(
                "step {}: particle {} has a non-finite position or velocity (t = {:.6} s); the time step is too large for the contact stiffness/damping: run `siloflow check` for the stable dt",
                w.steps, p.id[i], w.time
            ));
        }
    }
    if overlap > max_ratio {
        return Some(format!(
            "step {}: an overlap reached {:.2} of a particle radius (limit {:.2}) at t = {:.6} s: the contacts are too soft or the impact too fast for this dt",
            w.steps, overlap, max_ratio, w.time
        ));
    }
    None
}
