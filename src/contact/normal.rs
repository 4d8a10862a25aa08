//! Normal sub-model: the linear spring-dashpot of the paper's eq. 5-6 (pairs) and eq. 13,
//! 15-16 (walls), the Voigt model of Cundall & Strack (1979).

use crate::math::lanes::Lane;

/// Normal force magnitude (N) along the contact normal, positive repulsive, per lane.
///
/// Paper eq. 6, F_n = -k_n delta_n + eta_n (v_ij . n), written for the force on body 1 with
/// `n` pointing from body 2 to body 1: `kn * overlap - eta * vn`, where `vn = v_rel . n` is
/// positive when the bodies separate. As printed, the force is not clipped at zero: near the
/// end of a damped contact the dashpot can pull. That is what the analytic restitution and
/// contact time formulas assume (notes/physics.md), and what LAMMPS gran/hooke does.
#[inline(always)]
pub fn spring_dashpot<L: Lane>(kn: L, eta: L, overlap: L, vn: L) -> L {
    kn * overlap - eta * vn
}
