//! The forces of a pair loop as it left them, added up per particle (eq. 3): the pair parts'
//! sums in part order, then the wall contacts.

use super::slots_in;
use crate::math::{ang_zero, AngVector, Vector};
use crate::pairs::kernel::{PairSum, PAIR_PARTS};
use crate::parallel::SharedMut;
use std::ops::Range;

/// The forces of the last evaluation as the pair loop left them: per part of the pair list its
/// sums ([`PAIR_PARTS`] bands of slots), and the wall contacts of the particles near a wall
/// (`World::wall_f`). Adding them up is eq. 3.
#[derive(Clone, Copy)]
pub(crate) struct Sums {
    pub(crate) acc: SharedMut<PairSum>,
    /// Zero the sums once read (the view consumes them).
    pub(crate) clear: bool,
    pub(crate) part_slots: SharedMut<Range<usize>>,
    pub(crate) wall_candidates: SharedMut<u32>,
    pub(crate) wall_mask: SharedMut<u64>,
    pub(crate) wall_f: SharedMut<Vector>,
    pub(crate) wall_t: SharedMut<AngVector>,
}

impl Sums {
    /// The wall candidates among the slots `r` (in slot order: a sub-slice).
    ///
    /// # Safety
    /// Nothing may write the candidates meanwhile.
    pub(crate) unsafe fn candidates(&self, r: Range<usize>) -> &[u32] {
        slots_in(self.wall_candidates.all(), r)
    }

    /// The forces (N) and torques (N m) of the slots `r` into `fo`, `to` (from slot
    /// `r.start`): the parts' sums in part order, then the wall contacts of the candidates
    /// `cand` (from the first at or after `r.start`). Returns the candidates after `r`.
    ///
    /// # Safety
    /// Nothing may write the sums of the parts covering `r`, nor the wall contacts, meanwhile.
    #[inline(always)]
    pub(crate) unsafe fn add_up<'c>(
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
pub(crate) unsafe fn sum_bands(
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
