//! Normal damping conventions. Table 1 prints eta_n = 130.48 (pairs) and 139.62 (walls) with the
//! unit "N/m", which is no damping unit, so the number needs a reading. Three are offered:
//!
//! - [`Damping::Eta`]: absolute eta in N s/m (LAMMPS `pair granular ... damping velocity`,
//!   LIGGGHTS `absolute_damping on`): the literal reading of the table.
//! - [`Damping::Gamma`]: mass-scaled gamma in 1/s, eta = gamma m* (LAMMPS `gran/hooke`).
//! - [`Damping::Restitution`]: eta from a coefficient of restitution e (MercuryDPM, LIGGGHTS):
//!   zeta = -ln e / sqrt(ln^2 e + pi^2), eta = 2 zeta sqrt(k_n m*).

use crate::math::{Real, PI};

/// Normal damping of a contact type.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Damping {
    /// Absolute damping coefficient eta (N s/m).
    Eta(Real),
    /// Mass-scaled damping gamma (1/s): eta = gamma m*.
    Gamma(Real),
    /// Normal coefficient of restitution e in (0, 1].
    Restitution(Real),
}

impl Damping {
    /// Absolute damping eta (N s/m) for stiffness `kn` (N/m) and reduced mass `m_eff` (kg).
    #[inline(always)]
    pub fn eta(&self, kn: Real, m_eff: Real) -> Real {
        match *self {
            Damping::Eta(eta) => eta,
            Damping::Gamma(g) => g * m_eff,
            Damping::Restitution(e) => 2.0 * zeta_from_restitution(e) * (kn * m_eff).sqrt(),
        }
    }
}

/// Damping ratio zeta for a restitution e of the linear spring-dashpot (notes/physics.md).
pub fn zeta_from_restitution(e: Real) -> Real {
    if e >= 1.0 {
        return 0.0;
    }
    let l = e.ln();
    -l / (l * l + PI * PI).sqrt()
}

/// Damping ratio zeta = eta / (2 sqrt(k m*)).
pub fn damping_ratio(kn: Real, eta: Real, m_eff: Real) -> Real {
    eta / (2.0 * (kn * m_eff).sqrt())
}

/// Restitution e = exp(-pi zeta / sqrt(1 - zeta^2)); 0 for an over-damped contact (zeta >= 1).
pub fn restitution_from_zeta(zeta: Real) -> Real {
    if zeta >= 1.0 {
        0.0
    } else {
        (-PI * zeta / (1.0 - zeta * zeta).sqrt()).exp()
    }
}

/// Contact duration (s) of the linear spring-dashpot, ending when the overlap returns to zero:
/// t_c = pi / sqrt(w0^2 - (eta / 2 m*)^2). Infinite for an over-damped contact.
pub fn contact_time(kn: Real, eta: Real, m_eff: Real) -> Real {
    let w0sq = kn / m_eff;
    let b = eta / (2.0 * m_eff);
    let wd2 = w0sq - b * b;
    if wd2 <= 0.0 {
        Real::INFINITY
    } else {
        PI / wd2.sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn restitution_round_trip() {
        for &e in &[0.05, 0.3, 0.5, 0.9, 0.99] {
            let z = zeta_from_restitution(e);
            assert!((restitution_from_zeta(z) - e).abs() < 1e-12, "e = {e}");
        }
    }

    #[test]
    fn eta_conventions_agree() {
        let (k, m) = (2.8322e4, 5.0e-5);
        let eta = Damping::Restitution(0.5).eta(k, m);
        let z = damping_ratio(k, eta, m);
        assert!((restitution_from_zeta(z) - 0.5).abs() < 1e-12);
        assert_eq!(Damping::Gamma(100.0).eta(k, m), 100.0 * m);
        assert_eq!(Damping::Eta(130.48).eta(k, m), 130.48);
    }
}
