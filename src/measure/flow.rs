//! The mean flow rate of a discharge: a least-squares slope of the discharged mass and count
//! over the steady part of the curve.

use crate::io::summary::DischargePoint;
use crate::math::Real;

/// Least-squares slope of (t, y) points (units of y per second), if there are two or more.
fn slope(pts: &[(Real, Real)]) -> Option<Real> {
    if pts.len() < 2 {
        return None;
    }
    let n = pts.len() as Real;
    let mt = pts.iter().map(|p| p.0).sum::<Real>() / n;
    let my = pts.iter().map(|p| p.1).sum::<Real>() / n;
    let sxx: Real = pts.iter().map(|p| (p.0 - mt).powi(2)).sum();
    let sxy: Real = pts.iter().map(|p| (p.0 - mt) * (p.1 - my)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

/// Mean flow rate over the steady part of a discharge curve: a least-squares slope over the
/// points where the discharged count lies between 10 % and 60 % of the particles at t = 0
/// (varied mass flow, before the hopper empties), or over the second half of the run
/// (constant mass flow). Returns (kg/s, particles/s, window start s, window end s).
pub fn steady_flow_rate(
    series: &[DischargePoint],
    n0: usize,
    constant: bool,
) -> Option<(Real, Real, Real, Real)> {
    let pts: Vec<&DischargePoint> = if constant {
        let t_end = series.last()?.t_s;
        series.iter().filter(|p| p.t_s >= 0.5 * t_end).collect()
    } else {
        let lo = 0.1 * n0 as Real;
        let hi = 0.6 * n0 as Real;
        series
            .iter()
            .filter(|p| (p.count as Real) >= lo && (p.count as Real) <= hi)
            .collect()
    };
    let m = slope(&pts.iter().map(|p| (p.t_s, p.mass_kg)).collect::<Vec<_>>())?;
    let c = slope(
        &pts.iter()
            .map(|p| (p.t_s, p.count as Real))
            .collect::<Vec<_>>(),
    )?;
    Some((m, c, pts.first()?.t_s, pts.last()?.t_s))
}
