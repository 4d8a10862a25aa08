//! The world: particles, walls, contact laws, neighbour list and integrator, and the step.
//!
//! One [`World::step`] is, in order:
//! 1. velocity Verlet only: kick and drift every particle (parallel over particles);
//! 2. a neighbour-list rebuild if any particle moved more than half the skin (or particles
//!    were flagged for removal, which are compacted away first);
//! 3. the pair loop ([`crate::pair_kernel`]): every listed pair's contact force (paper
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

use crate::balance::Balance;
use crate::contact::{contact_force, ContactLaw};
use crate::grid::NeighbourList;
use crate::integrator::{self, Integrator, TwoStep, VerletRun};
use crate::math::{
    ang_cross, ang_zero, tangent_norm_squared, tangent_torque, tangent_zero, AngVector, Real,
    Tangent, Vector,
};
use crate::pair_kernel::{self, PairInput, PairOutput, PairSum, PAIR_PARTS};
use crate::parallel::{SharedMut, Team};
use crate::particles::{Particles, WallSpring, MAX_WALL_CONTACTS};
use crate::walls::{WallPart, Walls};
use std::ops::Range;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::Arc;

/// Adds one to its counter when dropped (also while unwinding).
struct Count<'a>(&'a AtomicUsize);

impl Drop for Count<'_> {
    fn drop(&mut self) {
        self.0.fetch_add(1, Ordering::Release);
    }
}

/// Spins until `done()` holds, and returns true; false as soon as `abort` is set. After
/// 200 us it yields the core at each look: with more threads than cores (`--threads 3` on two)
/// the thread waited for may need it (a pure spin made such a run 50 times slower).
fn spin_until(done: &dyn Fn() -> bool, abort: &AtomicBool) -> bool {
    let mut spins = 0u32;
    let mut since: Option<std::time::Instant> = None;
    while !done() {
        if abort.load(Ordering::Relaxed) {
            return false;
        }
        spins = spins.wrapping_add(1);
        if spins.is_multiple_of(256) {
            let t0 = *since.get_or_insert_with(std::time::Instant::now);
            if t0.elapsed() > std::time::Duration::from_micros(200) {
                std::thread::yield_now();
                continue;
            }
        }
        std::hint::spin_loop();
    }
    true
}

/// Where a particle's wall mask was last computed, for [`World::update_wall_mask`].
#[derive(Clone, Copy, Debug)]
struct WallRef {
    /// Its position then (m).
    x: Vector,
    /// A lower bound on its centre's distance from the static walls then (m).
    dist: Real,
    /// Its mask was not empty then (it may hold wall springs).
    cand: bool,
}

impl WallRef {
    /// Never computed (a bound no particle passes).
    fn unknown() -> Self {
        WallRef {
            x: Vector::zeros(),
            dist: Real::NEG_INFINITY,
            cand: true,
        }
    }
}

/// The first wall crossing of the run ([`World::crossing`]): a particle whose centre went
/// through the middle of a wall segment between two steps (tunnelling, a time step too large
/// for the contacts). Written by the wall contacts of any thread with one compare-and-swap,
/// and only when a crossing happens, so the step takes no lock: 0 while none, else
/// `(id + 1) << 32 | wall`.
#[derive(Debug, Default)]
struct CrossingFlag([AtomicU64; 1]);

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

/// Sets its flag when dropped while its thread unwinds from a panic.
struct AbortOnPanic<'a>(&'a AtomicBool);

impl Drop for AbortOnPanic<'_> {
    fn drop(&mut self) {
        if std::thread::panicking() {
            self.0.store(true, Ordering::Relaxed);
        }
    }
}

/// One thread's progress through the steps of one job of [`World::run_deferring`], on cache
/// lines of its own: written by that thread alone (plain stores, Release), read by the others.
#[repr(align(128))]
#[derive(Debug, Default)]
struct Progress {
    /// The last step of the job (counted from 1) whose kick-drift this thread has made.
    drifted: AtomicU64,
    /// The last step of the job whose pair parts that read particles of higher threads this
    /// thread has made (their next kick-drift waits for it).
    shared: AtomicU64,
    /// The last step of the job whose pair parts and wall contacts this thread has made.
    paired: AtomicU64,
    /// Per step parity: whether a particle of this thread's slots moved more than half the
    /// skin in that step's kick-drift, and the lowest centre height there (m, as bits). (A
    /// thread can be at most one step ahead of another's reading of these.)
    moved: [AtomicBool; 2],
    low: [AtomicU64; 2],
}

/// The threads' [`Progress`] (a clone starts afresh: it holds nothing between jobs).
#[derive(Debug, Default)]
struct Meeting(Vec<Progress>);

/// One thread's wall forces in the steps of a job of several steps ([`World::run_deferring`]
/// with [`World::record_wall_forces`]): the records of its slots' wall contacts, step after step,
/// and where each step ends.
#[derive(Clone, Debug, Default)]
struct WallLog {
    forces: Vec<WallForce>,
    /// Per step made, the end of its records in `forces`.
    ends: Vec<usize>,
}

impl Clone for Meeting {
    fn clone(&self) -> Self {
        Meeting((0..self.0.len()).map(|_| Progress::default()).collect())
    }
}

/// Fixed parts of the guard's scans ([`World::max_overlap_ratio`], [`World::elastic_energy`]):
/// they fix the order of the sums, so the result does not depend on the thread count.
const SCAN_PARTS: usize = 16;

/// Particles per block of the particle loop's passes (sums, walls, update): a block's
/// sums (24 bytes each) stay in the first-level cache between its passes.
const UPDATE_BLOCK: usize = 256;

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

    const NONE: WallForce = WallForce {
        wall: u32::MAX,
        s: 0.0,
        force: Vector::new(0.0, 0.0),
        normal: 0.0,
        shear: 0.0,
    };
}

/// A world's saved state.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct WorldState {
    /// Particles, with their wall springs.
    pub particles: Particles,
    /// Which walls are active.
    pub walls_active: Vec<bool>,
    /// Neighbour list with the pair springs.
    pub nl: crate::grid::NeighbourState,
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
    /// hand-offs cost more than they share (measured: 2 beans ran 4.5x slower on 2 threads than
    /// on 1, 1,500 beans broke even, 7,500 ran 1.8x faster). Checked at every rebuild.
    pub parallel_min_particles: usize,
    /// Record every particle-wall force of the step in [`World::wall_forces`].
    pub record_wall_forces: bool,
    /// Keep each pair's force in [`NeighbourList::force`] (for the force network view); off, the
    /// step skips those stores and the list's forces are stale.
    pub record_pair_forces: bool,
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
    walls_at_mask: Vec<(Vector, Vector, bool)>,
    /// Per listed pair, the dashpot coefficient the integrator applies (N s/m), from the
    /// pair's reduced mass; recomputed at rebuilds and when the law, dt or scheme change.
    pair_eta: Vec<Real>,
    /// Per listed pair, `(r_i + r_j)^2` (m^2) ([`pair_kernel::reach2`]), with the dashpot
    /// coefficients.
    pair_reach2: Vec<Real>,
    pairs_prepared_for: Option<(ContactLaw, Real, Integrator, u64)>,
    /// Per pair part and particle slot, the summed pair forces (N) and torques (N m) of the
    /// last evaluation: part `q` covers slots `q n .. (q + 1) n` (see [`PAIR_PARTS`]).
    acc: Vec<PairSum>,
    /// Per pair part, the particle slots its pairs touch (only these sums are kept).
    part_slots: Vec<std::ops::Range<usize>>,
    /// Lowest particle centre height y (m) after the last position update, so that removal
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
struct PendingKick {
    /// The particles of that step: the slots `0..n` (particles added since have none due).
    n: usize,
    /// Its time step (s).
    dt: Real,
    /// Its gravity (m/s^2).
    gravity: Vector,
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

    /// A lower bound on the particles' centre heights y (m): exact after a step, minus
    /// infinity when unknown (particles were added or moved by hand since).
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
    fn size_balance(&mut self) {
        if self.balance.threads() != self.team.size() {
            self.balance = Balance::new(self.team.size());
        }
    }

    /// Runs `f(slots)` on the team, thread `t` on its slots of the `n` particles
    /// ([`Balance::slots`]), writing entry `t` of the span results; its time counts to its
    /// clock.
    fn particle_job<F>(&mut self, n: usize, f: F)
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
    fn span_moved(&self) -> bool {
        self.span_flags[..self.team.size()].iter().any(|&m| m)
    }

    fn gather_lowest(&mut self) {
        self.lowest_y = self.span_low[..self.team.size()]
            .iter()
            .fold(Real::INFINITY, |a, &b| a.min(b));
    }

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

    /// Recomputes [`World::wall_mask`] (at rebuilds). With more than 64 walls every particle
    /// checks every wall.
    ///
    /// Most particles are far from every wall, and stay so from one rebuild to the next: each
    /// particle's distance from the static walls when its mask was last computed, and its
    /// position then, are kept (by id, [`WallRef`]); its distance now is at least that minus
    /// how far it moved since, however it got there (the triangle inequality), and where that
    /// is at least its radius plus the reach it can touch no static wall until the next
    /// rebuild: its mask is the moving walls' alone, as the test below would find (bit for bit:
    /// the bound is lowered by a picometre, far more than its rounding). Walls moved, added or
    /// set moving since make every particle's mask computed anew, and so does a state loaded.
    pub fn update_wall_mask(&mut self) {
        let p = &self.particles;
        let walls = &self.walls.list;
        let reach = self.nl.skin;
        self.wall_mask.clear();
        if walls.len() > 64 {
            self.wall_mask.resize(p.len(), u64::MAX);
            self.wall_candidates.clear();
            self.wall_candidates.extend(0..p.len() as u32);
            return;
        }
        let moving: u64 = walls
            .iter()
            .enumerate()
            .filter(|(_, w)| w.vel != Vector::zeros())
            .fold(0, |m, (i, _)| m | 1 << i);
        // The distances hold only for the walls they were computed for.
        let same_walls = self.walls_at_mask.len() == walls.len()
            && walls
                .iter()
                .zip(&self.walls_at_mask)
                .all(|(w, &(a, b, mv))| w.a == a && w.b == b && (w.vel != Vector::zeros()) == mv);
        if !same_walls {
            self.wall_refs.clear();
            self.walls_at_mask.clear();
            self.walls_at_mask
                .extend(walls.iter().map(|w| (w.a, w.b, w.vel != Vector::zeros())));
        }
        self.wall_refs
            .resize(p.next_id as usize, WallRef::unknown());
        let record = self.record_wall_forces && self.wall_forces.len() == p.len();
        self.wall_mask.resize(p.len(), 0);
        let out = SharedMut::new(&mut self.wall_mask);
        let refs = SharedMut::new(&mut self.wall_refs);
        let springs = SharedMut::new(&mut self.particles.wall_springs);
        let forces = SharedMut::new(&mut self.wall_forces);
        let p = &self.particles;
        self.team.for_each_chunk(p.len(), |_, r| {
            // SAFETY: chunk ranges are disjoint, and so are the ids of their particles.
            let out = unsafe { out.range(r.clone()) };
            for (m, i) in out.iter_mut().zip(r) {
                let (x, radius) = (p.pos[i], p.radius[i]);
                let reach_i = radius + reach;
                let rf = unsafe { &mut refs.range(p.id[i] as usize..p.id[i] as usize + 1)[0] };
                let far_off = rf.dist - (x - rf.x).norm() - 1e-12 >= reach_i;
                *m = moving;
                let mut check = rf.cand;
                if !far_off {
                    let mut dist_min = Real::INFINITY;
                    for (k, w) in walls.iter().enumerate() {
                        if moving & 1 << k != 0 {
                            continue;
                        }
                        // Outside the segment's box grown by the reach, it is out of reach (the
                        // common case: a cheap test before the exact one); its distance out of
                        // the box bounds its distance from the wall.
                        let (lo, hi) = (w.a.inf(&w.b), w.a.sup(&w.b));
                        let out_of_box = (0..x.len())
                            .map(|d| (lo[d] - x[d]).max(x[d] - hi[d]))
                            .fold(Real::NEG_INFINITY, Real::max);
                        let far =
                            (0..x.len()).any(|d| x[d] < lo[d] - reach_i || x[d] > hi[d] + reach_i);
                        if far {
                            dist_min = dist_min.min(out_of_box);
                            continue;
                        }
                        let dist = w.closest(&x).dist;
                        dist_min = dist_min.min(dist);
                        if dist < reach_i {
                            *m |= 1 << k;
                        }
                    }
                    (rf.x, rf.dist) = (x, dist_min);
                    check = true;
                }
                rf.cand = *m != 0;
                // A particle that can touch no wall until the next rebuild has no wall spring
                // and no wall force (only one that may have had them is looked at); the step
                // then skips it without touching either.
                if *m == 0 {
                    let s = unsafe { &mut springs.range(i..i + 1)[0] };
                    if check && s[0].wall != u32::MAX {
                        *s = [WallSpring::NONE; MAX_WALL_CONTACTS];
                    }
                    if record {
                        let f = unsafe { &mut forces.range(i..i + 1)[0] };
                        if f[0].wall != u32::MAX {
                            *f = [WallForce::NONE; MAX_WALL_CONTACTS];
                        }
                    }
                }
            }
        });
        self.wall_candidates.clear();
        self.wall_candidates.extend(
            self.wall_mask
                .iter()
                .enumerate()
                .filter(|(_, &m)| m != 0)
                .map(|(i, _)| i as u32),
        );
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

    fn step_with(&mut self, defer_kick: bool) -> usize {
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
    fn drift_view(&mut self) -> DriftView {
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
    fn evaluate_forces(&mut self, update: bool, defer_kick: bool) {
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
    fn leave_kick_due(&mut self) {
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
    fn prepare_pairs(&mut self) {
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
            let ok = crate::pair_kernel::check_slots(f, s, n, 0, n);
            if ok {
                for (((e, r2), &i), &j) in out.iter_mut().zip(reach).zip(f).zip(s) {
                    let (i, j) = (i as usize, j as usize);
                    let (mi, mj) = (p.mass[i], p.mass[j]);
                    let m_eff = mi * mj / (mi + mj);
                    *e = integ.effective_eta(pp.eta(m_eff), m_eff, dt);
                    *r2 = pair_kernel::reach2(p.radius[i], p.radius[j]);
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

    /// Whether the kick-drift and the pair loop can run in one job on the team (at least two
    /// threads, and the sums and wall contacts the kick-drift reads are those the last
    /// evaluation left: preparing the pair loop first changes none of them, no particle was
    /// added or removed since); if so, prepares the pair loop, the particle loop, the balance
    /// and the springs kept for parts made ahead.
    fn prepare_joint_job(&mut self) -> bool {
        let n = self.particles.len();
        let prepared = self.acc.len() == PAIR_PARTS * n
            && self.wall_mask.len() == n
            && self.wall_f.len() == n
            && self.part_slots.len() == PAIR_PARTS
            && self.part_slots.iter().all(|r| r.end <= n);
        if self.team.size() < 2 || !prepared {
            return false;
        }
        self.prepare_pair_outputs();
        self.prepare_particle_loop();
        self.size_balance();
        let m = self.nl.len();
        if self.ahead_springs.len() != m {
            self.ahead_springs.resize(m, tangent_zero());
        }
        true
    }

    /// [`World::kick_drift`] and [`World::pair_forces`] of a step that leaves its last pass
    /// due, in one job on the team instead of two, with the same results bit for bit.
    ///
    /// Between the two, every thread needs every other's kick-drift: a particle that moved more
    /// than half the skin means a rebuild before any pair force. With two jobs the thread whose
    /// kick-drift ends first waits for the others; the threads' shares are cut to even out the
    /// two jobs' sum ([`Balance`]), not each job, and on the reference scene one thread's
    /// kick-drift took about 6 us (a fifth) longer than the other's while its pair loop took
    /// as much less. Here a thread that is done with its kick-drift makes its first pair parts
    /// while the others are still at theirs, each part only when all the particles it reads and
    /// all the sums it writes are this thread's own (its band lies in the thread's slots), and
    /// with that part's springs kept first. When every kick-drift is done: if a particle moved
    /// too far, the springs of the parts made ahead are put back and their sums zeroed, and the
    /// caller rebuilds and makes the pair loop as [`World::step_with`] always did; else each
    /// thread makes its remaining parts and its wall contacts. Each part's results depend only
    /// on its inputs, so the order in which its thread makes them changes no bit.
    ///
    /// Returns `None` where the team cannot run threads that wait on each other (one thread, a
    /// serial team): nothing is done. `Some(true)`: the step's forces are made. `Some(false)`:
    /// the kick-drift is made and a rebuild is due.
    fn kick_drift_and_pairs(&mut self) -> Option<bool> {
        if !self.prepare_joint_job() {
            return None;
        }
        let (threads, n) = (self.team.size(), self.particles.len());
        let due = self.pending_kick;
        let consumes = due.is_some();
        let d = self.drift_view();
        let mut pv = self.pair_view();
        // The kick-drift's pass due zeroes the sums it adds up, before the pair loop runs.
        pv.zeroed |= consumes && !self.always_zero();
        let wv = self.wall_view();
        let always_ahead = self.always_ahead();
        let kept = SharedMut::new(&mut self.ahead_springs);
        let flags = SharedMut::new(&mut self.span_flags);
        let low = SharedMut::new(&mut self.span_low);
        let clocks = SharedMut::new(&mut self.balance.clocks);
        let drifted = AtomicUsize::new(0);
        let never = AtomicBool::new(false);
        let (b, starts) = (&self.balance, &self.part_slots);
        let ran = self.team.run_concurrent(&|t| {
            let start = std::time::Instant::now();
            let mine = b.slots(t, n, starts);
            {
                // Counted also if the kick-drift panics, so that no thread waits forever.
                let _count = Count(&drifted);
                // SAFETY: the threads' slots are disjoint; entry t of each is thread t's.
                unsafe {
                    let (moved, lowest) = d.run(mine.clone());
                    flags.range(t..t + 1)[0] = moved;
                    low.range(t..t + 1)[0] = lowest;
                }
            }
            let parts = b.parts(t);
            // SAFETY: this thread's kick-drift is done; the springs kept are its parts'.
            let ahead = unsafe {
                pv.parts_ahead(parts.clone(), &mine, kept, &|| {
                    always_ahead || drifted.load(Ordering::Acquire) < threads
                })
            };
            // (The wait is not this thread's work: the balance compares work.)
            let waited = std::time::Instant::now();
            // (A panicking thread counts itself: this cannot wait forever.)
            spin_until(&|| drifted.load(Ordering::Acquire) >= threads, &never);
            let waited = waited.elapsed();
            // SAFETY: every thread wrote its flag before counting itself (Release / Acquire).
            let rebuild = (0..threads).any(|u| unsafe { flags.get(u..u + 1)[0] });
            if rebuild {
                for q in parts.start..ahead {
                    // SAFETY: part q is this thread's.
                    unsafe { pv.undo(q, kept.get(pv.pairs(q))) }
                }
            } else {
                for q in ahead..parts.end {
                    // SAFETY: every kick-drift is done; parts write disjoint ranges.
                    unsafe { pv.part(q) }
                }
                // SAFETY: the threads' slots are disjoint.
                unsafe { wv.run(mine) }
            }
            let busy = start.elapsed().saturating_sub(waited);
            // SAFETY: clock t belongs to thread t alone.
            unsafe { clocks.range(t..t + 1)[0].busy += busy.as_secs_f64() };
        });
        if !ran {
            self.pending_kick = due;
            return None;
        }
        if consumes {
            self.acc_zero = true;
        }
        self.gather_lowest();
        if self.span_moved() {
            self.needs_rebuild = true;
            return Some(false);
        }
        self.acc_zero = false;
        self.balance.step_done();
        Some(true)
    }

    /// Up to `k` steps of [`World::step_deferring_kick`], with the same results bit for bit;
    /// stops after a step whose lowest particle centre is not at or above `stop_below` (m)
    /// (what a process waits for, see `driver::Process::quiet_below`) and after a step that
    /// rebuilt the neighbour list. Returns the steps made (at least one where `k` > 0).
    ///
    /// With a team that can run threads waiting on each other, the steps run in one job
    /// ([`World::steps_in_one_job`]); elsewhere one step is made.
    pub fn run_deferring(&mut self, k: u64, stop_below: Real) -> u64 {
        for l in &mut self.wall_logs {
            l.forces.clear();
            l.ends.clear();
        }
        if k == 0 {
            return 0;
        }
        if k > 1 && self.integrator.is_verlet() && self.forces_valid && !self.needs_rebuild {
            if let Some((made, rebuild)) = self.steps_in_one_job(k, stop_below) {
                if !rebuild {
                    return made;
                }
                // The last step's kick-drift is made and a particle moved too far: its
                // rebuild and pair loop, as in `step_with`.
                self.needs_rebuild = true;
                self.rebuild();
                self.evaluate_forces(true, true);
                self.time += self.dt;
                self.steps += 1;
                return made + 1;
            }
        }
        self.step_with(true);
        1
    }

    /// Consecutive steps of [`World::kick_drift_and_pairs`] in one job on the team, without
    /// the hand-back to the caller between them, so that no thread waits at the end of a step
    /// for the others: each waits only for what it reads. In a step, thread `t` (its parts
    /// and slots as in [`World::kick_drift_and_pairs`]):
    /// - makes the kick-drift of its slots from the last block to the first; the blocks that
    ///   the bands of lower threads' parts cover (their sums, and particles those parts read)
    ///   wait until those threads have made the last step's parts that reach them (each
    ///   thread makes those first of its parts once every kick-drift of the step is done);
    /// - makes pair parts ahead while the others' kick-drifts are not all done (as
    ///   [`World::kick_drift_and_pairs`]), then, with every kick-drift of the step done: when a
    ///   particle moved too far, undoes them and the job ends (the caller rebuilds and makes
    ///   the pair loop); else makes its remaining parts and its wall contacts;
    /// - goes on to the next step, unless this was the `k`-th or the lowest centre of the
    ///   step is not at or above `stop_below`.
    ///
    /// The threads agree on where the job ends: each decides on every thread's kick-drift
    /// report of the step. A part of thread `t` reads only particles of thread `t` and of
    /// higher threads, and a kick-drift consumes the sums of its own thread's parts and of
    /// lower ones', so the waits above order every read after its write, and every update
    /// after the reads of the values it replaces. At most `k` is the balance's steps to its
    /// next look (the cuts stay fixed in a job).
    ///
    /// Returns `None` where nothing was done (see [`World::kick_drift_and_pairs`]), else the
    /// steps completed and whether the next one's kick-drift is made with a rebuild due.
    fn steps_in_one_job(&mut self, k: u64, stop_below: Real) -> Option<(u64, bool)> {
        if !self.prepare_joint_job() {
            return None;
        }
        let (threads, n) = (self.team.size(), self.particles.len());
        let k = k.min(self.balance.steps_to_look() as u64);
        if k < 2 {
            return None;
        }
        if self.meeting.0.len() != threads {
            self.meeting = Meeting((0..threads).map(|_| Progress::default()).collect());
        }
        for p in &self.meeting.0 {
            p.drifted.store(0, Ordering::Relaxed);
            p.shared.store(0, Ordering::Relaxed);
            p.paired.store(0, Ordering::Relaxed);
        }
        let due = self.pending_kick;
        let consumes = due.is_some();
        let first_drift = self.drift_view();
        // From the second step on, the step before left its last pass due.
        let next_drift = DriftView {
            due: Some(PendingKick {
                n,
                dt: self.dt,
                gravity: self.gravity,
            }),
            ..first_drift
        };
        let mut first_pairs = self.pair_view();
        first_pairs.zeroed |= consumes && !self.always_zero();
        let next_pairs = PairView {
            zeroed: !self.always_zero(),
            ..first_pairs
        };
        let wv = self.wall_view();
        let log = self.record_wall_forces;
        if log && self.wall_logs.len() != threads {
            self.wall_logs.resize(threads, WallLog::default());
        }
        let logs = SharedMut::new(&mut self.wall_logs);
        let always_ahead = self.always_ahead();
        let kept = SharedMut::new(&mut self.ahead_springs);
        let clocks = SharedMut::new(&mut self.balance.clocks);
        let abort = AtomicBool::new(false);
        let (b, starts, meet) = (&self.balance, &self.part_slots, &self.meeting.0);
        // False if another thread panicked meanwhile.
        let wait = |done: &dyn Fn() -> bool| spin_until(done, &abort);
        let ran = self.team.run_concurrent(&|t| {
            let _guard = AbortOnPanic(&abort);
            let mine = b.slots(t, n, starts);
            let parts = b.parts(t);
            // The slots of this thread that lower threads' parts read (their bands).
            let foreign_top = (0..parts.start)
                .map(|q| starts[q].end)
                .max()
                .unwrap_or(0)
                .clamp(mine.start, mine.end);
            let me = &meet[t];
            let mut busy = std::time::Duration::ZERO;
            for j in 1..=k {
                let start = std::time::Instant::now();
                let mut waited = std::time::Duration::ZERO;
                let (d, pv) = if j == 1 {
                    (first_drift, first_pairs)
                } else {
                    (next_drift, next_pairs)
                };
                // SAFETY (kick-drift): the threads' slots are disjoint; the blocks that lower
                // threads' parts read or sum into are made after those parts (the wait).
                let (top_moved, top_low) = unsafe { d.run(foreign_top..mine.end) };
                let w0 = std::time::Instant::now();
                if !wait(&|| {
                    meet[..t]
                        .iter()
                        .all(|u| u.shared.load(Ordering::Acquire) >= j - 1)
                }) {
                    return;
                }
                waited += w0.elapsed();
                let (low_moved, low_low) = unsafe { d.run(mine.start..foreign_top) };
                let parity = (j % 2) as usize;
                me.moved[parity].store(top_moved | low_moved, Ordering::Relaxed);
                me.low[parity].store(top_low.min(low_low).to_bits(), Ordering::Relaxed);
                me.drifted.store(j, Ordering::Release);
                let all_drifted = || meet.iter().all(|u| u.drifted.load(Ordering::Acquire) >= j);
                // SAFETY: this thread's kick-drift of the step is done; the springs kept are
                // its parts'.
                let ahead = unsafe {
                    pv.parts_ahead(parts.clone(), &mine, kept, &|| {
                        always_ahead || !all_drifted()
                    })
                };
                let w1 = std::time::Instant::now();
                if !wait(&all_drifted) {
                    return;
                }
                waited += w1.elapsed();
                // Every thread's report of this step (written before its `drifted`).
                let rebuild = meet.iter().any(|u| u.moved[parity].load(Ordering::Relaxed));
                if rebuild {
                    for q in parts.start..ahead {
                        // SAFETY: part q is this thread's.
                        unsafe { pv.undo(q, kept.get(pv.pairs(q))) }
                    }
                    busy += start.elapsed().saturating_sub(waited);
                    break;
                }
                // First the parts whose bands reach the higher threads' slots (the next
                // kick-drift there waits for them), then the others.
                let reaches = |q: &usize| starts[*q].end > mine.end;
                for q in (ahead..parts.end).filter(reaches) {
                    // SAFETY: every kick-drift of the step is done; parts write disjoint
                    // ranges, and the particles they read are not updated before they are
                    // done (the higher threads wait for `shared`).
                    unsafe { pv.part(q) }
                }
                me.shared.store(j, Ordering::Release);
                for q in (ahead..parts.end).filter(|q| !reaches(q)) {
                    // SAFETY: as above; these read only this thread's particles.
                    unsafe { pv.part(q) }
                }
                // SAFETY: the threads' slots are disjoint.
                unsafe { wv.run(mine.clone()) }
                if log {
                    // SAFETY: log t is this thread's; the records of its slots were just
                    // written by this thread.
                    unsafe { wv.log(mine.clone(), &mut logs.range(t..t + 1)[0]) }
                }
                me.paired.store(j, Ordering::Release);
                busy += start.elapsed().saturating_sub(waited);
                let low = meet
                    .iter()
                    .map(|u| Real::from_bits(u.low[parity].load(Ordering::Relaxed)))
                    .fold(
                        Real::INFINITY,
                        |a, b| if b < a || b.is_nan() { b } else { a },
                    );
                // (NaN heights stop it too.)
                let above = low >= stop_below;
                if j == k || !above {
                    break;
                }
            }
            // SAFETY: clock t belongs to thread t alone.
            unsafe { clocks.range(t..t + 1)[0].busy += busy.as_secs_f64() };
        });
        if !ran {
            self.pending_kick = due;
            return None;
        }
        // Every thread made the same steps (a panic was raised by the team).
        let last = self.meeting.0[0].drifted.load(Ordering::Acquire);
        let completed = self.meeting.0[0].paired.load(Ordering::Acquire);
        let parity = (last % 2) as usize;
        for (t, p) in self.meeting.0.iter().enumerate() {
            self.span_flags[t] = p.moved[parity].load(Ordering::Relaxed);
            self.span_low[t] = Real::from_bits(p.low[parity].load(Ordering::Relaxed));
        }
        self.gather_lowest();
        for _ in 0..completed {
            self.time += self.dt;
            self.steps += 1;
            self.balance.step_done();
        }
        let rebuild = last > completed;
        if rebuild {
            // The last kick-drift consumed the sums; the parts made ahead were undone.
            self.acc_zero = true;
        } else {
            self.acc_zero = false;
            self.leave_kick_due();
        }
        Some((completed, rebuild))
    }

    /// Whether every pair loop zeroes its bands first (a test's setting).
    fn always_zero(&self) -> bool {
        #[cfg(test)]
        return self.always_zero_bands;
        #[cfg(not(test))]
        false
    }

    /// Whether [`World::kick_drift_and_pairs`] makes every part it can ahead (a test's
    /// setting).
    fn always_ahead(&self) -> bool {
        #[cfg(test)]
        return self.always_ahead;
        #[cfg(not(test))]
        false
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
    fn wall_view(&mut self) -> WallView {
        let p = &mut self.particles;
        WallView {
            x: SharedMut::new(&mut p.pos),
            v: SharedMut::new(&mut p.vel),
            om: SharedMut::new(&mut p.omega),
            radius: SharedMut::new(&mut p.radius),
            mass: SharedMut::new(&mut p.mass),
            ws: SharedMut::new(&mut p.wall_springs),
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
    fn prepare_pair_outputs(&mut self) {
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
    fn pair_view(&mut self) -> PairView {
        let p = &mut self.particles;
        PairView {
            kernel: pair_kernel::for_this_cpu(),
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
    fn particle_passes(&mut self, update: bool) {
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
    fn prepare_particle_loop(&mut self) {
        let n = self.particles.len();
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
    fn update_view(&mut self, update: bool) -> UpdateView {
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
    fn sums_view(&mut self) -> Sums {
        let acc = SharedMut::new(&mut self.acc);
        self.sums_read(acc, true)
    }

    /// [`World::sums_view`] with the sums' view given: only `acc` is ever written through.
    fn sums_read(&self, acc: SharedMut<PairSum>, clear: bool) -> Sums {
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

    /// The active walls particle `i` may touch: those of its [`World::wall_mask`] when the mask
    /// is current, else all of them.
    fn walls_near(&self, i: usize) -> impl Iterator<Item = &crate::walls::Wall> {
        let mask = if self.wall_mask.len() == self.particles.len() {
            self.wall_mask[i]
        } else {
            u64::MAX
        };
        self.walls
            .list
            .iter()
            .enumerate()
            .filter(move |(k, w)| w.active && (*k >= 64 || mask & (1 << k) != 0))
            .map(|(_, w)| w)
    }

    /// Largest overlap divided by the smaller radius, over pairs and wall contacts.
    pub fn max_overlap_ratio(&self) -> Real {
        self.overlap_and_elastic_energy().0
    }

    /// The largest overlap ratio ([`World::max_overlap_ratio`]) and the elastic energy (J,
    /// [`World::elastic_energy`]) in one pass over the pairs and the particles near walls, on
    /// the team: `SCAN_PARTS` fixed parts, each with its own maximum and sum, reduced in part
    /// order (the same result on any number of threads). The run guard calls it every 200 steps.
    pub fn overlap_and_elastic_energy(&self) -> (Real, Real) {
        let p = &self.particles;
        let n = p.len();
        let m = if self.nl.start.len() == n + 1 {
            self.nl.len()
        } else {
            0
        };
        let (pp, pw) = (self.pp, self.pw);
        let (first, second, spring) = (&self.nl.first, &self.nl.second, &self.nl.spring);
        let mut parts = [(0.0, 0.0); SCAN_PARTS];
        let out = SharedMut::new(&mut parts);
        self.team.for_each_index(SCAN_PARTS, |q| {
            let (mut worst, mut e): (Real, Real) = (0.0, 0.0);
            for k in q * m / SCAN_PARTS..(q + 1) * m / SCAN_PARTS {
                let (i, j) = (first[k] as usize, second[k] as usize);
                let sum = p.radius[i] + p.radius[j];
                let d2 = (p.pos[i] - p.pos[j]).norm_squared();
                // Most listed pairs do not touch: no square root for them.
                if d2 < sum * sum {
                    let ov = sum - d2.sqrt();
                    if ov > 0.0 {
                        worst = worst.max(ov / p.radius[i].min(p.radius[j]));
                        e += 0.5 * pp.kn * ov * ov + 0.5 * pp.ks * tangent_norm_squared(spring[k]);
                    }
                }
            }
            // With a current wall mask only its candidates can touch a wall or hold a wall
            // spring (the others' were cleared when the mask was made); else every particle.
            let c = &self.wall_candidates;
            let (near, all) = if self.wall_mask.len() == n {
                (
                    &c[q * c.len() / SCAN_PARTS..(q + 1) * c.len() / SCAN_PARTS],
                    0..0,
                )
            } else {
                (&c[..0], q * n / SCAN_PARTS..(q + 1) * n / SCAN_PARTS)
            };
            for i in near.iter().map(|&i| i as usize).chain(all) {
                for w in self.walls_near(i) {
                    let h = w.closest(&p.pos[i]);
                    if h.dist < p.radius[i] {
                        let ov = p.radius[i] - h.dist;
                        worst = worst.max(ov / p.radius[i]);
                        e += 0.5 * pw.kn * ov * ov;
                    }
                }
                for s in p.wall_springs[i].iter().filter(|s| s.wall != u32::MAX) {
                    e += 0.5 * pw.ks * tangent_norm_squared(s.spring);
                }
            }
            // SAFETY: part q writes entry q alone.
            unsafe { out.range(q..q + 1)[0] = (worst, e) };
        });
        parts
            .iter()
            .fold((0.0, 0.0), |(w, e), &(a, b)| (Real::max(w, a), e + b))
    }

    /// Everything needed to continue this world bitwise (see [`crate::driver::SavedState`]).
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
        if l.second.len() != m
            || l.spring.len() != m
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

    /// Energy stored in the contact springs (J): 1/2 k_n delta^2 + 1/2 k_s |spring|^2 over pair
    /// and wall contacts (the springs of eq. 6, 8, 13, 14).
    pub fn elastic_energy(&self) -> Real {
        self.overlap_and_elastic_energy().1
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
fn slots_in(list: &[u32], r: Range<usize>) -> &[u32] {
    &list[list.partition_point(|&i| (i as usize) < r.start)
        ..list.partition_point(|&i| (i as usize) < r.end)]
}

/// The forces of the last evaluation as the pair loop left them: per part of the pair list its
/// sums ([`PAIR_PARTS`] bands of slots), and the wall contacts of the particles near a wall
/// (`World::wall_f`). Adding them up is eq. 3.
#[derive(Clone, Copy)]
struct Sums {
    acc: SharedMut<PairSum>,
    /// Zero the sums once read (the view consumes them).
    clear: bool,
    part_slots: SharedMut<Range<usize>>,
    wall_candidates: SharedMut<u32>,
    wall_mask: SharedMut<u64>,
    wall_f: SharedMut<Vector>,
    wall_t: SharedMut<AngVector>,
}

impl Sums {
    /// The wall candidates among the slots `r` (in slot order: a sub-slice).
    ///
    /// # Safety
    /// Nothing may write the candidates meanwhile.
    unsafe fn candidates(&self, r: Range<usize>) -> &[u32] {
        slots_in(self.wall_candidates.all(), r)
    }

    /// The forces (N) and torques (N m) of the slots `r` into `fo`, `to` (from slot
    /// `r.start`): the parts' sums in part order, then the wall contacts of the candidates
    /// `cand` (from the first at or after `r.start`). Returns the candidates after `r`.
    ///
    /// # Safety
    /// Nothing may write the sums of the parts covering `r`, nor the wall contacts, meanwhile.
    #[inline(always)]
    unsafe fn add_up<'c>(
        &self,
        r: Range<usize>,
        cand: &'c [u32],
        fo: &mut [Vector],
        to: &mut [AngVector],
    ) -> &'c [u32] {
        // The sums' stride: the particles of the evaluation that made them.
        let n = self.acc.len() / PAIR_PARTS;
        sum_bands(
            &self.acc,
            n,
            self.part_slots.all(),
            r.clone(),
            fo,
            to,
            self.clear,
        );
        let here = cand.partition_point(|&i| (i as usize) < r.end);
        let (block, rest) = cand.split_at(here);
        let (mask, wf, wt) = (self.wall_mask.all(), self.wall_f.all(), self.wall_t.all());
        for &i in block {
            let i = i as usize;
            if mask[i] != 0 {
                // The same addition as when the contact was added at once.
                fo[i - r.start] += wf[i];
                to[i - r.start] += wt[i];
            }
        }
        rest
    }
}

/// The wall contacts' view: for the particles near a wall in any range of slots, their contacts
/// with the walls (eq. 11-17) into `World::wall_f`, their wall springs and, when recorded,
/// the forces on the walls.
#[derive(Clone, Copy)]
struct WallView {
    /// Positions (m), velocities (m/s), angular velocities (rad/s), radii (m), masses (kg):
    /// read.
    x: SharedMut<Vector>,
    v: SharedMut<Vector>,
    om: SharedMut<AngVector>,
    radius: SharedMut<Real>,
    mass: SharedMut<Real>,
    ws: SharedMut<[WallSpring; MAX_WALL_CONTACTS]>,
    wf: SharedMut<[WallForce; MAX_WALL_CONTACTS]>,
    wall_f: SharedMut<Vector>,
    wall_t: SharedMut<AngVector>,
    walls: SharedMut<crate::walls::Wall>,
    wall_mask: SharedMut<u64>,
    wall_candidates: SharedMut<u32>,
    /// Particle ids, for the crossing report.
    id: SharedMut<u32>,
    /// Where a wall crossing is reported ([`World::crossing`]).
    crossing: SharedMut<AtomicU64>,
    law: ContactLaw,
    integ: Integrator,
    /// Time step (s).
    dt: Real,
    record: bool,
}

impl WallView {
    /// Appends the wall-force records of the candidates among the slots `r`, in slot order and
    /// without the empty ones, to `out` as one more step.
    ///
    /// # Safety
    /// No other thread may write the slots `r` of the records meanwhile.
    unsafe fn log(&self, r: Range<usize>, out: &mut WallLog) {
        for &i in slots_in(self.wall_candidates.all(), r) {
            let i = i as usize;
            out.forces
                .extend(WallForce::live(&self.wf.get(i..i + 1)[0]).copied());
        }
        out.ends.push(out.forces.len());
    }

    /// The wall contacts of the candidates among the slots `r`.
    ///
    /// # Safety
    /// No other thread may touch the slots `r` of the written arrays meanwhile, nor write the
    /// particles' positions, velocities, angular velocities, radii or masses.
    unsafe fn run(&self, r: Range<usize>) {
        let cand = slots_in(self.wall_candidates.all(), r);
        let (x, v, om) = (self.x.all(), self.v.all(), self.om.all());
        let (radius, mass, walls, mask) = (
            self.radius.all(),
            self.mass.all(),
            self.walls.all(),
            self.wall_mask.all(),
        );
        for &i in cand {
            let i = i as usize;
            if mask[i] == 0 {
                // (Its wall springs and forces were cleared when the mask was made.)
                continue;
            }
            let rec = if self.record {
                Some(&mut self.wf.range(i..i + 1)[0])
            } else {
                None
            };
            let (fw, tw, crossed) = wall_contacts(
                walls,
                mask[i],
                &self.law,
                &x[i],
                &v[i],
                om[i],
                radius[i],
                mass[i],
                &mut self.ws.range(i..i + 1)[0],
                self.dt,
                self.integ,
                rec,
            );
            if let Some(w) = crossed {
                flag_crossing(&self.crossing.all()[0], self.id.all()[i], w);
            }
            self.wall_f.range(i..i + 1)[0] = fw;
            self.wall_t.range(i..i + 1)[0] = tw;
        }
    }
}

/// The kick-drift's view of the particles (the first stage of a velocity-Verlet step), for
/// any range of slots: raw views of what it writes, the rest read only.
#[derive(Clone, Copy)]
struct DriftView {
    x: SharedMut<Vector>,
    v: SharedMut<Vector>,
    rot: SharedMut<AngVector>,
    om: SharedMut<AngVector>,
    /// Forces (N) and torques (N m), read where no pass is due (else they are added up anew).
    f: SharedMut<Vector>,
    t: SharedMut<AngVector>,
    /// The last evaluation's forces as the pair loop left them.
    sums_of: Sums,
    im: SharedMut<Real>,
    ii: SharedMut<Real>,
    xb: SharedMut<Vector>,
    /// The last step's last pass, if it was left due.
    due: Option<PendingKick>,
    /// Gravity (m/s^2), time step (s), half the skin squared (m^2).
    g: Vector,
    dt: Real,
    half_skin2: Real,
}

impl DriftView {
    /// Kick-drift of the slots `r`: where the last step's last pass was left due (for the slots
    /// it is due on), first the forces added up (the parts' sums and the wall contacts, eq. 3)
    /// and the second half-kick, block by block so that a block's forces are still in the
    /// first-level cache for its kicks. Returns whether a particle moved more than half the
    /// skin since the build, and the lowest height (m).
    ///
    /// # Safety
    /// No other thread may touch the slots `r` of the written arrays meanwhile, nor write the
    /// sums.
    unsafe fn run(&self, r: Range<usize>) -> (bool, Real) {
        let mut report = (false, Real::INFINITY);
        let mut take = |(moved, lowest): (bool, Real)| {
            report = (report.0 | moved, report.1.min(lowest));
        };
        match self.due {
            Some(k) => {
                // The slots with a pass due come first (particles added since come after).
                // Their forces are added up into a block buffer, not stored: until the next
                // step's own pass (or `complete_kick`) nothing reads them.
                let cut = k.n.clamp(r.start, r.end);
                let mut f = [Vector::zeros(); UPDATE_BLOCK];
                let mut t = [ang_zero(); UPDATE_BLOCK];
                take(self.drift(cut..r.end, None, None));
                // The blocks from the last to the first (each particle's update is its own,
                // so the order changes no bit): the pair loop that made these sums ended with
                // the last slots, whose data are then still in this core's cache, and the next
                // pair loop starts with the first slots, which this pass leaves there.
                let blocks = (cut - r.start).div_ceil(UPDATE_BLOCK);
                for b in (0..blocks).rev() {
                    let a = r.start + b * UPDATE_BLOCK;
                    let e = (a + UPDATE_BLOCK).min(cut);
                    let (f, t) = (&mut f[..e - a], &mut t[..e - a]);
                    self.sums_of
                        .add_up(a..e, self.sums_of.candidates(a..e), f, t);
                    take(self.drift(a..e, Some((f, t)), Some((k.gravity, k.dt))));
                }
            }
            None => take(self.drift(r, None, None)),
        }
        report
    }

    /// [`integrator::verlet_kick_drift_run`] over the slots `s` (with the half-kick due), with
    /// the forces (N) and torques (N m) given, or else the particles' own.
    ///
    /// # Safety
    /// As [`DriftView::run`].
    #[inline(always)]
    unsafe fn drift(
        &self,
        s: Range<usize>,
        forces: Option<(&[Vector], &[AngVector])>,
        before: Option<(Vector, Real)>,
    ) -> (bool, Real) {
        if s.is_empty() {
            return (false, Real::INFINITY);
        }
        let (force, torque) =
            forces.unwrap_or_else(|| (self.f.get(s.clone()), self.t.get(s.clone())));
        let rep = integrator::verlet_kick_drift_run(
            VerletRun {
                x: self.x.range(s.clone()),
                v: self.v.range(s.clone()),
                rot: self.rot.range(s.clone()),
                omega: self.om.range(s.clone()),
                force,
                torque,
                inv_mass: self.im.get(s.clone()),
                inv_inertia: self.ii.get(s.clone()),
            },
            self.xb.get(s),
            self.g,
            self.dt,
            self.half_skin2,
            before,
        );
        (rep.moved, rep.lowest)
    }
}

/// The pair loop's view: per part of the list ([`PAIR_PARTS`]) its pairs, its outputs, and the
/// particles it reads.
#[derive(Clone, Copy)]
struct PairView {
    kernel: pair_kernel::PairKernel,
    law: ContactLaw,
    dt: Real,
    /// Positions (m), velocities (m/s), angular velocities (rad/s): read only, as raw views
    /// because other stages of a step write them at other times.
    pos: SharedMut<Vector>,
    vel: SharedMut<Vector>,
    omega: SharedMut<AngVector>,
    radius: SharedMut<Real>,
    first: SharedMut<u32>,
    second: SharedMut<u32>,
    eta: SharedMut<Real>,
    reach2: SharedMut<Real>,
    spring: SharedMut<Tangent>,
    force: SharedMut<Vector>,
    acc: SharedMut<PairSum>,
    part_slots: SharedMut<Range<usize>>,
    part_near: [usize; PAIR_PARTS],
    record: bool,
    /// The sums are zero already (`World::acc_zero`).
    zeroed: bool,
}

impl PairView {
    /// Makes this thread's `parts` from the first on, while `go_on()` and while the part's band
    /// lies in the thread's slots `mine`, each with its springs kept in `kept` first (to be put
    /// back by [`PairView::undo`]). Returns the first part not made.
    ///
    /// # Safety
    /// The kick-drift of `mine` must be done (each such part reads only particles of `mine` and
    /// writes only its own springs and sums, its band lying in `mine`, whose sums that
    /// kick-drift consumed); no other thread may touch these parts' outputs or `kept`'s.
    unsafe fn parts_ahead(
        &self,
        parts: Range<usize>,
        mine: &Range<usize>,
        kept: SharedMut<Tangent>,
        go_on: &dyn Fn() -> bool,
    ) -> usize {
        let starts = self.part_slots.all();
        let mut ahead = parts.start;
        while ahead < parts.end
            && go_on()
            && starts[ahead].start >= mine.start
            && starts[ahead].end <= mine.end
        {
            let r = self.pairs(ahead);
            kept.range(r.clone()).copy_from_slice(self.spring.get(r));
            self.part(ahead);
            ahead += 1;
        }
        ahead
    }

    /// The pairs of part `q` (indices into the list).
    fn pairs(&self, q: usize) -> Range<usize> {
        let m = self.first.len();
        q * m / PAIR_PARTS..(q + 1) * m / PAIR_PARTS
    }

    /// Undoes [`PairView::part`] `q`: its springs set back to `kept` (those before it), its
    /// sums zeroed. Its forces, when kept, are left: the next pair loop writes them all.
    ///
    /// # Safety
    /// As [`PairView::part`].
    unsafe fn undo(&self, q: usize, kept: &[Tangent]) {
        let n = self.pos.len();
        self.spring.range(self.pairs(q)).copy_from_slice(kept);
        let slots = self.part_slots.all()[q].clone();
        let acc = self.acc.range(q * n + slots.start..q * n + slots.end);
        std::ptr::write_bytes(acc.as_mut_ptr(), 0, acc.len());
    }

    /// Part `q` of the list: its sums zeroed, then its pairs.
    ///
    /// # Safety
    /// Nothing may write the particles' positions, velocities or angular velocities meanwhile,
    /// nor another thread this part's outputs.
    unsafe fn part(&self, q: usize) {
        let (m, n) = (self.first.len(), self.pos.len());
        let (first, second, eta) = (self.first.all(), self.second.all(), self.eta.all());
        let r = q * m / PAIR_PARTS..(q + 1) * m / PAIR_PARTS;
        let slots = self.part_slots.all()[q].clone();
        let acc = q * n + slots.start..q * n + slots.end;
        let input = PairInput {
            law: self.law,
            dt: self.dt,
            pos: self.pos.get(0..n),
            vel: self.vel.get(0..self.vel.len()),
            omega: self.omega.get(0..self.omega.len()),
            radius: self.radius.all(),
            reach2: self.reach2.get(r.clone()),
        };
        // Parts cover disjoint pair ranges and disjoint accumulator ranges.
        let out = PairOutput {
            spring: self.spring.range(r.clone()),
            force: self.record.then(|| self.force.range(r.clone())),
            acc: self.acc.range(acc),
            slot0: slots.start,
        };
        // Zero bytes are the zero record (+0.0 everywhere); this is a plain memset, where
        // the fill of 32-byte records was a loop of 16-byte stores (4 % of a step). Skipped when
        // the last sums were added up, which zeroed them (2 % of a step).
        if !self.zeroed {
            std::ptr::write_bytes(out.acc.as_mut_ptr(), 0, out.acc.len());
        }
        // The slots were checked when the list was built (`prepare_pairs`) and lie in this
        // part's band (`part_slots`); the kernel matches this CPU.
        (self.kernel)(
            &input,
            &first[r.clone()],
            &second[r.clone()],
            &eta[r],
            out,
            self.part_near[q],
        );
    }
}

/// The particle loop's view: for any range of slots the pair sums, the wall contacts and the
/// integrator's update.
#[derive(Clone, Copy)]
struct UpdateView {
    x: SharedMut<Vector>,
    v: SharedMut<Vector>,
    rot: SharedMut<AngVector>,
    om: SharedMut<AngVector>,
    px: SharedMut<Vector>,
    pv: SharedMut<Vector>,
    prot: SharedMut<AngVector>,
    pom: SharedMut<AngVector>,
    fo: SharedMut<Vector>,
    to: SharedMut<AngVector>,
    im: SharedMut<Real>,
    ii: SharedMut<Real>,
    xb: SharedMut<Vector>,
    /// The pair parts' sums and the wall contacts of the last evaluation, read.
    sums_of: Sums,
    integ: Integrator,
    /// Time step (s), gravity (m/s^2), half the skin squared (m^2).
    dt: Real,
    g: Vector,
    first_two_step: bool,
    half_skin2: Real,
    /// Velocity Verlet's second half-kick.
    kick: bool,
    /// A two-step scheme's update.
    two_step: bool,
}

impl UpdateView {
    /// A view of the particles `p` that adds up the forces of `sums_of` and updates nothing
    /// (set `kick` or `two_step`, with `first_two_step` and `half_skin2`, for an update).
    fn over(p: &mut Particles, sums_of: Sums, integ: Integrator, dt: Real, g: Vector) -> Self {
        UpdateView {
            x: SharedMut::new(&mut p.pos),
            v: SharedMut::new(&mut p.vel),
            rot: SharedMut::new(&mut p.rot),
            om: SharedMut::new(&mut p.omega),
            px: SharedMut::new(&mut p.prev_pos),
            pv: SharedMut::new(&mut p.prev_vel),
            prot: SharedMut::new(&mut p.prev_rot),
            pom: SharedMut::new(&mut p.prev_omega),
            fo: SharedMut::new(&mut p.force),
            to: SharedMut::new(&mut p.torque),
            im: SharedMut::new(&mut p.inv_mass),
            ii: SharedMut::new(&mut p.inv_inertia),
            xb: SharedMut::new(&mut p.pos_at_build),
            sums_of,
            integ,
            dt,
            g,
            first_two_step: false,
            half_skin2: 0.0,
            kick: false,
            two_step: false,
        }
    }

    /// The particle loop over the slots `r`, block by block: for a two-step scheme whether one
    /// moved more than half the skin, and the lowest height (m).
    ///
    /// # Safety
    /// No other thread may touch the slots `r` meanwhile, nor write the pair sums of the parts
    /// whose bands cover them. Positions, velocities and angular velocities are only read
    /// unless the loop kicks or takes a two-step update (then nothing else may read them).
    unsafe fn run(&self, r: Range<usize>) -> (bool, Real) {
        let (fo, to) = (self.fo.range(r.clone()), self.to.range(r.clone()));
        let i0 = r.start;
        let mut moved = false;
        let mut lowest = Real::INFINITY;
        let (im, ii, xb) = (self.im.all(), self.ii.all(), self.xb.all());
        let mut cand = self.sums_of.candidates(r.clone());
        // Block by block, so that a block's sums are still in the core's first-level cache
        // when its update reads them.
        for a in r.clone().step_by(UPDATE_BLOCK) {
            let e = (a + UPDATE_BLOCK).min(r.end);
            let (ka, ke) = (a - i0, e - i0);
            // Passes 1 and 2, eq. 3: the pair and wall forces.
            cand = self
                .sums_of
                .add_up(a..e, cand, &mut fo[ka..ke], &mut to[ka..ke]);
            // Pass 3: gravity and the integrator's update.
            if self.kick {
                integrator::verlet_kick_run(
                    VerletRun {
                        x: self.x.range(a..e),
                        v: self.v.range(a..e),
                        rot: self.rot.range(a..e),
                        omega: self.om.range(a..e),
                        force: &fo[ka..ke],
                        torque: &to[ka..ke],
                        inv_mass: &im[a..e],
                        inv_inertia: &ii[a..e],
                    },
                    self.g,
                    self.dt,
                );
            } else if self.two_step {
                let (x, v, rot, om) = (
                    self.x.range(a..e),
                    self.v.range(a..e),
                    self.rot.range(a..e),
                    self.om.range(a..e),
                );
                let (px, pv, prot, pom) = (
                    self.px.range(a..e),
                    self.pv.range(a..e),
                    self.prot.range(a..e),
                    self.pom.range(a..e),
                );
                for b in 0..e - a {
                    let (i, k) = (a + b, a + b - i0);
                    let acc = fo[k] * im[i] + self.g;
                    let alpha = to[k] * ii[i];
                    self.integ.two_step_update(
                        TwoStep {
                            x: &mut x[b],
                            v: &mut v[b],
                            rot: &mut rot[b],
                            omega: &mut om[b],
                            px: &mut px[b],
                            pv: &mut pv[b],
                            prot: &mut prot[b],
                            pomega: &mut pom[b],
                        },
                        acc,
                        alpha,
                        self.dt,
                        self.first_two_step,
                    );
                    moved |= (x[b] - xb[i]).norm_squared() > self.half_skin2;
                    lowest = lowest.min(x[b].y);
                }
            }
        }
        (moved, lowest)
    }
}

/// Eq. 3, the pair forces and torques on each particle of `r`: its sums of the pair parts
/// whose bands cover it, added in part order to zero (`fo`, `to` start at slot `r.start`).
/// Slot by slot rather than band by band: each result is written once, with no clearing
/// pass, and the additions are the same (0 + s_q1 + s_q2 + ...), so the bits are too.
///
/// With `clear`, the sums read are zeroed after (the pair loop then finds them zero and skips
/// its own zeroing, see `World::acc_zero`).
///
/// # Safety
/// Nothing may write the sums of the parts whose bands cover `r` meanwhile, nor read them with
/// `clear` (`acc` is a raw view because other parts' sums may be written at the same time).
unsafe fn sum_bands(
    acc: &SharedMut<PairSum>,
    n: usize,
    part_slots: &[std::ops::Range<usize>],
    r: std::ops::Range<usize>,
    fo: &mut [Vector],
    to: &mut [AngVector],
    clear: bool,
) {
    let i0 = r.start;
    let mut k = r.start;
    while k < r.end {
        // The parts whose bands cover slot k, and the slot where that set changes.
        let (mut cover, mut nc, mut next) = ([0usize; PAIR_PARTS], 0, r.end);
        for (q, b) in part_slots.iter().enumerate() {
            if b.start <= k && k < b.end {
                (cover[nc], nc) = (q * n, nc + 1);
                next = next.min(b.end);
            } else if b.start > k {
                next = next.min(b.start);
            }
        }
        let (fo, to) = (&mut fo[k - i0..next - i0], &mut to[k - i0..next - i0]);
        match cover[..nc] {
            [] => {
                fo.fill(Vector::zeros());
                to.fill(ang_zero());
            }
            [a] => {
                let a = acc.get(a + k..a + next);
                for ((f, t), s) in fo.iter_mut().zip(to.iter_mut()).zip(a) {
                    *f = Vector::zeros() + s.f;
                    *t = ang_zero() + s.t;
                }
            }
            [a, b] => {
                let (a, b) = (acc.get(a + k..a + next), acc.get(b + k..b + next));
                for (((f, t), s), u) in fo.iter_mut().zip(to.iter_mut()).zip(a).zip(b) {
                    *f = Vector::zeros() + s.f + u.f;
                    *t = ang_zero() + s.t + u.t;
                }
            }
            _ => {
                for (m, (f, t)) in fo.iter_mut().zip(to.iter_mut()).enumerate() {
                    let (mut sf, mut st) = (Vector::zeros(), ang_zero());
                    for &q in &cover[..nc] {
                        let s = &acc.get(q + k + m..q + k + m + 1)[0];
                        sf += s.f;
                        st += s.t;
                    }
                    (*f, *t) = (sf, st);
                }
            }
        }
        if clear {
            // Zero bytes are the zero record; these lines were just read.
            for &q in &cover[..nc] {
                let z = acc.range(q + k..q + next);
                std::ptr::write_bytes(z.as_mut_ptr(), 0, z.len());
            }
        }
        k = next;
    }
}

/// Wall contacts of one particle (paper eq. 11-17) with the walls of `mask`. Returns the
/// force on the particle and the torque, updates the particle's wall springs, and writes the
/// forces on the walls to `rec` when the pressure is recorded.
///
/// Corner rule: where two walls meet, a particle touching the shared end point of one wall
/// and the middle of the other feels only the middle contact, and two end contacts at the same
/// point count once; otherwise a polyline's joints would push twice.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn wall_contacts(
    walls: &[crate::walls::Wall],
    mask: u64,
    law: &ContactLaw,
    x: &Vector,
    v: &Vector,
    omega: AngVector,
    r: Real,
    m: Real,
    springs: &mut [WallSpring; MAX_WALL_CONTACTS],
    dt: Real,
    integ: Integrator,
    rec: Option<&mut [WallForce; MAX_WALL_CONTACTS]>,
) -> (Vector, AngVector, Option<usize>) {
    let mut hits = [(0usize, None); MAX_WALL_CONTACTS];
    let mut nh = 0;
    for (w, wall) in walls.iter().enumerate() {
        if w < 64 && mask & (1 << w) == 0 || !wall.active {
            continue;
        }
        let h = wall.closest(x);
        if h.dist < r && nh < MAX_WALL_CONTACTS {
            hits[nh] = (w, Some(h));
            nh += 1;
        }
    }
    let mut f = Vector::zeros();
    let mut t = ang_zero();
    if nh == 0 {
        if springs[0].wall != u32::MAX {
            *springs = [WallSpring::NONE; MAX_WALL_CONTACTS];
        }
        if let Some(rec) = rec {
            *rec = [WallForce::NONE; MAX_WALL_CONTACTS];
        }
        return (f, t, None);
    }
    // Tunnelling: with velocity Verlet the centre before this step's drift was x - v dt; a
    // centre that went through the middle of a wall since lies just beyond it now (a hit).
    let mut crossed = None;
    if integ.is_verlet() {
        let before = x - v * dt;
        for &(w, h) in &hits[..nh] {
            if h.is_some_and(|h| h.part == WallPart::Middle) && walls[w].crossed(&before, x) {
                crossed = Some(w);
                break;
            }
        }
    }
    // The old springs, copied whole (stored a step ago), while the new ones are written in
    // place field by field: an array built on the stack and copied whole was read back with
    // wider loads than its stores, which cannot forward (13 % of the wall contacts' time).
    let old = *springs;
    let mut rec = rec;
    let mut no = 0;
    for a in 0..nh {
        let (w, h) = (hits[a].0, hits[a].1.unwrap());
        let wall = &walls[w];
        if wall.end_is_shared(h.part) {
            let pt = wall.end_point(h.part).unwrap();
            let mut skip = false;
            for (b, hit) in hits.iter().enumerate().take(nh) {
                if b == a {
                    continue;
                }
                let hb = hit.1.unwrap();
                let other = &walls[hit.0];
                let same_vertex = other
                    .end_point(hb.part)
                    .is_some_and(|q| (q - pt).norm() < 1e-12);
                // Drop this end if the other wall has a middle contact, or the same vertex
                // was already taken by an earlier hit.
                if hb.part == WallPart::Middle
                    && (other.a - pt).norm().min((other.b - pt).norm()) < 1e-12
                    || (same_vertex && b < a)
                {
                    skip = true;
                    break;
                }
            }
            if skip {
                continue;
            }
        }
        let mut spring = old
            .iter()
            .find(|s| s.wall == w as u32)
            .map(|s| s.spring)
            .unwrap_or_else(tangent_zero);
        // Eq. 15-16: overlap; eq. 17: relative velocity of the contact point.
        let overlap = r - h.dist;
        let vc = v + ang_cross(omega, &(-h.n * r)) - wall.vel;
        let eta = integ.effective_eta(law.eta(m), m, dt);
        let cf = contact_force(law, &h.n, overlap, &vc, eta, &mut spring, dt);
        f += cf.force;
        t += tangent_torque(cf.ft, &h.n) * r;
        springs[no] = WallSpring {
            wall: w as u32,
            spring,
        };
        if let Some(rec) = rec.as_mut() {
            rec[no] = WallForce {
                wall: w as u32,
                s: h.s,
                force: -cf.force,
                normal: cf.force.dot(&h.n),
                shear: -cf.force.dot(&wall.t),
            };
        }
        no += 1;
    }
    for k in no..MAX_WALL_CONTACTS {
        springs[k] = WallSpring::NONE;
        if let Some(rec) = rec.as_mut() {
            rec[k] = WallForce::NONE;
        }
    }
    (f, t, crossed)
}

/// Records the crossing of wall `wall` by particle `id` in `flag` unless one is recorded.
fn flag_crossing(flag: &AtomicU64, id: u32, wall: usize) {
    let v = (id as u64 + 1) << 32 | wall as u64;
    let _ = flag.compare_exchange(0, v, Ordering::Relaxed, Ordering::Relaxed);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::Damping;

    /// The pair kernel tests' jammed pile with random velocities and spins, on one thread.
    fn pile_world() -> World {
        let (p, _) = crate::pair_kernel::tests::pile();
        let law = ContactLaw {
            kn: 2.8322e4,
            ks: 2.574e4,
            mu: 0.33,
            damping: Damping::Gamma(8250.0),
        };
        let mut w = World::new(
            p,
            Walls::default(),
            law,
            law,
            Vector::new(0.0, -9.81),
            5.2711e-6,
            Integrator::VelocityVerlet,
            0.0018,
        );
        w.parallel_min_particles = 0;
        w
    }

    /// Leaving each step's last pass (forces added up, second half-kick) to the next
    /// kick-drift changes nothing: bit for bit
    /// the run of plain steps, through rebuilds, a change of dt and of gravity, a removal, an
    /// added particle (which has no pass due) and on two threads; while a pass is due the
    /// velocities are the half-step ones, and `complete_kick` makes them the final ones.
    /// The pile on a floor and against a side wall (wall contacts, with a shared corner).
    fn walled_pile() -> World {
        let mut w = pile_world();
        let (lo, hi) = w.particles.pos.iter().fold(
            (
                Vector::repeat(Real::INFINITY),
                Vector::repeat(-Real::INFINITY),
            ),
            |(lo, hi), x| (lo.inf(x), hi.sup(x)),
        );
        let corner = lo - Vector::repeat(0.002);
        let floor = Vector::new(hi.x + 0.01, corner.y);
        let top = Vector::new(corner.x, hi.y + 0.01);
        w.walls
            .push(crate::walls::Wall::new("floor", corner, floor));
        w.walls.push(crate::walls::Wall::new("side", corner, top));
        w.record_wall_forces = true;
        w
    }

    /// A change to the world at some steps of the runs compared below: dt, gravity, a removal
    /// and an added particle (which has no pass due).
    fn change_at(w: &mut World, s: u64) {
        match s {
            100 => w.dt *= 0.8,
            150 => w.gravity = Vector::new(1.0, -9.0),
            200 => w.remove_particle(17),
            250 => {
                w.particles.push(
                    &crate::particles::ParticleInit {
                        radius: 0.003,
                        pos: Vector::new(0.1, 0.4),
                        vel: Vector::new(0.5, -1.0),
                        omega: 3.0,
                        class: 0,
                    },
                    1033.0,
                    crate::particles::MassModel::Sphere,
                );
                w.mark_changed();
            }
            _ => {}
        }
    }

    /// Steps run in one job each ([`World::run_deferring`]) give the run of single steps
    /// bit for bit, on 2 and 3 threads, also with every part made ahead where it can be,
    /// through rebuilds and the changes of `change_at` between jobs; a job stops after the
    /// step whose lowest centre is below the height asked for.
    #[test]
    fn steps_in_one_job_give_the_single_steps_bit_for_bit() {
        // Jobs of up to `k` steps between the changes, each run of them ended by a plain step;
        // with `k` = 1 every step is a single one.
        let run = |k: u64, threads: usize, ahead: bool| -> (String, usize) {
            let mut w = walled_pile();
            w.set_threads(threads);
            w.always_ahead = ahead;
            let mut long_jobs = 0;
            let mut s = 0;
            for end in [100, 150, 200, 250, 320, 400] {
                change_at(&mut w, s);
                while s + 1 < end {
                    let made = w.run_deferring(k.min(end - 1 - s), Real::NEG_INFINITY);
                    assert!(made >= 1 && made <= k.max(1) + 1);
                    long_jobs += (made > 1) as usize;
                    s += made;
                }
                w.step();
                s += 1;
            }
            assert_eq!(w.steps, 400);
            assert!(w.nl.builds > 3, "{} builds", w.nl.builds);
            (
                serde_json::to_string(&w.export()).expect("a state"),
                long_jobs,
            )
        };
        let (single, _) = run(1, 1, false);
        for (threads, ahead) in [(2, false), (3, false), (3, true)] {
            let (batched, jobs) = run(37, threads, ahead);
            assert!(
                jobs > 5,
                "{jobs} jobs of several steps on {threads} threads"
            );
            assert!(
                batched == single,
                "steps in one job, {threads} threads, ahead {ahead}"
            );
        }
        // The pile falling freely, its lowest centre going down by steps of 0.02 mm: single
        // steps until it is below each, and jobs of up to `k` steps asked to stop there, stop
        // at the same steps (at any step of a job, the first included).
        let lowest = |w: &World| {
            w.particles
                .pos
                .iter()
                .fold(Real::INFINITY, |a, x| a.min(x.y))
        };
        let mut w = pile_world();
        let stops: Vec<Real> = (1..=12).map(|i| lowest(&w) - 2e-5 * i as Real).collect();
        let mut a = w.clone();
        let mut below = Vec::new();
        for &stop in &stops {
            while lowest(&a) >= stop {
                a.step_deferring_kick();
            }
            below.push(a.steps);
        }
        assert!(below[0] > 5 && below[11] < 400, "{below:?}");
        w.set_threads(2);
        let mut jobs = 0;
        for (k, (&stop, &at)) in stops.iter().zip(&below).enumerate() {
            while lowest(&w) >= stop {
                w.run_deferring(2 + k as u64 % 3, stop);
                jobs += 1;
            }
            assert_eq!(w.steps, at, "stopped after the step below {stop}");
        }
        assert!(jobs < w.steps, "{jobs} jobs for {} steps", w.steps);
    }

    /// The wall masks made from the kept distances ([`World::update_wall_mask`]) are those
    /// computed anew at every rebuild, as the pile settles on its floor, after a wall moved
    /// and after a particle was put elsewhere by hand; and most particles skip the walls.
    #[test]
    fn wall_masks_from_kept_distances_are_the_masks_computed_anew() {
        let mut w = walled_pile();
        w.set_threads(2);
        let (mut builds, mut checked, mut skipped) = (0, 0, 0);
        for s in 0..900 {
            if s == 400 {
                // The side wall 1 mm out.
                let side = &mut w.walls.list[1];
                (side.a.x, side.b.x) = (side.a.x - 0.001, side.b.x - 0.001);
            }
            if s == 600 {
                // A particle from the middle of the pile to just above the floor's middle.
                let f = &w.walls.list[0];
                w.particles.pos[800] = (f.a + f.b) * 0.5 + Vector::new(0.0, 0.0035);
                w.mark_changed();
            }
            w.step();
            if w.nl.builds == builds {
                continue;
            }
            builds = w.nl.builds;
            let p = &w.particles;
            skipped += (0..p.len())
                .filter(|&i| w.wall_refs[p.id[i] as usize].x != p.pos_at_build[i])
                .count();
            let mut fresh = w.clone();
            fresh.wall_refs.clear();
            fresh.update_wall_mask();
            assert!(fresh.wall_mask == w.wall_mask, "masks at step {s}");
            assert!(fresh.wall_candidates == w.wall_candidates);
            assert!(fresh.particles.wall_springs == w.particles.wall_springs);
            checked += 1;
        }
        assert!(checked > 5, "{checked} rebuilds");
        assert!(
            skipped > checked * 1000,
            "{skipped} masks skipped in {checked} rebuilds"
        );
    }

    #[test]
    fn deferred_kicks_give_the_plain_run_bit_for_bit() {
        let walled = walled_pile;
        let run = |defer: bool, threads: usize| -> String {
            let mut w = walled();
            w.set_threads(threads);
            // Three threads: every pair part made ahead of the rebuild decision where it can
            // be (undone at each rebuild), see `kick_drift_and_pairs`.
            w.always_ahead = threads == 3;
            let mut contacts = 0;
            for s in 0..400 {
                change_at(&mut w, s);
                if defer && s % 7 != 3 {
                    w.step_deferring_kick();
                } else {
                    w.step();
                }
                contacts += w
                    .wall_force_records()
                    .filter(|r| r[0].wall != u32::MAX)
                    .count();
            }
            assert!(w.nl.builds > 3, "{} builds", w.nl.builds);
            assert!(contacts > 2000, "{contacts} wall contacts in the run");
            serde_json::to_string(&w.export()).expect("a state")
        };
        let plain = run(false, 1);
        assert!(run(true, 1) == plain, "deferred kicks, one thread");
        assert!(run(true, 2) == plain, "deferred kicks, two threads");
        assert!(
            run(true, 3) == plain,
            "deferred kicks, parts made ahead, three threads"
        );
        // A pass due: half-step velocities, forces not added up, until it is made.
        let mut a = walled();
        for _ in 0..5 {
            a.step();
        }
        let mut b = a.clone();
        a.step();
        b.step_deferring_kick();
        assert!(b.kick_pending() && !a.kick_pending());
        assert!(a.particles.vel != b.particles.vel && a.particles.force != b.particles.force);
        assert!(a.particles.pos == b.particles.pos);
        // The state saved meanwhile is the one after the plain step.
        let saved = |w: &World| serde_json::to_string(&w.export()).expect("a state");
        assert!(saved(&b) == saved(&a), "a state saved with the pass due");
        // The particle loop called with a pass due makes that pass.
        let mut c = b.clone();
        c.particle_loop(false);
        assert!(!c.kick_pending() && saved(&c) == saved(&a));
        assert!(a.particles.force == c.particles.force && a.particles.vel == c.particles.vel);
        b.complete_kick();
        assert!(!b.kick_pending());
        assert!(a.particles.vel == b.particles.vel && a.particles.omega == b.particles.omega);
        assert!(a.particles.force == b.particles.force && a.particles.torque == b.particles.torque);
    }

    /// Where the team's threads cut the pair parts and the particles ([`Balance`]) changes no
    /// result: a run on two and three threads whose cuts move every few steps (a thread with
    /// no part, with all of them, in between) is bit for bit the run on one thread.
    ///
    /// Also with fewer pairs than parts (the empty parts' bands start at slot 0).
    #[test]
    fn the_cut_among_the_threads_changes_nothing() {
        let w_pairs = |make: &dyn Fn() -> World| {
            let mut w = make();
            w.rebuild();
            w.nl.len()
        };
        // The pile spread on a grid of 3 cm, but for a chain of six touching beans above it (in
        // the last slots: the empty parts' bands start at 0, below the others').
        let sparse = || {
            let mut w = pile_world();
            for (i, x) in w.particles.pos.iter_mut().enumerate() {
                *x = match i {
                    0..6 => Vector::new(0.005 * i as Real, 1.0),
                    _ => Vector::new(0.03 * (i % 40) as Real, 0.03 * (i / 40) as Real),
                };
            }
            w
        };
        // (The state, and the steps with fewer pairs than parts, but some.)
        let run = |make: &dyn Fn() -> World, threads: usize| -> (String, usize) {
            let mut w = make();
            w.set_threads(threads);
            let mut few = 0;
            for s in 0..300 {
                if threads > 1 && s % 5 == 0 {
                    w.size_balance();
                    let k = (s / 5) % (PAIR_PARTS + 1);
                    let cut: Vec<usize> = match threads {
                        2 => vec![0, k, PAIR_PARTS],
                        _ => vec![0, k / 2, k, PAIR_PARTS],
                    };
                    w.balance.set_cut(&cut);
                }
                if s % 3 == 0 {
                    w.step();
                } else {
                    w.step_deferring_kick();
                }
                few += (1..PAIR_PARTS).contains(&w.nl.len()) as usize;
            }
            assert!(w.nl.builds > 1, "{} builds", w.nl.builds);
            (serde_json::to_string(&w.export()).expect("a state"), few)
        };
        let (one, few) = run(&pile_world, 1);
        assert!(few == 0 && w_pairs(&pile_world) > 100 * PAIR_PARTS);
        assert!(run(&pile_world, 2).0 == one, "two threads, moving cuts");
        assert!(run(&pile_world, 3).0 == one, "three threads, moving cuts");
        let (one, few) = run(&sparse, 1);
        assert!(few > 100, "{few} steps with fewer pairs than parts");
        assert!(run(&sparse, 2).0 == one, "two threads, few pairs");
        assert!(run(&sparse, 3).0 == one, "three threads, few pairs");
    }

    /// `acc_zero` holds only while every pair sum is zero (the pair loop then skips zeroing its
    /// bands), whatever the order of steps, deferred steps, lone pair loops and rebuilds: the
    /// run is bit for bit the one whose pair loop always zeroes its bands first.
    #[test]
    fn the_sums_are_zero_whenever_they_are_said_to_be() {
        let (mut w, mut always) = (pile_world(), pile_world());
        w.set_threads(2);
        always.always_zero_bands = true;
        let mut zero_seen = 0;
        for s in 0..200 {
            for w in [&mut w, &mut always] {
                match s % 10 {
                    0 | 4 | 7 => {
                        w.step();
                    }
                    1 | 2 | 8 => {
                        w.step_deferring_kick();
                    }
                    3 => {
                        w.pair_forces();
                        w.pair_forces();
                    }
                    5 => {
                        w.rebuild();
                    }
                    6 => {
                        w.pair_forces();
                        w.rebuild();
                    }
                    _ => w.complete_kick(),
                }
            }
            assert!(
                !w.acc_zero || w.acc.iter().all(|s| *s == PairSum::zero()),
                "op {s}"
            );
            let saved = |w: &World| serde_json::to_string(&w.export()).expect("a state");
            assert!(saved(&w) == saved(&always), "op {s}");
            zero_seen += w.acc_zero as usize;
        }
        assert!(zero_seen > 20, "{zero_seen}");
    }

    /// The list as stored (per part of the pair loop, its near pairs, then its far ones) gives
    /// bit for bit the forces, torques and springs of the same list in plain CSR order while no
    /// far pair touches: the far pairs' exact zeros change no sum.
    #[test]
    fn near_first_storage_sums_like_the_csr_order() {
        let mut w = pile_world();
        w.rebuild();
        let csr = w.nl.export();
        let m = csr.first.len();
        let stored: Vec<usize> = (0..m)
            .map(|c| {
                let (a, b) = (csr.first[c] as usize, csr.second[c] as usize);
                w.nl.pair_index(a, b).expect("every CSR pair is stored")
            })
            .collect();
        // Springs by pair, large enough that some contacts slip.
        for (c, &k) in stored.iter().enumerate() {
            w.nl.spring[k] = (c as Real * 0.37).sin() * 1e-4;
        }
        // The stored order: within each part near pairs first, far ones after, and some far.
        let p = &w.particles;
        let far_gap = crate::grid::FAR_GAP_OF_SKIN * w.nl.skin;
        let far_at = |k: usize| {
            let (i, j) = (w.nl.first[k] as usize, w.nl.second[k] as usize);
            let gap = (p.pos[i] - p.pos[j]).norm() - p.radius[i] - p.radius[j];
            let far = crate::grid::is_far(&p.pos, &p.radius, i, j, far_gap);
            // The squared test agrees with the gap (up to rounding at the threshold).
            assert!(far == (gap >= far_gap) || (gap - far_gap).abs() < 1e-12);
            far
        };
        let mut far = 0;
        for q in 0..PAIR_PARTS {
            let r = q * m / PAIR_PARTS..(q + 1) * m / PAIR_PARTS;
            let is_far: Vec<bool> = r.clone().map(far_at).collect();
            assert!(is_far.windows(2).all(|f| f[0] <= f[1]), "part {q}");
            far += is_far.iter().filter(|&&f| f).count();
        }
        assert!(far * 10 > m, "{far} far pairs of {m}");
        // The same list in CSR order, with the same springs.
        let mut plain = w.clone();
        plain.nl.first = csr.first.clone();
        plain.nl.second = csr.second.clone();
        plain.nl.spring = stored.iter().map(|&k| w.nl.spring[k]).collect();
        plain.pairs_prepared_for = None;
        for w in [&mut w, &mut plain] {
            for _ in 0..3 {
                w.pair_forces();
                w.particle_loop(false);
            }
        }
        let bits = |v: &[Vector]| {
            v.iter()
                .map(|f| (f.x.to_bits(), f.y.to_bits()))
                .collect::<Vec<_>>()
        };
        assert_eq!(bits(&w.particles.force), bits(&plain.particles.force));
        let tbits = |v: &[Real]| v.iter().map(|t| t.to_bits()).collect::<Vec<_>>();
        assert_eq!(tbits(&w.particles.torque), tbits(&plain.particles.torque));
        for (c, &k) in stored.iter().enumerate() {
            assert_eq!(
                w.nl.spring[k].to_bits(),
                plain.nl.spring[c].to_bits(),
                "pair {c}"
            );
        }
        assert!(w.particles.force.iter().any(|f| *f != Vector::zeros()));
    }

    /// `sum_bands` gives, bit for bit, what adding the parts' bands one after another into
    /// zeroed sums gives, for slots covered by no band, one, two and more (with negative
    /// zeros among the values, where 0 + x and x differ).
    #[test]
    fn band_sums_equal_band_by_band_addition() {
        let n = 300;
        let mut rng = crate::fill::Rng::new(7);
        let mut acc = vec![PairSum::zero(); PAIR_PARTS * n];
        for (k, s) in acc.iter_mut().enumerate() {
            let mut v = || match k % 7 {
                0 => -0.0,
                _ => rng.uniform() - 0.5,
            };
            s.f = Vector::new(v(), v());
            s.t = v();
        }
        // Overlapping bands, one empty, gaps between some, one spanning three others.
        let bands = [
            0..40,
            30..90,
            85..85,
            100..160,
            150..220,
            155..230,
            120..260,
            270..290,
        ];
        for r in [0..n, 0..64, 64..300, 17..151, 150..151, 290..300] {
            let (mut fo, mut to) = (vec![Vector::zeros(); r.len()], vec![ang_zero(); r.len()]);
            let view = SharedMut::new(&mut acc);
            // SAFETY: nothing else touches `acc` meanwhile.
            unsafe { sum_bands(&view, n, &bands, r.clone(), &mut fo, &mut to, false) };
            // Consuming them gives the same sums and leaves the bands read zero.
            let mut eaten = acc.clone();
            let (mut fo2, mut to2) = (fo.clone(), to.clone());
            let view = SharedMut::new(&mut eaten);
            // SAFETY: nothing else touches `eaten` meanwhile.
            unsafe { sum_bands(&view, n, &bands, r.clone(), &mut fo2, &mut to2, true) };
            assert!(fo2 == fo && to2 == to);
            for (q, b) in bands.iter().enumerate() {
                for k in b.start.max(r.start)..b.end.min(r.end) {
                    assert!(eaten[q * n + k] == PairSum::zero(), "part {q}, slot {k}");
                }
            }
            for (m, i) in r.clone().enumerate() {
                let (mut f, mut t) = (Vector::zeros(), ang_zero());
                for (q, b) in bands.iter().enumerate() {
                    if b.contains(&i) {
                        f += acc[q * n + i].f;
                        t += acc[q * n + i].t;
                    }
                }
                let same = |a: Real, b: Real| a.to_bits() == b.to_bits();
                assert!(
                    same(fo[m].x, f.x) && same(fo[m].y, f.y) && same(to[m], t),
                    "slot {i} of {r:?}"
                );
            }
        }
        // Slots covered by three bands exist (the general case is exercised).
        assert!((0..n).any(|i| bands.iter().filter(|b| b.contains(&i)).count() == 3));
    }
}
