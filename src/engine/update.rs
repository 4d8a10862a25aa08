//! The particle loop's view: the forces added up, gravity and the integrator's update.

use super::sums::Sums;
use super::UPDATE_BLOCK;
use crate::engine::particles::Particles;
use crate::integrate::{self, Integrator, TwoStep, VerletRun};
use crate::math::{AngVector, Orientation, Real, Vector, UP};
use crate::parallel::SharedMut;
use std::ops::Range;

/// The particle loop's view: for any range of slots the pair sums, the wall contacts and the
/// integrator's update.
#[derive(Clone, Copy)]
pub(crate) struct UpdateView {
    pub(crate) x: SharedMut<Vector>,
    pub(crate) v: SharedMut<Vector>,
    pub(crate) rot: SharedMut<Orientation>,
    pub(crate) om: SharedMut<AngVector>,
    pub(crate) px: SharedMut<Vector>,
    pub(crate) pv: SharedMut<Vector>,
    pub(crate) prot: SharedMut<Orientation>,
    pub(crate) pom: SharedMut<AngVector>,
    pub(crate) fo: SharedMut<Vector>,
    pub(crate) to: SharedMut<AngVector>,
    pub(crate) im: SharedMut<Real>,
    pub(crate) ii: SharedMut<Real>,
    pub(crate) xb: SharedMut<Vector>,
    /// The pair parts' sums and the wall contacts of the last evaluation, read.
    pub(crate) sums_of: Sums,
    pub(crate) integ: Integrator,
    /// Time step (s), gravity (m/s^2), half the skin squared (m^2).
    pub(crate) dt: Real,
    pub(crate) g: Vector,
    pub(crate) first_two_step: bool,
    pub(crate) half_skin2: Real,
    /// Velocity Verlet's second half-kick.
    pub(crate) kick: bool,
    /// A two-step scheme's update.
    pub(crate) two_step: bool,
}

impl UpdateView {
    /// A view of the particles `p` that adds up the forces of `sums_of` and updates nothing
    /// (set `kick` or `two_step`, with `first_two_step` and `half_skin2`, for an update).
    pub(crate) fn over(
        p: &mut Particles,
        sums_of: Sums,
        integ: Integrator,
        dt: Real,
        g: Vector,
    ) -> Self {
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
    pub(crate) unsafe fn run(&self, r: Range<usize>) -> (bool, Real) {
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
                integrate::verlet_kick_run(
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
                    lowest = lowest.min(x[b][UP]);
                }
            }
        }
        (moved, lowest)
    }
}
