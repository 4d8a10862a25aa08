//! The pair loop's view of the world: per part of the neighbour list its pairs, outputs and the
//! particles it reads, made by the pair kernel.

use crate::contact::ContactLaw;
use crate::math::{AngVector, Real, Tangent, Vector};
use crate::pairs::kernel::{self, PairInput, PairOutput, PairSum, PAIR_PARTS};
use crate::parallel::SharedMut;
use std::ops::Range;

/// The pair loop's view: per part of the list ([`PAIR_PARTS`]) its pairs, its outputs, and the
/// particles it reads.
#[derive(Clone, Copy)]
pub(crate) struct PairView {
    pub(crate) kernel: kernel::PairKernel,
    pub(crate) law: ContactLaw,
    pub(crate) dt: Real,
    /// Positions (m), velocities (m/s), angular velocities (rad/s): read only, as raw views
    /// because other stages of a step write them at other times.
    pub(crate) pos: SharedMut<Vector>,
    pub(crate) vel: SharedMut<Vector>,
    pub(crate) omega: SharedMut<AngVector>,
    pub(crate) radius: SharedMut<Real>,
    pub(crate) first: SharedMut<u32>,
    pub(crate) second: SharedMut<u32>,
    pub(crate) eta: SharedMut<Real>,
    pub(crate) reach2: SharedMut<Real>,
    pub(crate) spring: SharedMut<Tangent>,
    /// Rolling springs (N m), with rolling resistance; else empty.
    pub(crate) roll: SharedMut<AngVector>,
    pub(crate) force: SharedMut<Vector>,
    pub(crate) acc: SharedMut<PairSum>,
    pub(crate) part_slots: SharedMut<Range<usize>>,
    pub(crate) part_near: [usize; PAIR_PARTS],
    pub(crate) record: bool,
    /// The sums are zero already (`World::acc_zero`).
    pub(crate) zeroed: bool,
}

/// Where the springs of the parts made ahead are kept, to be put back ([`PairView::undo`]):
/// per pair of the list its tangential spring (m) and, with rolling resistance, its rolling
/// spring (N m; else empty).
#[derive(Clone, Copy)]
pub(crate) struct Kept {
    pub(crate) spring: SharedMut<Tangent>,
    pub(crate) roll: SharedMut<AngVector>,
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
    pub(crate) unsafe fn parts_ahead(
        &self,
        parts: Range<usize>,
        mine: &Range<usize>,
        kept: Kept,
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
            kept.spring
                .range(r.clone())
                .copy_from_slice(self.spring.get(r.clone()));
            if !self.roll.is_empty() {
                kept.roll.range(r.clone()).copy_from_slice(self.roll.get(r));
            }
            self.part(ahead);
            ahead += 1;
        }
        ahead
    }

    /// The pairs of part `q` (indices into the list).
    pub(crate) fn pairs(&self, q: usize) -> Range<usize> {
        let m = self.first.len();
        q * m / PAIR_PARTS..(q + 1) * m / PAIR_PARTS
    }

    /// Undoes [`PairView::part`] `q`: its springs set back to those `kept` before it, its
    /// sums zeroed. Its forces, when kept, are left: the next pair loop writes them all.
    ///
    /// # Safety
    /// As [`PairView::part`].
    pub(crate) unsafe fn undo(&self, q: usize, kept: Kept) {
        let n = self.pos.len();
        let r = self.pairs(q);
        self.spring
            .range(r.clone())
            .copy_from_slice(kept.spring.get(r.clone()));
        if !self.roll.is_empty() {
            self.roll.range(r.clone()).copy_from_slice(kept.roll.get(r));
        }
        let slots = self.part_slots.all()[q].clone();
        let acc = self.acc.range(q * n + slots.start..q * n + slots.end);
        std::ptr::write_bytes(acc.as_mut_ptr(), 0, acc.len());
    }

    /// Part `q` of the list: its sums zeroed, then its pairs.
    ///
    /// # Safety
    /// Nothing may write the particles' positions, velocities or angular velocities meanwhile,
    /// nor another thread this part's outputs.
    pub(crate) unsafe fn part(&self, q: usize) {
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
            roll: if self.roll.is_empty() {
                &mut []
            } else {
                self.roll.range(r.clone())
            },
            force: self.record.then(|| self.force.range(r.clone())),
            acc: self.acc.range(acc),
            slot0: slots.start,
        };
        // Zero bytes are the zero record (+0.0 everywhere); this is a plain memset, where a
        // loop of stores costs a few % of a step. Skipped when the last sums were added up,
        // which zeroed them.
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
