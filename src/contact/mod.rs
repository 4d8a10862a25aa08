//! The paper's contact law (eq. 4-17), split the LAMMPS GRANULAR way into a normal sub-model
//! ([`normal`]), a tangential sub-model ([`tangential`]) and a damping convention ([`damping`]).
//!
//! A [`ContactLaw`] holds the parameters of one contact type (particle-particle or
//! particle-wall, Table 1's two columns). The per-contact kinematics shared by both types live
//! in [`contact_force`]: given the unit normal, the overlap, the relative velocity of the
//! contact points and the stored tangential spring, it returns the force on the first body and
//! updates the spring in place.

pub mod damping;
pub mod normal;
pub mod tangential;

pub use damping::Damping;

use crate::math::{tangent_of, tangent_vector, tangent_zero, Real, Tangent, Vector};

/// Parameters of one contact type (Table 1: particle-particle or particle-wall column).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ContactLaw {
    /// Normal spring stiffness k_n (N/m), eq. 6 / eq. 13.
    pub kn: Real,
    /// Tangential spring stiffness k_s (N/m), eq. 8.
    pub ks: Real,
    /// Coulomb friction coefficient mu (-), eq. 8-9 / eq. 14.
    pub mu: Real,
    /// Normal damping, in one of the three conventions.
    pub damping: Damping,
}

impl ContactLaw {
    /// Absolute normal damping coefficient eta_n (N s/m) for a contact of reduced mass `m_eff` (kg).
    #[inline(always)]
    pub fn eta(&self, m_eff: Real) -> Real {
        self.damping.eta(self.kn, m_eff)
    }

    /// Whether the tangential sub-model does anything (zero friction skips its bookkeeping).
    #[inline(always)]
    pub fn has_friction(&self) -> bool {
        self.mu > 0.0 && self.ks > 0.0
    }
}

/// Result of one contact evaluation.
#[derive(Clone, Copy, Debug)]
pub struct ContactForce {
    /// Total contact force on the first body (N).
    pub force: Vector,
    /// Normal force magnitude along `n` (N); positive is repulsive.
    pub fn_: Real,
    /// Tangential force on the first body (N), in the tangent plane of `n`.
    pub ft: Tangent,
}

/// Force on body 1 of a contact (paper eq. 4, 6, 8-10 for pairs; eq. 11, 13-17 for walls).
///
/// - `n`: unit normal pointing from body 2 (or the wall) towards body 1;
/// - `overlap`: delta_n >= 0 (m), eq. 5 / eq. 15-16;
/// - `v_rel`: velocity of body 1's contact point relative to body 2's (m/s), eq. 7 / eq. 17;
/// - `eta`: absolute normal damping (N s/m) of this contact;
/// - `spring`: the tangential spring (m), carried between steps and updated here;
/// - `dt`: time step (s).
#[inline(always)]
pub fn contact_force(
    law: &ContactLaw,
    n: &Vector,
    overlap: Real,
    v_rel: &Vector,
    eta: Real,
    spring: &mut Tangent,
    dt: Real,
) -> ContactForce {
    let vn = v_rel.dot(n);
    let fn_ = normal::spring_dashpot(law.kn, eta, overlap, vn);
    let ft = if law.has_friction() {
        tangential::spring_coulomb(law.ks, law.mu, fn_, n, tangent_of(v_rel, n), spring, dt)
    } else {
        tangent_zero()
    };
    ContactForce {
        force: n * fn_ + tangent_vector(ft, n),
        fn_,
        ft,
    }
}
