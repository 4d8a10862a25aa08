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

use crate::math::{Real, Vector};

/// Tangential force on body 1 (N) and the updated spring `spring` (m).
///
/// `vt` is the tangential relative velocity of the contact points (m/s), `fn_` the normal force
/// (N) and `n` the unit normal. The spring is first rotated into the current tangent plane
/// (its normal part removed, length kept), then advanced by `vt dt`.
#[inline(always)]
pub fn spring_coulomb(
    ks: Real,
    mu: Real,
    fn_: Real,
    n: &Vector,
    vt: &Vector,
    spring: &mut Vector,
    dt: Real,
) -> Vector {
    // Keep the stored spring tangent to the (rotated) contact plane, preserving its length.
    let len2 = spring.norm_squared();
    if len2 > 0.0 {
        let proj = *spring - n * spring.dot(n);
        let p2 = proj.norm_squared();
        *spring = if p2 > 0.0 {
            proj * (len2 / p2).sqrt()
        } else {
            Vector::zeros()
        };
    }
    *spring += vt * dt;
    let mut ft = -*spring * ks;
    let cap = mu * fn_.abs();
    let f2 = ft.norm_squared();
    if f2 > cap * cap {
        // Slip: eq. 9, F_s = mu |F_n| in the direction of the trial force; spring at the cap.
        ft *= cap / f2.sqrt();
        *spring = -ft / ks;
    }
    ft
}
