//! The one place where loops go parallel.
//!
//! A step of 7,500 particles takes a few tens of microseconds, about what it costs to wake a
//! sleeping thread pool, so the step does not fork and join a pool per loop. A [`Team`] keeps
//! its helper threads alive across steps instead: they live on a rayon pool of their own and
//! spin (then yield, then park) on an epoch counter between jobs; [`Team::for_each_chunk`]
//! hands them one loop and returns when every chunk is done. No lock is taken and nothing is
//! allocated per loop.
//!
//! Every parallel loop of the step writes only per-element results (plus per-chunk "any"
//! flags and minima), so results are bitwise identical on any number of threads. Loops are
//! split statically: thread t always runs the same share, so it works on the particles whose
//! data it touched in the previous loop.
//! [`SharedMut`] hands each chunk a mutable view of its own sub-range of an array.

pub mod balance;

use std::cell::UnsafeCell;
use std::ops::Range;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, OnceLock};
use std::time::{Duration, Instant};

/// Elements per chunk of a parallel loop. Small, so that the static split gives every thread
/// nearly the same number of elements (with 512, 7,500 particles split 3,584 / 3,916 on two
/// threads and the first waited 9 % of each loop); large enough that a chunk's vector loops
/// run at full width and its overhead (one call) stays below 1 %.
pub const CHUNK: usize = 64;

/// Number of chunks [`Team::for_each_chunk`] makes of `n` elements.
pub fn chunk_count(n: usize) -> usize {
    n.div_ceil(CHUNK)
}

/// How long an idle helper spins before it yields, and yields before it parks.
const SPIN: Duration = Duration::from_micros(300);
const YIELD: Duration = Duration::from_millis(5);

type Job = *const (dyn Fn(usize) + Sync + 'static);

struct Shared {
    /// Bumped once per job; helpers run the job when they see a new value.
    epoch: AtomicU64,
    /// Helpers that finished the current job.
    done: AtomicUsize,
    /// The current job; written only while no helper is running one.
    job: UnsafeCell<Option<Job>>,
    /// A job is being run (guards against two callers sharing one team at once).
    busy: AtomicBool,
    quit: AtomicBool,
    panicked: AtomicBool,
    /// Run every job on the caller alone (see [`Team::set_serial`]).
    serial: AtomicBool,
    /// Per helper: it is parked (or about to park) and must be unparked.
    sleeping: Vec<AtomicBool>,
    threads: Vec<OnceLock<std::thread::Thread>>,
}

// SAFETY: `job` is written by the caller of `run` only while `busy` is held and no helper is
// inside a job (all counted in `done`), and read by helpers only after they observed the epoch
// bump that published it (Release/Acquire).
unsafe impl Sync for Shared {}
unsafe impl Send for Shared {}

/// Threads that live across steps and run the step's loops together with the caller.
pub struct Team {
    shared: Arc<Shared>,
    size: usize,
    _pool: Option<rayon::ThreadPool>,
}

impl std::fmt::Debug for Team {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Team({} threads)", self.size)
    }
}

impl Team {
    /// A team of `threads` threads: the caller plus `threads - 1` helpers (none for 1).
    pub fn new(threads: usize) -> Self {
        let size = threads.max(1);
        let helpers = size - 1;
        let shared = Arc::new(Shared {
            epoch: AtomicU64::new(0),
            done: AtomicUsize::new(0),
            job: UnsafeCell::new(None),
            busy: AtomicBool::new(false),
            quit: AtomicBool::new(false),
            panicked: AtomicBool::new(false),
            serial: AtomicBool::new(false),
            sleeping: (0..helpers).map(|_| AtomicBool::new(false)).collect(),
            threads: (0..helpers).map(|_| OnceLock::new()).collect(),
        });
        let pool = if helpers > 0 {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(helpers)
                .thread_name(|i| format!("siloflow-team-{}", i + 1))
                .build()
                .expect("could not start the team's threads");
            for h in 0..helpers {
                let s = shared.clone();
                pool.spawn(move || helper(s, h));
            }
            // Wait until every helper has registered its thread handle (for unparking).
            while shared.threads.iter().any(|t| t.get().is_none()) {
                std::thread::yield_now();
            }
            Some(pool)
        } else {
            None
        };
        Team {
            shared,
            size,
            _pool: pool,
        }
    }

    /// Threads in the team, the caller included.
    pub fn size(&self) -> usize {
        self.size
    }

    /// With `on`, every job runs on the caller alone, its parts in turn (the same results: each
    /// part writes its own elements), and the helpers go idle; for work too small to share.
    pub fn set_serial(&self, on: bool) {
        self.shared.serial.store(on, Ordering::Relaxed);
    }

    /// Runs `f(thread)` once on every thread of the team (the caller is thread 0) and returns
    /// when all are done. If the team is already busy (another caller), runs every part on the
    /// caller in turn.
    pub fn run(&self, f: &(dyn Fn(usize) + Sync)) {
        if !self.run_concurrent(f) {
            for t in 0..self.size {
                f(t);
            }
        }
    }

    /// Runs `f(thread)` once on every thread of the team at the same time and returns true when
    /// all are done, or runs nothing and returns false where that cannot be had: a team of one,
    /// a serial team ([`Team::set_serial`]), or one busy with another caller. For jobs whose
    /// threads wait on each other (which [`Team::run`]'s fallback, the parts in turn on the
    /// caller, would deadlock).
    pub fn run_concurrent(&self, f: &(dyn Fn(usize) + Sync)) -> bool {
        let s = &*self.shared;
        if self.size == 1
            || s.serial.load(Ordering::Relaxed)
            || s.busy
                .compare_exchange(false, true, Ordering::Acquire, Ordering::Relaxed)
                .is_err()
        {
            return false;
        }
        // SAFETY: the lifetime is erased only for the duration of this call: we wait below
        // until every helper has finished with the job before returning (also on panic).
        let job: Job = unsafe { std::mem::transmute::<&(dyn Fn(usize) + Sync), Job>(f) };
        s.done.store(0, Ordering::Relaxed);
        unsafe { *s.job.get() = Some(job) };
        s.epoch.fetch_add(1, Ordering::SeqCst);
        for (h, sl) in s.sleeping.iter().enumerate() {
            if sl.load(Ordering::SeqCst) {
                if let Some(t) = s.threads[h].get() {
                    t.unpark();
                }
            }
        }
        let mine = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| f(0)));
        let helpers = self.size - 1;
        let t0 = Instant::now();
        let mut spins = 0u32;
        let mut yielding = false;
        while s.done.load(Ordering::Acquire) < helpers {
            spins = spins.wrapping_add(1);
            if !yielding && spins.is_multiple_of(1024) && t0.elapsed() > SPIN {
                yielding = true;
            }
            if yielding {
                std::thread::yield_now();
            } else {
                std::hint::spin_loop();
            }
        }
        unsafe { *s.job.get() = None };
        let helper_panicked = s.panicked.swap(false, Ordering::Relaxed);
        s.busy.store(false, Ordering::Release);
        if let Err(p) = mine {
            std::panic::resume_unwind(p);
        }
        if helper_panicked {
            panic!("a team thread panicked in a parallel loop");
        }
        true
    }

    /// Runs `f(chunk, range)` on the consecutive chunks of `0..n` ([`CHUNK`] elements each).
    /// Thread `t` of `T` takes the chunks `t C / T .. (t + 1) C / T` of the `C` chunks, always
    /// the same ones for the same `n`, so that each thread keeps working on the particles (and
    /// pairs) it worked on in the previous loop, whose data sit in its own cache. `f` must write
    /// only to its own chunk's elements (see [`SharedMut`]).
    #[inline]
    pub fn for_each_chunk<F>(&self, n: usize, f: F)
    where
        F: Fn(usize, Range<usize>) + Sync,
    {
        self.for_each_index(n.div_ceil(CHUNK), |c| {
            f(c, c * CHUNK..((c + 1) * CHUNK).min(n))
        });
    }

    /// Runs `f(span, range)` once per thread of the team: span `t` is the range of the chunks
    /// that [`Team::for_each_chunk`] gives thread `t` (the same split, as one range, so a loop
    /// pays its per-call costs once per thread rather than once per chunk). `f` must write only
    /// to its own range's elements and to per-span results (index `span` of [`Team::size`]).
    #[inline]
    pub fn for_each_span<F>(&self, n: usize, f: F)
    where
        F: Fn(usize, Range<usize>) + Sync,
    {
        if self.size == 1 {
            f(0, 0..n);
            return;
        }
        self.run(&|t| f(t, self.span(t, n)));
    }

    /// The slots thread `t` takes in [`Team::for_each_span`] of `n` elements (its chunks of
    /// [`Team::for_each_chunk`], as one range).
    pub fn span(&self, t: usize, n: usize) -> Range<usize> {
        let (c, size) = (chunk_count(n), self.size);
        (t * c / size * CHUNK).min(n)..((t + 1) * c / size * CHUNK).min(n)
    }

    /// Runs `f(index)` for every index in `0..count`; thread `t` of `T` takes the indices
    /// `t count / T .. (t + 1) count / T`, in order.
    pub fn for_each_index<F>(&self, count: usize, f: F)
    where
        F: Fn(usize) + Sync,
    {
        if self.size == 1 || count < 2 {
            (0..count).for_each(f);
            return;
        }
        let size = self.size;
        self.run(&|t| (t * count / size..(t + 1) * count / size).for_each(&f));
    }
}

impl Drop for Team {
    fn drop(&mut self) {
        let s = &*self.shared;
        s.quit.store(true, Ordering::SeqCst);
        for t in s.threads.iter().filter_map(|t| t.get()) {
            t.unpark();
        }
    }
}

/// A helper's life: wait for a new epoch (spin, then yield, then park), run the job, report.
fn helper(s: Arc<Shared>, h: usize) {
    let _ = s.threads[h].set(std::thread::current());
    let tid = h + 1;
    // Epoch 0 is the one before the first job: no job runs before every helper registered.
    let mut seen = 0;
    loop {
        let t0 = Instant::now();
        let mut spins = 0u32;
        loop {
            let e = s.epoch.load(Ordering::Acquire);
            if e != seen {
                seen = e;
                break;
            }
            if s.quit.load(Ordering::Relaxed) {
                return;
            }
            spins = spins.wrapping_add(1);
            if !spins.is_multiple_of(1024) {
                std::hint::spin_loop();
                continue;
            }
            let idle = t0.elapsed();
            if idle < SPIN {
                std::hint::spin_loop();
            } else if idle < YIELD {
                std::thread::yield_now();
            } else {
                s.sleeping[h].store(true, Ordering::SeqCst);
                if s.epoch.load(Ordering::SeqCst) == seen && !s.quit.load(Ordering::SeqCst) {
                    std::thread::park_timeout(Duration::from_millis(2));
                }
                s.sleeping[h].store(false, Ordering::SeqCst);
            }
        }
        // SAFETY: published by `run` before the epoch bump we just observed; valid until we
        // report done.
        let job = unsafe { (*s.job.get()).expect("a job is published with its epoch") };
        let f = unsafe { &*job };
        if std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| f(tid))).is_err() {
            s.panicked.store(true, Ordering::Relaxed);
        }
        s.done.fetch_add(1, Ordering::Release);
    }
}

/// A raw view of a mutable slice that chunks of a parallel loop may split among themselves.
///
/// Safety contract: the ranges passed to [`SharedMut::range`] by concurrently running chunks
/// must be disjoint, and the slice must outlive the loop. `for_each_chunk` guarantees disjoint
/// chunk ranges.
pub struct SharedMut<T> {
    ptr: *mut T,
    len: usize,
}

// (Not derived: a raw view is copied whatever `T` is.)
impl<T> Clone for SharedMut<T> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<T> Copy for SharedMut<T> {}

unsafe impl<T: Send> Send for SharedMut<T> {}
unsafe impl<T: Send> Sync for SharedMut<T> {}

impl<T> SharedMut<T> {
    /// Wraps a mutable slice.
    pub fn new(s: &mut [T]) -> Self {
        SharedMut {
            ptr: s.as_mut_ptr(),
            len: s.len(),
        }
    }

    /// The mutable sub-slice `r`.
    ///
    /// # Safety
    /// No other live reference may overlap `r` (see the type's contract).
    #[inline(always)]
    #[allow(clippy::mut_from_ref)]
    pub unsafe fn range(&self, r: Range<usize>) -> &mut [T] {
        assert!(r.start <= r.end && r.end <= self.len);
        std::slice::from_raw_parts_mut(self.ptr.add(r.start), r.end - r.start)
    }

    /// A view of a slice that is only ever read through it ([`SharedMut::get`],
    /// [`SharedMut::all`]); writing through it is undefined behaviour.
    pub fn read_only(s: &[T]) -> Self {
        SharedMut {
            ptr: s.as_ptr() as *mut T,
            len: s.len(),
        }
    }

    /// The sub-slice `r`, to read.
    ///
    /// # Safety
    /// Nothing may write to `r` while the slice lives.
    #[inline(always)]
    pub unsafe fn get(&self, r: Range<usize>) -> &[T] {
        assert!(r.start <= r.end && r.end <= self.len);
        std::slice::from_raw_parts(self.ptr.add(r.start), r.end - r.start)
    }

    /// The whole slice, to read.
    ///
    /// # Safety
    /// Nothing may write to it while the slice lives.
    #[inline(always)]
    pub unsafe fn all(&self) -> &[T] {
        std::slice::from_raw_parts(self.ptr, self.len)
    }

    /// The address of element `k`, for a prefetch (which reads nothing and cannot fault).
    #[inline(always)]
    pub fn addr(&self, k: usize) -> *const T {
        self.ptr.wrapping_add(k)
    }

    /// Its length.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether it is empty.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn team_runs_every_chunk_once_on_any_size() {
        for threads in 1..=3 {
            let team = Team::new(threads);
            for n in [0, 1, 511, 512, 513, 5000] {
                let mut hits = vec![0u32; n];
                let h = SharedMut::new(&mut hits);
                for _ in 0..3 {
                    team.for_each_chunk(n, |_, r| {
                        for x in unsafe { h.range(r) } {
                            *x += 1;
                        }
                    });
                }
                assert!(hits.iter().all(|&x| x == 3), "threads {threads}, n {n}");
                // Spans: one per thread, the same split as the chunks, every element once.
                let mut owner = vec![usize::MAX; n];
                let o = SharedMut::new(&mut owner);
                team.for_each_span(n, |t, r| {
                    assert!(t < threads && r.start.is_multiple_of(CHUNK) || r.is_empty());
                    for x in unsafe { o.range(r) } {
                        assert_eq!(*x, usize::MAX);
                        *x = t;
                    }
                });
                let c = chunk_count(n);
                for (i, &t) in owner.iter().enumerate() {
                    let chunk = i / CHUNK;
                    assert!(t * c / threads <= chunk && chunk < (t + 1) * c / threads);
                }
            }
        }
    }

    #[test]
    fn a_serial_team_runs_every_part_on_the_caller() {
        let team = Team::new(2);
        team.set_serial(true);
        let caller = std::thread::current().id();
        let parts = AtomicUsize::new(0);
        team.run(&|_| {
            assert_eq!(std::thread::current().id(), caller);
            parts.fetch_add(1, Ordering::Relaxed);
        });
        assert_eq!(parts.load(Ordering::Relaxed), 2);
        team.set_serial(false);
        let elsewhere = AtomicUsize::new(0);
        team.run(&|_| {
            if std::thread::current().id() != caller {
                elsewhere.fetch_add(1, Ordering::Relaxed);
            }
        });
        assert_eq!(elsewhere.load(Ordering::Relaxed), 1);
    }

    #[test]
    fn team_survives_a_long_idle_gap_and_reports_panics() {
        let team = Team::new(2);
        std::thread::sleep(Duration::from_millis(30)); // helpers park
        let count = AtomicUsize::new(0);
        team.run(&|_| {
            count.fetch_add(1, Ordering::Relaxed);
        });
        assert_eq!(count.load(Ordering::Relaxed), 2);
        let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            team.run(&|t| {
                if t == 1 {
                    panic!("boom")
                }
            })
        }));
        assert!(r.is_err());
        team.run(&|_| {
            count.fetch_add(1, Ordering::Relaxed);
        });
        assert_eq!(count.load(Ordering::Relaxed), 4);
    }
}
