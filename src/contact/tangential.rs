//! Tangential sub-model: a spring with a Coulomb cap (paper eq. 7-10 for pairs, eq. 14, 17
//! for walls).
//!
//! The paper's eq. 10 gives the tangential displacement of one step, delta_s = (v_ij . s) dt.
//! We accumulate it over the life of a contact (Cundall & Strack 1979; LAMMPS
//! `gran/hooke/history`): the spring is stored per contact, keyed by the particles' ids, and
//! survives neighbour-list rebuilds. Read literally (one step's increment only) the spring force
//! would be k_s dt v_s, a viscous force of 0.14 N s/m that could never hold a pile; we do not
//! offer that reading. When |k_s delta_s| exceeds mu |F_n| the contact slips (eq. 8-9): the force
//! is capped at mu |F_n| and the spring is rescaled to the cap, as LAMMPS does.
//!
//! The spring is a [`Tangent`]: in 2-D a signed length along the contact tangent (it turns with
//! the contact, as LAMMPS's projected-and-rescaled vector does, without a square root); in 3-D a
//! vector kept in the tangent plane by [`crate::math::tangent_rotate`].

use crate::math::{tangent_cap, tangent_rotate, Real, Tangent, Vector};

/// Tangential force on body 1 (N), as a [`Tangent`], and the updated spring `spring` (m).
///
/// `vt` is the tangential relative velocity of the contact points (m/s), `fn_` the normal force
/// (N) and `n` the unit normal. The spring is first turned into the current tangent plane
/// (length kept), then advanced by `vt dt`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn spring_coulomb(
    ks: Real,
    mu: Real,
    fn_: Real,
    n: &Vector,
    vt: Tangent,
    spring: &mut Tangent,
    dt: Real,
) -> Tangent {
    let s = tangent_rotate(*spring, n) + vt * dt;
    // Slip: eq. 9, F_s = mu |F_n| in the direction of the trial force; spring at the cap,
    // -F_s / k_s, as a product with 1 / k_s (within an ulp of the quotient; the pair loop's
    // vector division cost 6 % of it, and the compiler hoists the reciprocal out of loops).
    let (ft, slip) = tangent_cap(-s * ks, mu * fn_.abs());
    *spring = if slip { -ft * (1.0 / ks) } else { s };
    ft
}
