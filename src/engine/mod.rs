//! The world: particles, walls, contact laws, neighbour list and integrator, and the step.
//!
//! One [`World::step`] is, in order:
//! 1. velocity Verlet only: kick and drift every particle (parallel over particles);
//! 2. a neighbour-list rebuild if any particle moved more than half the skin (or particles
//!    were flagged for removal, which are compacted away first);
//! 3. the pair loop ([`crate::pairs::kernel`]): every listed pair's contact force (paper
//!    eq. 4-10), the list cut into fixed parts that each sum their pairs' forces per particle;
//! 4. the particle loop: add the parts' sums in part order, the wall contacts (eq. 11-17)
//!    and gravity, then the integrator's update (eq. 25-26 or Verlet), parallel over particles.
//!
//! The step takes no lock, allocates nothing once the buffers are warm, and gives bitwise the
//! same result on any number of threads (see [`crate::parallel`]): the loops run on the world's
//! [`Team`], whose threads live across steps. A step that leaves its last pass to the next
//! ([`World::step_deferring_kick`]) runs 1 and 3 as one job on the team
//! ([`World::kick_drift_and_pairs`]): a thread done with its kick-drift makes the pair parts
//! that read only its own particles while the others finish theirs, and undoes them where 2 is
//! due.

//!
//! The world's step is spread over this module's files: [`step`] (the step schedules and the
//! passes), [`jobs`] (steps made in one job by threads that wait only for what they read),
//! [`masks`] (which walls a particle may touch), [`scan`] (the guard's sums), [`state`] (saved
//! states); the views of the particle arrays the passes run over are in [`drift`], [`update`]
//! and [`sums`], and those of the pair and wall loops in [`crate::pairs::view`] and
//! [`crate::walls::contacts`].

pub mod drift;
pub mod jobs;
pub mod masks;
pub mod particles;
pub mod scan;
pub mod state;
pub mod step;
pub mod sums;
#[cfg(all(test, not(dim3)))]
mod tests;
pub mod update;

pub use state::WorldState;

use crate::contact::ContactLaw;
use crate::engine::particles::{Particles, MAX_WALL_CONTACTS};
use crate::integrate::Integrator;
use crate::math::{AngVector, Real, Tangent, Vector};
use crate::pairs::grid::NeighbourList;
use crate::pairs::kernel::PairSum;
use crate::parallel::balance::Balance;
use crate::parallel::{SharedMut, Team};
use crate::walls::contacts::flag_crossing;
use crate::walls::forces::{WallForce, WallLog};
use crate::walls::Walls;
use jobs::Meeting;
use masks::WallRef;
use std::ops::Range;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

/// The first wall crossing of the run ([`World::crossing`]): a particle whose centre went
/// through the middle of a wall segment between two steps (tunnelling, a time step too large
/// for the contacts). Written by the wall contacts of any thread with one compare-and-swap,
/// and only when a crossing happens, so the step takes no lock: 0 while none, else
/// `(id + 1) << 32 | wall`.
#[derive(Debug, Default)]
pub(crate) struct CrossingFlag([AtomicU64; 1]);

impl Clone for CrossingFlag {
    fn clone(&self) -> Self {
        CrossingFlag([AtomicU64::new(self.0[0].load(Ordering::Relaxed))])
    }
}

/// A wall crossing found by the wall contacts ([`World::crossing`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Crossing {
    /// Id of the particle.
    pub id: u32,
    /// Index of the wall it went through.
    pub wall: usize,
}

/// Particles per block of the particle loop's passes (sums, walls, update): a block's
/// sums (24 bytes each) stay in the first-level cache between its passes.
pub(crate) const UPDATE_BLOCK: usize = 256;

/// The simulated system.
#[derive(Clone, Debug)]
pub struct World {
    /// Particle state.
    pub particles: Particles,
    /// Wall segments.
    pub walls: Walls,
    /// Neighbour list and pair contact history.
    pub nl: NeighbourList,
    /// Particle-particle contact law (Table 1, first column).
    pub pp: ContactLaw,
    /// Particle-wall contact law (Table 1, second column).
    pub pw: ContactLaw,
    /// Gravitational acceleration (m/s^2).
    pub gravity: Vector,
    /// Time step (s).
    pub dt: Real,
    /// Time integration scheme.
    pub integrator: Integrator,
    /// Simulated time (s).
    pub time: Real,
    /// Steps taken.
    pub steps: u64,
    /// Threads that run the step's loops (see [`World::set_threads`]); one by default.
    pub team: Arc<Team>,
    /// Below this many particles the step's loops run on the calling thread alone: the team's
    /// hand-offs cost more than they share (a few beans run several times slower on 2 threads
    /// than on 1; about 1,500 break even). Checked at every rebuild.
    pub parallel_min_particles: usize,
    /// Record every particle-wall force of the step in [`World::wall_forces`].
    pub record_wall_forces: bool,
    /// Keep each pair's force in [`NeighbourList::force`] (for the force network view); off, the
    /// step skips those stores and the list's forces are stale.
    pub record_pair_forces: bool,
    /// The pair kernel's SIMD path by name (`crate::pairs::kernel::named`: "off", "avx2",
    /// "avx512"), or `None` for the one `SILOFLOW_SIMD` or the CPU gives; every path gives the
    /// same values (`bench kernels` times each).
    pub simd: Option<&'static str>,
    /// Per particle slot, the wall forces of the last step (when recorded).
    pub wall_forces: Vec<[WallForce; MAX_WALL_CONTACTS]>,
    /// Per thread, its wall forces of each step of the last job of several steps
    /// ([`World::run_deferring`]), kept when they are recorded ([`World::record_wall_forces`])
    /// for [`World::logged_step`], so that the wall pressure is binned step by step as after
    /// single steps.
    wall_logs: Vec<WallLog>,
    /// A rebuild is due before the next force evaluation.
    pub needs_rebuild: bool,
    /// Per particle slot, the walls it may touch before the next rebuild (bit w = wall w):
    /// walls within r + skin at the last rebuild, plus every moving wall. Wall contacts are
    /// evaluated only for these (most particles have none).
    pub wall_mask: Vec<u64>,
    /// Slots whose wall mask is not empty (the only ones with wall forces).
    wall_candidates: Vec<u32>,
    /// Per particle id, its distance from the static walls where its mask was last computed
    /// ([`World::update_wall_mask`]).
    wall_refs: Vec<WallRef>,
    /// The walls (ends, moving) the distances are for.
    walls_at_mask: Vec<(crate::walls::Shape, bool)>,
    /// Per listed pair, the dashpot coefficient the integrator applies (N s/m), from the
    /// pair's reduced mass; recomputed at rebuilds and when the law, dt or scheme change.
    pair_eta: Vec<Real>,
    /// Per listed pair, `(r_i + r_j)^2` (m^2) ([`kernel::reach2`]), with the dashpot
    /// coefficients.
    pair_reach2: Vec<Real>,
    pairs_prepared_for: Option<(ContactLaw, Real, Integrator, u64)>,
    /// Per pair part and particle slot, the summed pair forces (N) and torques (N m) of the
    /// last evaluation: part `q` covers slots `q n .. (q + 1) n` (see [`PAIR_PARTS`]).
    acc: Vec<PairSum>,
    /// Per pair part, the particle slots its pairs touch (only these sums are kept).
    part_slots: Vec<std::ops::Range<usize>>,
    /// Lowest particle centre height (m, along `UP`) after the last position update, so that removal
    /// below the outlet scans the particles only when one is low enough.
    lowest_y: Real,
    /// Per span of the team's particle loops (one per thread), its lowest height (m).
    span_low: Vec<Real>,
    /// The cut of the pair parts (and with them of the particles) among the team's threads,
    /// moved by their measured times ([`Balance`]).
    balance: Balance,
    forces_valid: bool,
    two_step_started: bool,
    /// Per span, whether a particle moved more than half the skin.
    span_flags: Vec<bool>,
    /// The last step's last pass (forces added up, second half-kick), when it was left to the
    /// next kick-drift ([`World::step_deferring_kick`]).
    pending_kick: Option<PendingKick>,
    /// Per particle slot, the force (N) and torque (N m) of its wall contacts at the last
    /// evaluation (eq. 11-17); set for the particles that may touch a wall (the
    /// [`World::wall_candidates`]), meaningless for the others.
    wall_f: Vec<Vector>,
    wall_t: Vec<AngVector>,
    /// Every pair sum in [`World::acc`] is zero: the last ones were added up (which zeroes
    /// them), so the pair loop need not zero its bands first.
    acc_zero: bool,
    /// Zero the bands before every pair loop all the same (for the test of `acc_zero`).
    #[cfg(test)]
    always_zero_bands: bool,
    /// The springs (m) of the pair parts a thread made ahead of the rebuild decision
    /// ([`World::kick_drift_and_pairs`]), per pair, to restore them when a rebuild is due.
    ahead_springs: Vec<Tangent>,
    /// Their rolling springs (N m), with rolling resistance (else empty).
    ahead_rolls: Vec<AngVector>,
    /// The threads' progress in a job of several steps ([`World::run_deferring`]).
    meeting: Meeting,
    /// The first wall crossing the wall contacts found ([`World::crossing`]).
    crossing: CrossingFlag,
    /// Make every part that can be made ahead of the rebuild decision ahead of it, whatever
    /// the other threads' progress (for the tests of [`World::kick_drift_and_pairs`]).
    #[cfg(test)]
    always_ahead: bool,
}

/// A velocity-Verlet step's last pass, left for the next step's kick-drift to make in its own
/// pass over the particles ([`World::step_deferring_kick`]): the forces added up (the pair
/// parts' sums and the wall contacts, eq. 3) and the second half-kick v += (F / m + g) dt / 2.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct PendingKick {
    /// The particles of that step: the slots `0..n` (particles added since have none due).
    pub(crate) n: usize,
    /// Its time step (s).
    pub(crate) dt: Real,
    /// Its gravity (m/s^2).
    pub(crate) gravity: Vector,
}

impl World {
    /// A world with the given contents; the neighbour list is built on the first step.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        particles: Particles,
        walls: Walls,
        pp: ContactLaw,
        pw: ContactLaw,
        gravity: Vector,
        dt: Real,
        integrator: Integrator,
        skin: Real,
    ) -> Self {
        World {
            particles,
            walls,
            nl: NeighbourList::new(skin),
            pp,
            pw,
            gravity,
            dt,
            integrator,
            time: 0.0,
            steps: 0,
            team: Arc::new(Team::new(1)),
            parallel_min_particles: 2000,
            record_wall_forces: false,
            record_pair_forces: false,
            simd: None,
            wall_forces: Vec::new(),
            wall_logs: Vec::new(),
            needs_rebuild: true,
            wall_mask: Vec::new(),
            wall_refs: Vec::new(),
            walls_at_mask: Vec::new(),
            wall_candidates: Vec::new(),
            pair_eta: Vec::new(),
            pair_reach2: Vec::new(),
            pairs_prepared_for: None,
            lowest_y: Real::NEG_INFINITY,
            span_low: Vec::new(),
            balance: Balance::new(1),
            acc: Vec::new(),
            part_slots: Vec::new(),
            forces_valid: false,
            two_step_started: false,
            span_flags: Vec::new(),
            pending_kick: None,
            wall_f: Vec::new(),
            wall_t: Vec::new(),
            acc_zero: true,
            #[cfg(test)]
            always_zero_bands: false,
            ahead_springs: Vec::new(),
            ahead_rolls: Vec::new(),
            meeting: Meeting::default(),
            crossing: CrossingFlag::default(),
            #[cfg(test)]
            always_ahead: false,
        }
    }

    /// Runs the step's loops on `threads` threads (a new team; 1 runs them on the caller).
    pub fn set_threads(&mut self, threads: usize) {
        if self.team.size() != threads.max(1) {
            self.team = Arc::new(Team::new(threads));
        }
        self.team
            .set_serial(self.particles.len() < self.parallel_min_particles);
    }

    /// Marks the particle in `slot` for removal; it is compacted away before the next step's
    /// force evaluation.
    pub fn remove_particle(&mut self, slot: usize) {
        self.particles.remove[slot] = true;
        self.needs_rebuild = true;
    }

    /// Schedules a rebuild after particles were added (new particles start with zero force).
    pub fn mark_changed(&mut self) {
        self.needs_rebuild = true;
        self.lowest_y = Real::NEG_INFINITY;
    }

    /// A lower bound on the particles' centre heights (m, along [`crate::math::UP`]: y in
    /// 2-D, z in 3-D): exact after a step, minus infinity when unknown (particles were added
    /// or moved by hand since).
    pub fn lowest_y(&self) -> Real {
        self.lowest_y
    }

    /// The first particle whose centre went through the middle of a wall between two steps
    /// (velocity Verlet schemes), if any: tunnelling, which a time step too large for the
    /// contacts causes. Found by the wall contacts of the step it happens in (the centre before
    /// the drift, `x - v dt`, and after it lie on either side of the segment, and the path
    /// crosses it between its ends); the run guard stops the run on it.
    pub fn crossing(&self) -> Option<Crossing> {
        let v = self.crossing.0[0].load(Ordering::Relaxed);
        (v != 0).then(|| Crossing {
            id: ((v >> 32) - 1) as u32,
            wall: (v & 0xffff_ffff) as usize,
        })
    }

    /// Records a wall crossing found elsewhere (a particle outside the silo below the top of
    /// its walls: it went through one), unless one is recorded already.
    pub fn flag_crossing(&self, c: Crossing) {
        flag_crossing(&self.crossing.0[0], c.id, c.wall);
    }

    /// The balance sized for the team (even cuts after a change of its size).
    pub(crate) fn size_balance(&mut self) {
        if self.balance.threads() != self.team.size() {
            self.balance = Balance::new(self.team.size());
        }
    }

    /// Runs `f(slots)` on the team, thread `t` on its slots of the `n` particles
    /// ([`Balance::slots`]), writing entry `t` of the span results; its time counts to its
    /// clock.
    pub(crate) fn particle_job<F>(&mut self, n: usize, f: F)
    where
        F: Fn(Range<usize>) -> (bool, Real) + Sync,
    {
        self.size_balance();
        let threads = self.team.size();
        self.span_flags.resize(threads, false);
        self.span_low.resize(threads, 0.0);
        let flags = SharedMut::new(&mut self.span_flags);
        let low = SharedMut::new(&mut self.span_low);
        let clocks = SharedMut::new(&mut self.balance.clocks);
        let (b, starts) = (&self.balance, &self.part_slots);
        self.team.run(&|t| {
            let start = std::time::Instant::now();
            let (moved, lowest) = f(b.slots(t, n, starts));
            // SAFETY: entry t of each belongs to thread t alone.
            unsafe {
                flags.range(t..t + 1)[0] = moved;
                low.range(t..t + 1)[0] = lowest;
                clocks.range(t..t + 1)[0].busy += start.elapsed().as_secs_f64();
            }
        });
    }

    /// Whether the last particle job flagged a particle that moved more than half the skin.
    pub(crate) fn span_moved(&self) -> bool {
        self.span_flags[..self.team.size()].iter().any(|&m| m)
    }

    pub(crate) fn gather_lowest(&mut self) {
        self.lowest_y = self.span_low[..self.team.size()]
            .iter()
            .fold(Real::INFINITY, |a, &b| a.min(b));
    }

    /// Slots of the particles that may touch a wall before the next rebuild (their wall mask
    /// is not empty), in slot order.
    pub fn wall_candidates(&self) -> &[u32] {
        &self.wall_candidates
    }

    /// The wall forces of the last step ([`World::record_wall_forces`]) of the particles that
    /// may touch a wall; every other particle has none.
    pub fn wall_force_records(&self) -> impl Iterator<Item = &[WallForce; MAX_WALL_CONTACTS]> {
        let ok = self.wall_forces.len() == self.particles.len()
            && self.wall_mask.len() == self.particles.len();
        let all = if ok { 0 } else { self.wall_forces.len() };
        self.wall_candidates
            .iter()
            .filter(move |_| ok)
            .map(|&i| &self.wall_forces[i as usize])
            .chain(self.wall_forces[..all].iter())
    }

    /// The steps of the last [`World::run_deferring`] whose wall forces were logged
    /// ([`World::record_wall_forces`]): its steps made in one job (not one made by the caller
    /// after it, nor single steps).
    pub fn logged_steps(&self) -> usize {
        self.wall_logs.first().map_or(0, |l| l.ends.len())
    }

    /// The wall forces of logged step `s` ([`World::logged_steps`]), in slot order: the
    /// records [`World::wall_force_records`] gave after that step, without the empty ones.
    pub fn logged_step(&self, s: usize) -> impl Iterator<Item = &WallForce> {
        self.wall_logs.iter().flat_map(move |l| {
            let start = if s == 0 { 0 } else { l.ends[s - 1] };
            l.forces[start..l.ends[s]].iter()
        })
    }

    /// Gravitational potential energy (J), zero at the origin.
    pub fn potential_energy(&self) -> Real {
        let p = &self.particles;
        (0..p.len())
            .map(|i| -p.mass[i] * self.gravity.dot(&p.pos[i]))
            .sum()
    }

    /// Number of pairs currently touching (overlap > 0).
    pub fn contact_count(&self) -> usize {
        let p = &self.particles;
        (0..self.nl.len())
            .filter(|&k| {
                let (i, j) = (self.nl.first[k] as usize, self.nl.second[k] as usize);
                (p.pos[i] - p.pos[j]).norm() < p.radius[i] + p.radius[j]
            })
            .count()
    }
}

/// The entries of the ascending slot list `list` that lie in `r` (a sub-slice).
pub(crate) fn slots_in(list: &[u32], r: Range<usize>) -> &[u32] {
    &list[list.partition_point(|&i| (i as usize) < r.start)
        ..list.partition_point(|&i| (i as usize) < r.end)]
}
