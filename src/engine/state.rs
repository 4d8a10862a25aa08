//! Saved states of the world: everything needed to continue it bitwise.

use super::update::UpdateView;
use super::{CrossingFlag, World};
use crate::contact::ContactLaw;
use crate::engine::particles::{Particles, MAX_WALL_CONTACTS};
use crate::math::Real;
use crate::parallel::SharedMut;
use crate::walls::forces::WallForce;

/// A world's saved state.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct WorldState {
    /// Particles, with their wall springs.
    pub particles: Particles,
    /// Which walls are active.
    pub walls_active: Vec<bool>,
    /// Neighbour list with the pair springs.
    pub nl: crate::pairs::grid::NeighbourState,
    /// Current particle-particle law (the settling one while settling).
    pub pp: ContactLaw,
    /// Current particle-wall law.
    pub pw: ContactLaw,
    /// Time step (s).
    pub dt: Real,
    /// Time (s).
    pub time: Real,
    /// Steps taken.
    pub steps: u64,
    /// Rebuild due.
    pub needs_rebuild: bool,
    /// Forces of the current state are known.
    pub forces_valid: bool,
    /// Two-step scheme started.
    pub two_step_started: bool,
}

impl World {
    /// Everything needed to continue this world bitwise (see [`crate::scene::SavedState`]).
    pub fn export(&self) -> WorldState {
        let mut particles = self.particles.clone();
        if let Some(k) = self.pending_kick {
            // The state as after `World::step`: the pass due, made as `complete_kick` makes it.
            let n = k.n.min(particles.len());
            let sums = self.sums_read(SharedMut::read_only(&self.acc), false);
            let mut u = UpdateView::over(&mut particles, sums, self.integrator, k.dt, k.gravity);
            u.kick = true;
            // SAFETY: the views write only the copy, and read the world's sums.
            unsafe { u.run(0..n) };
        }
        WorldState {
            particles,
            walls_active: self.walls.list.iter().map(|w| w.active).collect(),
            nl: self.nl.export(),
            pp: self.pp,
            pw: self.pw,
            dt: self.dt,
            time: self.time,
            steps: self.steps,
            needs_rebuild: self.needs_rebuild,
            forces_valid: self.forces_valid,
            two_step_started: self.two_step_started,
        }
    }

    /// Restores a state from [`World::export`] into a world built from the same scenario.
    pub fn import(&mut self, s: WorldState) -> Result<(), String> {
        if s.walls_active.len() != self.walls.len() {
            return Err(format!(
                "the saved state has {} walls, the scenario {}: it was saved from another scene",
                s.walls_active.len(),
                self.walls.len()
            ));
        }
        for (w, a) in self.walls.list.iter_mut().zip(&s.walls_active) {
            w.active = *a;
        }
        let (l, n) = (&s.nl, s.particles.len());
        let m = l.first.len();
        let wall_rolls = s.particles.wall_rolls.len();
        if l.second.len() != m
            || l.spring.len() != m
            || !(l.roll.is_empty() || l.roll.len() == m)
            || !(wall_rolls == 0 || wall_rolls == n)
            || l.first.iter().chain(&l.second).any(|&i| i as usize >= n)
        {
            return Err(
                "the saved state's neighbour list does not match its particles (the file is \
                 damaged or was edited): save the state again"
                    .into(),
            );
        }
        self.particles = s.particles;
        self.nl.import(s.nl, &mut self.particles);
        self.pp = s.pp;
        self.pw = s.pw;
        self.dt = s.dt;
        self.time = s.time;
        self.steps = s.steps;
        self.needs_rebuild = s.needs_rebuild;
        self.forces_valid = s.forces_valid;
        self.two_step_started = s.two_step_started;
        self.lowest_y = Real::NEG_INFINITY;
        self.pairs_prepared_for = None;
        self.pending_kick = None;
        self.crossing = CrossingFlag::default();
        let n = self.particles.len();
        self.span_flags.resize(self.team.size(), false);
        if self.record_wall_forces {
            self.wall_forces
                .resize(n, [WallForce::NONE; MAX_WALL_CONTACTS]);
        }
        // The masks of the saved state's last rebuild, from the positions at that build (every
        // one computed: the particles' wall springs are the state's).
        self.wall_refs.clear();
        let pos = std::mem::replace(&mut self.particles.pos, self.particles.pos_at_build.clone());
        self.update_wall_mask();
        self.particles.pos = pos;
        Ok(())
    }
}
