//! The step schedules of [`World`]: the plain step, the step that leaves its last pass to the
//! next kick-drift, the rebuild, the pair loop with the wall contacts and the particle loop.

use super::drift::DriftView;
use super::sums::Sums;
use super::update::UpdateView;
use super::{PendingKick, World};
use crate::engine::particles::MAX_WALL_CONTACTS;
use crate::math::{ang_zero, Vector};
use crate::pairs::kernel::{self, PairSum, PAIR_PARTS};
use crate::pairs::view::PairView;
use crate::parallel::SharedMut;
use crate::walls::contacts::WallView;
use crate::walls::forces::WallForce;

impl World {
    /// Compacts removed particles away and rebuilds the neighbour list. Returns how many
    /// particles were removed.
    pub fn rebuild(&mut self) -> usize {
        // The build reorders the particles: a pass still due is made first.
        self.complete_kick();
        if !self.acc_zero {
            // Sums never added up (the pair loop alone was called): the new bands may cover
            // them.
            self.acc.fill(PairSum::zero());
            self.acc_zero = true;
        }
        self.nl.save_history(&self.particles);
        let removed = self.particles.compact();
        self.team
            .set_serial(self.particles.len() < self.parallel_min_particles);
        self.nl.build_on(&mut self.particles, &self.team);
        let n = self.particles.len();
        if self.record_wall_forces {
            self.wall_forces
                .resize(n, [WallForce::NONE; MAX_WALL_CONTACTS]);
        }
        self.span_flags.resize(self.team.size(), false);
        self.update_wall_mask();
        self.needs_rebuild = false;
        removed
    }

    /// Advances the world by one time step `dt`. Returns the number of particles removed by
    /// compaction during this step.
    pub fn step(&mut self) -> usize {
        self.step_with(false)
    }

    /// [`World::step`], except that with velocity Verlet the step's last pass over the
    /// particles is left due: adding up each particle's forces (the pair parts' sums and its
    /// wall contacts, eq. 3) and the second half-kick v += (F / m + g) dt / 2. The next step's
    /// kick-drift makes them in its own pass, the same operations in the same order, so the run
    /// is bitwise the one of [`World::step`], with one pass over the particles (and one
    /// hand-off between the threads) fewer per step. The wall contacts themselves are made with
    /// the pair loop, in the step.
    ///
    /// Until the next step the velocities are then the half-step ones and the particles'
    /// forces and torques stale (those of the last step not deferred: the kick-drift adds the
    /// forces up into a block buffer and does not store them); positions, wall springs, wall
    /// forces and everything else are final: call it only when nothing reads or changes velocities or
    /// forces before the next step, or call [`World::complete_kick`] first. [`World::export`]
    /// and [`World::rebuild`] make a due pass themselves; a particle added meanwhile has none.
    pub fn step_deferring_kick(&mut self) -> usize {
        self.step_with(true)
    }

    /// Makes the pass left due by [`World::step_deferring_kick`] (on the team): the forces and
    /// velocities are then those at the end of the last step, as after [`World::step`].
    pub fn complete_kick(&mut self) {
        let Some(k) = self.pending_kick.take() else {
            return;
        };
        let n = k.n.min(self.particles.len());
        let mut u = self.update_view(false);
        (u.kick, u.g, u.dt) = (true, k.gravity, k.dt);
        // SAFETY: the shares are disjoint; nothing else runs meanwhile.
        self.particle_job(n, |r| unsafe { u.run(r) });
        self.acc_zero = true;
    }

    /// Whether the last step left its last pass due ([`World::step_deferring_kick`]): the
    /// velocities are then the half-step ones, and the forces not yet added up.
    pub fn kick_pending(&self) -> bool {
        self.pending_kick.is_some()
    }

    pub(crate) fn step_with(&mut self, defer_kick: bool) -> usize {
        let mut removed = 0;
        // Whether the one job made this step's forces already.
        let mut forces_made = false;
        if self.integrator.is_verlet() {
            if !self.forces_valid {
                removed += self.rebuild();
                self.evaluate_forces(false, false);
            }
            if defer_kick && !self.needs_rebuild {
                match self.kick_drift_and_pairs() {
                    Some(true) => {
                        self.leave_kick_due();
                        forces_made = true;
                    }
                    // The kick-drift is made and a rebuild due: as below.
                    Some(false) => {}
                    None => self.kick_drift(),
                }
            } else {
                self.kick_drift();
            }
        } else {
            self.complete_kick();
        }
        if !forces_made {
            if self.needs_rebuild {
                removed += self.rebuild();
            }
            self.evaluate_forces(true, defer_kick);
        }
        self.time += self.dt;
        self.steps += 1;
        removed
    }

    /// Verlet first half over all particles, flagging a rebuild when one moved too far; makes
    /// the last step's last pass (forces added up, second half-kick) first where it was left
    /// due.
    pub fn kick_drift(&mut self) {
        let n = self.particles.len();
        let consumes = self.pending_kick.is_some();
        let d = self.drift_view();
        // SAFETY: the shares are disjoint.
        self.particle_job(n, |r| unsafe { d.run(r) });
        self.needs_rebuild |= self.span_moved();
        if consumes {
            self.acc_zero = true;
        }
        self.gather_lowest();
    }

    /// The kick-drift's view of the particles, taking the pass due (if any).
    pub(crate) fn drift_view(&mut self) -> DriftView {
        let due = self.pending_kick.take();
        let sums_of = self.sums_view();
        let p = &mut self.particles;
        DriftView {
            x: SharedMut::new(&mut p.pos),
            v: SharedMut::new(&mut p.vel),
            rot: SharedMut::new(&mut p.rot),
            om: SharedMut::new(&mut p.omega),
            f: SharedMut::new(&mut p.force),
            t: SharedMut::new(&mut p.torque),
            im: SharedMut::new(&mut p.inv_mass),
            ii: SharedMut::new(&mut p.inv_inertia),
            xb: SharedMut::new(&mut p.pos_at_build),
            sums_of,
            due,
            g: self.gravity,
            dt: self.dt,
            half_skin2: (0.5 * self.nl.skin).powi(2),
        }
    }

    /// Pair loop (with the wall contacts), then the particle loop (the forces added up,
    /// gravity, the integrator's update when `update` is set), or with `defer_kick` (velocity
    /// Verlet) the particle loop left due ([`World::step_deferring_kick`]).
    pub(crate) fn evaluate_forces(&mut self, update: bool, defer_kick: bool) {
        self.pair_forces();
        if update && defer_kick && self.integrator.is_verlet() {
            self.leave_kick_due();
        } else {
            self.particle_passes(update);
            self.forces_valid = true;
        }
    }

    /// After the pair loop of a step that leaves its last pass due: the sums and the kick are
    /// made by the next step's kick-drift.
    pub(crate) fn leave_kick_due(&mut self) {
        self.pending_kick = Some(PendingKick {
            n: self.particles.len(),
            dt: self.dt,
            gravity: self.gravity,
        });
        self.forces_valid = true;
    }

    /// Once per neighbour list (and again when the law, dt or the scheme change): the per-pair
    /// dashpot coefficients, the check that every listed slot is a live particle (the pair
    /// kernels' precondition), and the band of slots each part of the list touches.
    pub(crate) fn prepare_pairs(&mut self) {
        // The pairs' rolling springs, kept while the law has rolling resistance.
        self.nl.set_rolling(self.pp.has_rolling());
        let key = (self.pp, self.dt, self.integrator, self.nl.builds);
        if self.pairs_prepared_for == Some(key) && self.pair_eta.len() == self.nl.len() {
            return;
        }
        let p = &self.particles;
        let (n, m) = (p.len(), self.nl.len());
        self.pair_eta.clear();
        self.pair_eta.resize(m, 0.0);
        self.pair_reach2.clear();
        self.pair_reach2.resize(m, 0.0);
        let out = SharedMut::new(&mut self.pair_eta);
        let reach = SharedMut::new(&mut self.pair_reach2);
        let (first, second) = (&self.nl.first, &self.nl.second);
        let (integ, pp, dt) = (self.integrator, self.pp, self.dt);
        // Per part, in one pass on the team: the coefficients, the kernels' precondition (every
        // slot is a live particle) and the band of slots the part touches.
        let mut parts = [(true, 0usize, 0usize); PAIR_PARTS];
        let found = SharedMut::new(&mut parts);
        self.team.for_each_index(PAIR_PARTS, |q| {
            let r = q * m / PAIR_PARTS..(q + 1) * m / PAIR_PARTS;
            // SAFETY: parts cover disjoint pair ranges; entry q belongs to part q alone.
            let (out, reach, found) = unsafe {
                (
                    out.range(r.clone()),
                    reach.range(r.clone()),
                    &mut found.range(q..q + 1)[0],
                )
            };
            let (f, s) = (&first[r.clone()], &second[r]);
            let ok = crate::pairs::kernel::check_slots(f, s, n, 0, n);
            if ok {
                for (((e, r2), &i), &j) in out.iter_mut().zip(reach).zip(f).zip(s) {
                    let (i, j) = (i as usize, j as usize);
                    let (mi, mj) = (p.mass[i], p.mass[j]);
                    let m_eff = mi * mj / (mi + mj);
                    *e = integ.effective_eta(pp.eta(m_eff), m_eff, dt);
                    *r2 = kernel::reach2(p.radius[i], p.radius[j]);
                }
            }
            let lo = f.iter().copied().min().unwrap_or(0) as usize;
            let hi = s.iter().copied().max().map_or(0, |j| j as usize + 1);
            *found = (ok, lo, hi.max(lo));
        });
        assert!(
            parts.iter().all(|&(ok, _, _)| ok),
            "the neighbour list does not match the particles (rebuild after changing them)"
        );
        self.part_slots.clear();
        self.part_slots
            .extend(parts.iter().map(|&(_, lo, hi)| lo..hi));
        self.pairs_prepared_for = Some(key);
    }

    /// Contact force of every listed pair (paper eq. 4-10), summed per particle.
    ///
    /// The list is cut into [`PAIR_PARTS`] fixed parts; each part adds its pairs, in pair
    /// order, into its own per-particle sums, and the particle loop adds the parts in part
    /// order. The cut depends only on the list, so the sums are bitwise the same on any number
    /// of threads, and no thread waits on another's particles.
    ///
    /// Each thread then takes the wall contacts (eq. 11-17) of the particles of its span that
    /// may touch a wall, into the world's per-particle wall forces: they read what the pair
    /// loop reads, and so need no loop of their own.
    pub fn pair_forces(&mut self) {
        // (A pass still due reads the sums this overwrites.)
        self.complete_kick();
        self.prepare_pair_outputs();
        self.prepare_particle_loop();
        self.size_balance();
        let n = self.particles.len();
        let pv = self.pair_view();
        let wv = self.wall_view();
        self.acc_zero = false;
        let clocks = SharedMut::new(&mut self.balance.clocks);
        let (b, starts) = (&self.balance, &self.part_slots);
        self.team.run(&|t| {
            let start = std::time::Instant::now();
            for q in b.parts(t) {
                // SAFETY: parts write disjoint ranges; nothing writes the inputs meanwhile.
                unsafe { pv.part(q) }
            }
            // SAFETY: the threads' slots are disjoint.
            unsafe { wv.run(b.slots(t, n, starts)) }
            // SAFETY: clock t belongs to thread t alone.
            unsafe { clocks.range(t..t + 1)[0].busy += start.elapsed().as_secs_f64() };
        });
        self.balance.step_done();
    }

    /// The wall contacts alone ([`World::pair_forces`] makes them too), for the kernel
    /// benchmark.
    pub fn wall_contact_pass(&mut self) {
        self.prepare_particle_loop();
        let n = self.particles.len();
        let wv = self.wall_view();
        self.team.for_each_span(n, |_, r| {
            // SAFETY: the spans are disjoint.
            unsafe { wv.run(r) }
        });
    }

    /// The wall contacts' view.
    pub(crate) fn wall_view(&mut self) -> WallView {
        let p = &mut self.particles;
        WallView {
            x: SharedMut::new(&mut p.pos),
            v: SharedMut::new(&mut p.vel),
            om: SharedMut::new(&mut p.omega),
            radius: SharedMut::new(&mut p.radius),
            mass: SharedMut::new(&mut p.mass),
            ws: SharedMut::new(&mut p.wall_springs),
            wr: SharedMut::new(&mut p.wall_rolls),
            wf: SharedMut::new(&mut self.wall_forces),
            wall_f: SharedMut::new(&mut self.wall_f),
            wall_t: SharedMut::new(&mut self.wall_t),
            walls: SharedMut::new(&mut self.walls.list),
            wall_mask: SharedMut::new(&mut self.wall_mask),
            wall_candidates: SharedMut::new(&mut self.wall_candidates),
            id: SharedMut::new(&mut p.id),
            crossing: SharedMut::read_only(&self.crossing.0),
            law: self.pw,
            integ: self.integrator,
            dt: self.dt,
            record: self.record_wall_forces,
        }
    }

    /// Before the pair loop: the per-list preparation and the outputs' sizes.
    pub(crate) fn prepare_pair_outputs(&mut self) {
        self.prepare_pairs();
        let m = self.nl.len();
        if self.record_pair_forces && self.nl.force.len() != m {
            self.nl.force.clear();
            self.nl.force.resize(m, Vector::zeros());
        }
        self.acc
            .resize(PAIR_PARTS * self.particles.len(), PairSum::zero());
    }

    /// The pair loop's view (after [`World::prepare_pair_outputs`]).
    pub(crate) fn pair_view(&mut self) -> PairView {
        let p = &mut self.particles;
        PairView {
            kernel: match self.simd {
                Some(name) => kernel::named(name, self.pp.has_rolling()),
                None => kernel::for_this_cpu(self.pp.has_rolling()),
            },
            law: self.pp,
            dt: self.dt,
            pos: SharedMut::new(&mut p.pos),
            vel: SharedMut::new(&mut p.vel),
            omega: SharedMut::new(&mut p.omega),
            radius: SharedMut::new(&mut p.radius),
            first: SharedMut::new(&mut self.nl.first),
            second: SharedMut::new(&mut self.nl.second),
            eta: SharedMut::new(&mut self.pair_eta),
            reach2: SharedMut::new(&mut self.pair_reach2),
            spring: SharedMut::new(&mut self.nl.spring),
            roll: SharedMut::new(&mut self.nl.roll),
            force: SharedMut::new(&mut self.nl.force),
            acc: SharedMut::new(&mut self.acc),
            part_slots: SharedMut::new(&mut self.part_slots),
            part_near: self.nl.part_near(),
            record: self.record_pair_forces,
            zeroed: self.acc_zero && !self.always_zero(),
        }
    }

    /// Gathers forces per particle, adds walls and gravity, and updates the state.
    pub fn particle_loop(&mut self, update: bool) {
        self.particle_passes(update);
    }

    /// The particle loop: the forces added up (the pair sums and the wall contacts of the last
    /// pair loop, [`World::pair_forces`]), and the integrator's update when `update`.
    pub(crate) fn particle_passes(&mut self, update: bool) {
        if self.pending_kick.is_some() {
            // The pass left due is this loop with the kick, on the sums it would read (adding
            // them up again would find them zeroed, and the pass would stay due): made instead.
            self.complete_kick();
            return;
        }
        let n = self.particles.len();
        self.prepare_particle_loop();
        let u = self.update_view(update);
        let integ = u.integ;
        // SAFETY: the shares are disjoint; each touches only its own slots.
        self.particle_job(n, |r| unsafe { u.run(r) });
        self.acc_zero = true;
        if update && integ.two_step() {
            self.gather_lowest();
            self.two_step_started = true;
            self.needs_rebuild |= self.span_moved();
        }
    }

    /// Before the particle loop: the buffers it needs, sized for the particles.
    pub(crate) fn prepare_particle_loop(&mut self) {
        let n = self.particles.len();
        // The wall contacts' rolling springs, kept while the law has rolling resistance.
        self.particles.set_wall_rolling(self.pw.has_rolling());
        if self.wall_mask.len() != n {
            self.update_wall_mask();
        }
        self.span_flags.resize(self.team.size(), false);
        self.span_low.resize(self.team.size(), 0.0);
        if self.record_wall_forces && self.wall_forces.len() != n {
            self.wall_forces
                .resize(n, [WallForce::NONE; MAX_WALL_CONTACTS]);
        }
        if self.acc.len() != PAIR_PARTS * n {
            // No pair evaluation for these particles yet (particles added): no pair force.
            self.acc.clear();
            self.acc.resize(PAIR_PARTS * n, PairSum::zero());
        }
        if self.part_slots.len() != PAIR_PARTS || self.part_slots.iter().any(|r| r.end > n) {
            self.part_slots = vec![0..0; PAIR_PARTS];
        }
        if self.wall_f.len() != n {
            self.wall_f.resize(n, Vector::zeros());
            self.wall_t.resize(n, ang_zero());
        }
    }

    /// The particle loop's view (after [`World::prepare_particle_loop`]).
    pub(crate) fn update_view(&mut self, update: bool) -> UpdateView {
        let integ = self.integrator;
        let sums_of = self.sums_view();
        let mut u = UpdateView::over(&mut self.particles, sums_of, integ, self.dt, self.gravity);
        u.first_two_step = !self.two_step_started;
        u.half_skin2 = (0.5 * self.nl.skin).powi(2);
        (u.kick, u.two_step) = (update && integ.is_verlet(), update && !integ.is_verlet());
        u
    }

    /// The last evaluation's forces as the pair loop left them, consumed (zeroed) as they
    /// are added up.
    pub(crate) fn sums_view(&mut self) -> Sums {
        let acc = SharedMut::new(&mut self.acc);
        self.sums_read(acc, true)
    }

    /// [`World::sums_view`] with the sums' view given: only `acc` is ever written through.
    pub(crate) fn sums_read(&self, acc: SharedMut<PairSum>, clear: bool) -> Sums {
        Sums {
            acc,
            clear,
            part_slots: SharedMut::read_only(&self.part_slots),
            wall_candidates: SharedMut::read_only(&self.wall_candidates),
            wall_mask: SharedMut::read_only(&self.wall_mask),
            wall_f: SharedMut::read_only(&self.wall_f),
            wall_t: SharedMut::read_only(&self.wall_t),
        }
    }
}
