//! How the step's work is cut among the team's threads, and how the cuts follow the threads'
//! measured times.
//!
//! The pair list is cut into [`PAIR_PARTS`] fixed parts (fixed, so that the sums are bitwise
//! the same on any number of threads). Thread `t` takes a run of whole parts,
//! `cut[t] .. cut[t + 1]`, and with them the particles whose pairs lie there: the kick-drift
//! and the wall contacts of the slots from the first particle of its first part to the first
//! particle of the next thread's first part ([`Balance::slots`]). A thread so works on the
//! same particles in every loop of the step, whose data stay in its core's cache: moving only
//! the wall contacts of some particles to the other thread made them several times slower
//! there (the other core fetches those particles' data anew), and handing out the parts, wall
//! contacts and particles in pieces to whichever thread was free (work stealing) grew the
//! threads' summed work per step by more than the waits it saved (docs/performance.md).
//!
//! The cuts start even in parts. After every [`WINDOW`] steps the boundary between two
//! neighbouring threads moves by one part towards the faster one when their measured times
//! differ by more than [`MOVE_AT`] parts' time: on a host that slows one core for a while
//! (a shared host can make two threads' times differ by a factor of two for seconds) or as
//! the work moves (the upper parts' contacts open as the column
//! dilates in a discharge), the slower thread sheds a part, and takes it back when that
//! passes. A move changes the difference by about two parts' time, so from `MOVE_AT` = 1.5 it
//! cannot swing back on the same times. The same idea as LAMMPS's `fix balance` (its "shift"
//! style moves the cuts between processors by their measured loads), at the scale of one
//! shared-memory step.
//!
//! Which thread makes a part or a particle never changes its result (each writes only its own
//! elements), so the results stay bitwise those of any cut.

use crate::pairs::kernel::PAIR_PARTS;
use crate::parallel::CHUNK;
use std::ops::Range;

/// Steps between two looks at the threads' times: enough that the mean time per step is not
/// one step's noise (a few microseconds), few enough to follow a host whose load changes over
/// seconds (64 reference steps are ~6 ms).
pub const WINDOW: u32 = 64;

/// A boundary moves when the two threads' times differ by more than this many parts' time.
pub const MOVE_AT: f64 = 1.5;

/// One thread's seconds of work in the steps of a window, on a cache line of its own: the
/// threads write theirs while the others run.
#[repr(align(128))]
#[derive(Clone, Copy, Debug, Default)]
pub struct Clock {
    /// Seconds (s).
    pub busy: f64,
}

/// The cut of the pair parts among the threads, and their clocks since the last look.
#[derive(Clone, Debug)]
pub struct Balance {
    /// Thread `t` takes the parts `cut[t] .. cut[t + 1]`.
    cut: Vec<usize>,
    /// Per thread, its clock (written by that thread only, during a job).
    pub clocks: Vec<Clock>,
    steps: u32,
    /// Parts moved between threads so far.
    pub moves: u64,
    /// The cuts stay even (`SILOFLOW_BALANCE=off`, to measure what the moves give).
    frozen: bool,
}

/// Whether `SILOFLOW_BALANCE=off` keeps the cuts even (read once).
fn frozen() -> bool {
    static F: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *F.get_or_init(|| std::env::var("SILOFLOW_BALANCE").is_ok_and(|v| v == "off"))
}

impl Balance {
    /// Even cuts (in parts) for `threads` threads.
    pub fn new(threads: usize) -> Self {
        let t = threads.clamp(1, PAIR_PARTS);
        Balance {
            cut: (0..=t).map(|k| k * PAIR_PARTS / t).collect(),
            clocks: vec![Clock::default(); threads.max(1)],
            steps: 0,
            moves: 0,
            frozen: frozen(),
        }
    }

    /// Threads it cuts for.
    pub fn threads(&self) -> usize {
        self.clocks.len()
    }

    /// Thread `t`'s pair parts (none for a thread beyond the parts).
    pub fn parts(&self, t: usize) -> Range<usize> {
        match (self.cut.get(t), self.cut.get(t + 1)) {
            (Some(&a), Some(&b)) => a..b,
            _ => PAIR_PARTS..PAIR_PARTS,
        }
    }

    /// Thread `t`'s particle slots of `0..n`: from the first particle of its first part to the
    /// first particle of the next thread's first part (`part_start[q]`: the lowest first slot
    /// of part q's pairs), in whole [`CHUNK`]s; the first thread from slot 0, the last to `n`.
    /// Without parts (no pair list for these particles yet) even whole chunks. Each boundary is
    /// at least the one before (an empty part, of a list with fewer pairs than parts, starts
    /// at 0), so the threads' slots cover `0..n` once, in order.
    pub fn slots(&self, t: usize, n: usize, part_start: &[Range<usize>]) -> Range<usize> {
        let at = |k: usize| -> usize {
            let c = self.cut.get(k).copied().unwrap_or(PAIR_PARTS);
            if c == 0 {
                0
            } else if c >= PAIR_PARTS {
                n
            } else if part_start.len() == PAIR_PARTS {
                (part_start[c].start / CHUNK * CHUNK).min(n)
            } else {
                (n.div_ceil(CHUNK) * c / PAIR_PARTS * CHUNK).min(n)
            }
        };
        let a = (1..=t).map(at).fold(0, usize::max);
        a..a.max(at(t + 1))
    }

    /// Puts the boundaries at `cut` (thread `t` takes the parts `cut[t] .. cut[t + 1]`; from 0
    /// to [`PAIR_PARTS`], not decreasing), for tests of results that must not depend on them.
    pub fn set_cut(&mut self, cut: &[usize]) {
        assert!(cut.len() == self.cut.len() && cut[0] == 0 && cut[cut.len() - 1] == PAIR_PARTS);
        assert!(cut.windows(2).all(|w| w[0] <= w[1]), "cuts {cut:?}");
        self.cut.copy_from_slice(cut);
    }

    /// Steps until the next look at the threads' times (at least one): a job that runs
    /// several steps with the cuts fixed stops there.
    pub fn steps_to_look(&self) -> u32 {
        WINDOW.saturating_sub(self.steps).max(1)
    }

    /// After a step: every [`WINDOW`] steps, a look at the threads' times (see the module).
    pub fn step_done(&mut self) {
        self.steps += 1;
        if self.steps < WINDOW {
            return;
        }
        if !self.frozen {
            self.look();
        }
        self.steps = 0;
        self.clocks.fill(Clock::default());
    }

    /// Moves each boundary between neighbouring threads by a part towards the faster thread
    /// where their times differ by more than [`MOVE_AT`] parts' time (each keeps a part).
    fn look(&mut self) {
        let parts = self.cut.len() - 1;
        for t in 0..parts.saturating_sub(1) {
            let (ta, tb) = (self.clocks[t].busy, self.clocks[t + 1].busy);
            let (pa, pb) = (self.parts(t).len(), self.parts(t + 1).len());
            let part = (ta + tb) / (pa + pb).max(1) as f64;
            if tb - ta > MOVE_AT * part && pb > 1 {
                self.cut[t + 1] += 1;
                self.moves += 1;
            } else if ta - tb > MOVE_AT * part && pa > 1 {
                self.cut[t + 1] -= 1;
                self.moves += 1;
            }
        }
    }
}

#[cfg(all(test, not(dim3)))]
mod tests {
    use super::*;

    /// Whatever the cuts, the threads' parts and slots cover every part and slot once, in order,
    /// also where a list has fewer pairs than parts (empty parts, whose bands are `0..0`).
    #[test]
    fn the_cuts_cover_every_part_and_slot_once() {
        let starts: Vec<Range<usize>> = (0..PAIR_PARTS).map(|q| q * 900..q * 900 + 1000).collect();
        let few: Vec<Range<usize>> = (0..PAIR_PARTS)
            .map(|q| {
                if q % 3 == 1 {
                    400 * q..400 * q + 50
                } else {
                    0..0
                }
            })
            .collect();
        let mut cuts: Vec<Vec<usize>> = vec![vec![0, PAIR_PARTS]];
        for a in 0..=PAIR_PARTS {
            cuts.push(vec![0, a, PAIR_PARTS]);
            for b in a..=PAIR_PARTS {
                cuts.push(vec![0, a, b, PAIR_PARTS]);
            }
        }
        for cut in &cuts {
            let threads = cut.len() - 1;
            let mut b = Balance::new(threads);
            b.set_cut(cut);
            for n in [0, 100, 7500] {
                for s in [&starts[..], &few[..], &[]] {
                    let (mut p, mut x) = (0, 0);
                    for t in 0..threads {
                        let (q, r) = (b.parts(t), b.slots(t, n, s));
                        assert_eq!((q.start, r.start), (p, x), "cut {cut:?}, thread {t}, n {n}");
                        assert!(r.start.is_multiple_of(CHUNK) || r.start == n);
                        (p, x) = (q.end, r.end);
                    }
                    assert_eq!((p, x), (PAIR_PARTS, n), "cut {cut:?}");
                }
            }
        }
    }

    /// Two threads whose parts cost the same, the second on a core 1.6x slower: it sheds a
    /// part (3 x 1.6 = 4.8 against 5: even within a part), and no more; when its core is fast
    /// again the part comes back.
    #[test]
    fn a_part_moves_to_the_faster_thread_and_back() {
        let mut b = Balance::new(2);
        let run = |b: &mut Balance, slow: f64| {
            for _ in 0..10 * WINDOW {
                b.clocks[0].busy += b.parts(0).len() as f64 * 1e-6;
                b.clocks[1].busy += b.parts(1).len() as f64 * 1e-6 * slow;
                b.step_done();
            }
        };
        run(&mut b, 1.6);
        assert_eq!((b.parts(0), b.moves), (0..5, 1));
        run(&mut b, 1.0);
        assert_eq!((b.parts(0), b.moves), (0..4, 2));
        // Within 1.5 parts' time nothing moves: 4 x 1.3 = 5.2 against 4.
        run(&mut b, 1.3);
        assert_eq!(b.moves, 2);
    }
}
