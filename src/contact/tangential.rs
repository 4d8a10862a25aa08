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
//! The spring is a [`crate::math::Tangent`]: in 2-D a signed length along the contact tangent
//! (it turns with the contact, as LAMMPS's projected-and-rescaled vector does, without a square
//! root); in 3-D a vector kept in the tangent plane by [`crate::math::l_tangent_rotate`].

use super::LawLanes;
use crate::math::lanes::Lane;
use crate::math::{
    l_tangent_add, l_tangent_cap, l_tangent_neg, l_tangent_rotate, l_tangent_scale,
    l_tangent_select, LTangent, LVector,
};

/// Tangential force on body 1 (N) and the updated spring (m), per lane.
///
/// `vt` is the tangential relative velocity of the contact points (m/s), `fn_` the normal force
/// (N) and `n` the unit normal. The spring is first turned into the current tangent plane
/// (length kept), then advanced by `vt dt`; the trial force `-k_s s` is capped at `mu |F_n|`
/// (eq. 9), and a slipping spring set to the cap, `-F_s / k_s` (a product with `1 / k_s`).
#[inline(always)]
pub fn spring_coulomb<L: Lane>(
    law: &LawLanes<L>,
    fn_: L,
    n: &LVector<L>,
    vt: LTangent<L>,
    spring: LTangent<L>,
) -> (LTangent<L>, LTangent<L>) {
    let s = l_tangent_add(l_tangent_rotate(spring, n), l_tangent_scale(vt, law.dt));
    let (ft, slip) = l_tangent_cap(
        l_tangent_scale(l_tangent_neg(s), law.ks),
        law.mu * fn_.abs(),
    );
    let at_cap = l_tangent_scale(l_tangent_neg(ft), law.ks_inv);
    (ft, l_tangent_select(slip, at_cap, s))
}
