//! The kick-drift's view of the particles: the first stage of a velocity-Verlet step, with the
//! last step's pass due made on the way.

use super::sums::Sums;
use super::{PendingKick, UPDATE_BLOCK};
use crate::integrate::{self, VerletRun};
use crate::math::{ang_zero, AngVector, Orientation, Real, Vector};
use crate::parallel::SharedMut;
use std::ops::Range;

/// The kick-drift's view of the particles (the first stage of a velocity-Verlet step), for
/// any range of slots: raw views of what it writes, the rest read only.
#[derive(Clone, Copy)]
pub(crate) struct DriftView {
    pub(crate) x: SharedMut<Vector>,
    pub(crate) v: SharedMut<Vector>,
    pub(crate) rot: SharedMut<Orientation>,
    pub(crate) om: SharedMut<AngVector>,
    /// Forces (N) and torques (N m), read where no pass is due (else they are added up anew).
    pub(crate) f: SharedMut<Vector>,
    pub(crate) t: SharedMut<AngVector>,
    /// The last evaluation's forces as the pair loop left them.
    pub(crate) sums_of: Sums,
    pub(crate) im: SharedMut<Real>,
    pub(crate) ii: SharedMut<Real>,
    pub(crate) xb: SharedMut<Vector>,
    /// The last step's last pass, if it was left due.
    pub(crate) due: Option<PendingKick>,
    /// Gravity (m/s^2), time step (s), half the skin squared (m^2).
    pub(crate) g: Vector,
    pub(crate) dt: Real,
    pub(crate) half_skin2: Real,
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
    pub(crate) unsafe fn run(&self, r: Range<usize>) -> (bool, Real) {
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

    /// [`integrate::verlet_kick_drift_run`] over the slots `s` (with the half-kick due), with
    /// the forces (N) and torques (N m) given, or else the particles' own.
    ///
    /// # Safety
    /// As [`DriftView::run`].
    #[inline(always)]
    pub(crate) unsafe fn drift(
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
        let rep = integrate::verlet_kick_drift_run(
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
