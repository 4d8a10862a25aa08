//! Rolling sub-model: the elastic-plastic spring-dashpot (EPSD) rolling resistance, "model
//! type C" of Ai, Chen, Rotter & Ooi (2011), "Assessment of rolling resistance models in
//! discrete element simulations", Powder Technology 206, 269-282, as LIGGGHTS codes it
//! (`rolling_friction epsd`, rolling_model_epsd.h), without its viscous part.
//!
//! A rolling spring torque M_r is kept per contact, like the tangential spring, and advanced by
//! the relative rotation of the step: M_r += -k_r omega_rel dt, with omega_rel = omega_1 -
//! omega_2 (a wall does not turn) and, in 3-D, only its part in the tangent plane (no twisting
//! torque). It is capped at the full mobilisation torque |M_r| <= mu_r R_r |F_n|, which a
//! rolling body meets at once and keeps: a rolling resistance of mu_r R_r |F_n|, so that a
//! sphere rests on a slope up to tan(theta) = mu_r and rolls down a steeper one at
//! a = 5/7 g (sin theta - mu_r cos theta). R_r = r_1 r_2 / (r_1 + r_2) is the rolling radius
//! (the particle's radius r against a wall), and k_r = 2.25 k_n mu_r^2 R_r^2 the rolling
//! stiffness of Ai et al. (LIGGGHTS `epsd`; its `epsd2`, after Iwashita & Oda, takes
//! k_r = k_t R_r^2 instead).
//!
//! Left out: Ai et al.'s viscous rolling damping M_d = -C_r omega_rel (LIGGGHTS `epsd`'s
//! `coeffRollVisc`, off at full mobilisation, and absent from `epsd2`). Below the cap a resting
//! contact's rolling spring is then undamped: a bean on a slope below tan(theta) = mu_r rocks
//! about its rest by a rotation of M / k_r, a fraction of a micrometre at its surface.
//!
//! The torque M_r acts on body 1 and -M_r on body 2. Like the tangential spring, the history
//! is a torque, not an angle, so a change of k_n or mu_r does not jolt a contact; in 3-D it is
//! turned into the current tangent plane each step, its length kept (as LAMMPS `rolling sds`
//! turns its rolling displacement), so that no twisting torque builds up as a contact rolls
//! around.

use super::LawLanes;
use crate::math::lanes::Lane;
use crate::math::{l_ang_cap, l_ang_rolling, l_ang_rotate, l_ang_scale, l_ang_sub, LAng, LVector};

/// Prefactor of the rolling stiffness, k_r = 2.25 k_n mu_r^2 R_r^2 (-): Ai et al. (2011),
/// model type C, for spheres; LIGGGHTS `rolling_friction epsd` uses the same.
pub const ROLLING_STIFFNESS_PREFACTOR: crate::math::Real = 2.25;

/// What the rolling sub-model needs of a contact, per lane.
#[derive(Clone, Copy, Debug)]
pub struct Rolling<L> {
    /// Relative angular velocity omega_1 - omega_2 (rad/s); against a wall, the particle's.
    pub w_rel: LAng<L>,
    /// Rolling radius R_r (m): r_1 r_2 / (r_1 + r_2), or the particle's radius at a wall.
    pub radius: L,
    /// The rolling spring torque on body 1 after the last step (N m).
    pub torque: LAng<L>,
}

/// Rolling resistance torque on body 1 (N m) of contacts with normal force `fn_` (N) and unit
/// normals `n`, per lane; it is also the spring carried to the next step.
///
/// EPSD (Ai et al. 2011, model type C, spring part): the stored torque turned into the current
/// tangent plane, plus -k_r omega_rel dt with k_r = 2.25 k_n mu_r^2 R_r^2, capped at
/// mu_r R_r |F_n| (scaled down to the cap, as the tangential spring's Coulomb cap).
#[inline(always)]
pub fn spring_torque<L: Lane>(
    law: &LawLanes<L>,
    fn_: L,
    n: &LVector<L>,
    r: &Rolling<L>,
) -> LAng<L> {
    let kr = law.kr_per_r2 * (r.radius * r.radius);
    let turned = l_ang_rotate(r.torque, n);
    let trial = l_ang_sub(turned, l_ang_scale(l_ang_rolling(r.w_rel, n), kr * law.dt));
    l_ang_cap(trial, law.mu_r * r.radius * fn_.abs())
}

/// Rolling stiffness k_r (N m / rad) of a contact of rolling radius `r_r` (m):
/// 2.25 k_n mu_r^2 R_r^2 (Ai et al. 2011, model type C), for `kn` (N/m) and `mu_r` (-).
pub fn stiffness(
    kn: crate::math::Real,
    mu_r: crate::math::Real,
    r_r: crate::math::Real,
) -> crate::math::Real {
    ROLLING_STIFFNESS_PREFACTOR * kn * mu_r * mu_r * r_r * r_r
}
