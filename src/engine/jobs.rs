//! Steps in one job: the kick-drift and the pair loop of a step, and consecutive steps, made by
//! the team's threads in one job each, every thread waiting only for the particles and sums it
//! reads (see [`World::steps_in_one_job`]).

use super::drift::DriftView;
use super::{PendingKick, World};
use crate::math::{ang_zero, tangent_zero, Real};
use crate::pairs::kernel::PAIR_PARTS;
use crate::pairs::view::{Kept, PairView};
use crate::parallel::SharedMut;
use crate::walls::forces::WallLog;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};

/// Adds one to its counter when dropped (also while unwinding).
struct Count<'a>(&'a AtomicUsize);

impl Drop for Count<'_> {
    fn drop(&mut self) {
        self.0.fetch_add(1, Ordering::Release);
    }
}

/// Spins until `done()` holds, and returns true; false as soon as `abort` is set. After
/// 200 us it yields the core at each look: with more threads than cores (`--threads 3` on two)
/// the thread waited for may need it (a pure spin makes such a run many times slower).
pub(crate) fn spin_until(done: &dyn Fn() -> bool, abort: &AtomicBool) -> bool {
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
pub(crate) struct Progress {
    /// The last step of the job (counted from 1) whose kick-drift this thread has made.
    pub(crate) drifted: AtomicU64,
    /// The last step of the job whose pair parts that read particles of higher threads this
    /// thread has made (their next kick-drift waits for it).
    pub(crate) shared: AtomicU64,
    /// The last step of the job whose pair parts and wall contacts this thread has made.
    pub(crate) paired: AtomicU64,
    /// Per step parity: whether a particle of this thread's slots moved more than half the
    /// skin in that step's kick-drift, and the lowest centre height there (m, as bits). (A
    /// thread can be at most one step ahead of another's reading of these.)
    pub(crate) moved: [AtomicBool; 2],
    pub(crate) low: [AtomicU64; 2],
}

/// The threads' [`Progress`] (a clone starts afresh: it holds nothing between jobs).
#[derive(Debug, Default)]
pub(crate) struct Meeting(Vec<Progress>);

impl Clone for Meeting {
    fn clone(&self) -> Self {
        Meeting((0..self.0.len()).map(|_| Progress::default()).collect())
    }
}

impl World {
    /// Where the parts made ahead keep their springs.
    fn kept(&mut self) -> Kept {
        Kept {
            spring: SharedMut::new(&mut self.ahead_springs),
            roll: SharedMut::new(&mut self.ahead_rolls),
        }
    }

    /// Whether the kick-drift and the pair loop can run in one job on the team (at least two
    /// threads, and the sums and wall contacts the kick-drift reads are those the last
    /// evaluation left: preparing the pair loop first changes none of them, no particle was
    /// added or removed since); if so, prepares the pair loop, the particle loop, the balance
    /// and the springs kept for parts made ahead.
    pub(crate) fn prepare_joint_job(&mut self) -> bool {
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
        let m_roll = self.nl.roll.len();
        if self.ahead_rolls.len() != m_roll {
            self.ahead_rolls.resize(m_roll, ang_zero());
        }
        true
    }

    /// [`World::kick_drift`] and [`World::pair_forces`] of a step that leaves its last pass
    /// due, in one job on the team instead of two, with the same results bit for bit.
    ///
    /// Between the two, every thread needs every other's kick-drift: a particle that moved more
    /// than half the skin means a rebuild before any pair force. With two jobs the thread whose
    /// kick-drift ends first waits for the others; the threads' shares are cut to even out the
    /// two jobs' sum ([`Balance`]), not each job, so one thread's kick-drift can take
    /// longer than the other's while its pair loop takes as much less. Here a thread that is done with its kick-drift makes its first pair parts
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
    pub(crate) fn kick_drift_and_pairs(&mut self) -> Option<bool> {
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
        let kept = self.kept();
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
                    unsafe { pv.undo(q, kept) }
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
    /// (what a process waits for, see `scene::Process::quiet_below`) and after a step that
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
    pub(crate) fn steps_in_one_job(&mut self, k: u64, stop_below: Real) -> Option<(u64, bool)> {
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
        let kept = self.kept();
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
                        unsafe { pv.undo(q, kept) }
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
    pub(crate) fn always_zero(&self) -> bool {
        #[cfg(test)]
        return self.always_zero_bands;
        #[cfg(not(test))]
        false
    }

    /// Whether [`World::kick_drift_and_pairs`] makes every part it can ahead (a test's
    /// setting).
    pub(crate) fn always_ahead(&self) -> bool {
        #[cfg(test)]
        return self.always_ahead;
        #[cfg(not(test))]
        false
    }
}
