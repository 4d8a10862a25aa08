//! Janssen's column: the wall normal stress against depth in a vertical column whose wall
//! friction is fully mobilised, and the bulk density it is compared with.
//!
//! Janssen (1895; Sperl 2006, Granular Matter 8, 59, translates it) balances a horizontal slice
//! of the fill, of cross-section A and wall perimeter P, at depth z below a free surface: its
//! weight rho_b g A dz is carried by the vertical stress below it and by the wall friction
//! mu_w sigma_h P dz, with the horizontal stress a fixed fraction K of the vertical one
//! (sigma_h = K sigma_v). Then
//!
//! ```text
//! sigma_h(z) = sigma_sat (1 - exp(-z / lambda)),  sigma_sat = rho_b g A / (mu_w P),
//! lambda = A / (K mu_w P)
//! ```
//!
//! A/P is W/2 for a 2-D column of width W between two walls (per unit depth: rho_b is then a
//! mass per area, kg/m^2, and sigma_h a force per wall length, N/m) and D/4 for a cylinder of
//! diameter D (rho_b in kg/m^3, sigma_h in Pa). The saturation needs no K: deep down the wall
//! friction carries the whole weight of a slice.

use crate::engine::World;
use crate::math::{Real, DIM, UP};
use crate::measure::pressure::WallPressure;

/// A/P (m), the cross-section over the wall perimeter of a column of width (2-D) or diameter
/// (3-D) `span` (m): W/2 between two walls, D/4 in a cylinder.
pub fn area_over_perimeter(span: Real) -> Real {
    if DIM == 2 {
        0.5 * span
    } else {
        0.25 * span
    }
}

/// Janssen's saturated wall normal stress sigma_sat = rho_b g (A/P) / mu_w (module docs):
/// `rho_b_g` the bulk weight density (N/m^2 per unit depth in 2-D, N/m^3 in 3-D), `span` the
/// column's width or diameter (m), `mu_w` the wall friction coefficient (-). N/m in 2-D, Pa in
/// 3-D.
pub fn saturation(rho_b_g: Real, span: Real, mu_w: Real) -> Real {
    rho_b_g * area_over_perimeter(span) / mu_w
}

/// Janssen's decay length lambda = (A/P) / (K mu_w) (m), for the stress ratio `k` (-).
pub fn decay_length(span: Real, mu_w: Real, k: Real) -> Real {
    area_over_perimeter(span) / (k * mu_w)
}

/// Janssen's profile sigma_h(z) = sigma_sat (1 - exp(-z / lambda)) at depth `z` (m) (module
/// docs), in the unit of `sat`.
pub fn profile(z: Real, sat: Real, lambda: Real) -> Real {
    sat * (1.0 - (-z / lambda).exp())
}

/// The stress ratio K that fits Janssen's profile of saturation `sat` to the measured `points`
/// (depth m, stress) best in least squares, searched over 0.01-10 on a logarithmic grid and then
/// by golden section; with the root-mean-square misfit over `sat` (-).
pub fn fit_k(points: &[(Real, Real)], sat: Real, span: Real, mu_w: Real) -> (Real, Real) {
    let misfit = |ln_k: Real| {
        let lambda = decay_length(span, mu_w, ln_k.exp());
        points
            .iter()
            .map(|&(z, s)| (profile(z, sat, lambda) - s).powi(2))
            .sum::<Real>()
    };
    let (lo, hi, n) = ((0.01 as Real).ln(), (10.0 as Real).ln(), 200);
    let h = (hi - lo) / n as Real;
    let best = (0..=n)
        .map(|i| lo + h * i as Real)
        .min_by(|a, b| misfit(*a).total_cmp(&misfit(*b)))
        .unwrap_or(0.0);
    // Golden section on the bracket around the grid's best.
    let (mut a, mut b) = (best - h, best + h);
    let g = 0.5 * (5.0f64.sqrt() - 1.0);
    for _ in 0..60 {
        let (c, d) = (b - g * (b - a), a + g * (b - a));
        if misfit(c) < misfit(d) {
            b = d;
        } else {
            a = c;
        }
    }
    let ln_k = 0.5 * (a + b);
    let rms = (misfit(ln_k) / points.len().max(1) as Real).sqrt() / sat;
    (ln_k.exp(), rms)
}

/// The bulk weight density rho_b g of the beans whose centres lie between the heights `h0` and
/// `h1` (m, along [`UP`]) and at least `margin` (m) inside a column of width (2-D, walls at x =
/// `x0` and `x0 + span`) or diameter (3-D, axis x = y = 0) `span` (m): their weight over the
/// region's area (2-D, N/m^2 per unit depth) or volume (3-D, N/m^3), with gravity `g` (m/s^2).
pub fn bulk_weight(
    w: &World,
    x0: Real,
    span: Real,
    margin: Real,
    (h0, h1): (Real, Real),
    g: Real,
) -> Real {
    let p = &w.particles;
    let inner = 0.5 * span - margin;
    let inside = |i: usize| {
        let q = p.pos[i];
        let off = if DIM == 2 {
            (q[0] - x0 - 0.5 * span).abs()
        } else {
            (q[0] * q[0] + q[1] * q[1]).sqrt()
        };
        q[UP] > h0 && q[UP] < h1 && off < inner
    };
    let mass: Real = (0..p.len()).filter(|&i| inside(i)).map(|i| p.mass[i]).sum();
    let measure = if DIM == 2 {
        2.0 * inner * (h1 - h0)
    } else {
        crate::math::PI * inner * inner * (h1 - h0)
    };
    mass * g / measure
}

/// The height (m, along [`UP`]) of a flat surface over a flat floor at `floor` (m) that holds
/// the beans' whole weight at the bulk weight density `rho_b_g` in a column of width or diameter
/// `span` (m), gravity `g` (m/s^2): the mean level of a poured heap's surface.
pub fn surface_height(w: &World, floor: Real, span: Real, rho_b_g: Real, g: Real) -> Real {
    let weight: Real = w.particles.mass.iter().sum::<Real>() * g;
    let section = if DIM == 2 {
        span
    } else {
        0.25 * crate::math::PI * span * span
    };
    floor + weight / (rho_b_g * section)
}

/// The measured wall normal stress against depth below `surface` (m): per segment of the walls
/// named `walls`, the summary window's mean normal pressure (N/m at the thickness 1 m in 2-D,
/// Pa in 3-D) at the segment's middle height, averaged over the walls at equal heights; only
/// segments wholly below the surface. Sorted by depth.
pub fn wall_profile(
    w: &World,
    pressure: &WallPressure,
    walls: &[&str],
    surface: Real,
) -> Vec<(Real, Real)> {
    let summary = pressure.summary(w);
    let seg_n = pressure.segments;
    let mut sums = vec![(0.0, 0.0, 0usize); seg_n];
    for (k, &wi) in pressure.walls.iter().enumerate() {
        let wall = &w.walls.list[wi];
        if !walls.contains(&wall.name.as_str()) {
            continue;
        }
        let seg = wall.extent() / seg_n as Real;
        for (i, s) in sums.iter_mut().enumerate() {
            let (a, b) = (
                wall.point_at(seg * i as Real)[UP],
                wall.point_at(seg * (i + 1) as Real)[UP],
            );
            if a.max(b) < surface {
                s.0 += surface - 0.5 * (a + b);
                s.1 += summary[k * seg_n + i].mean_normal_pressure_pa;
                s.2 += 1;
            }
        }
    }
    let mut out: Vec<(Real, Real)> = sums
        .into_iter()
        .filter(|s| s.2 > 0)
        .map(|s| (s.0 / s.2 as Real, s.1 / s.2 as Real))
        .collect();
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The profile solves Janssen's slice balance: d(sigma_v)/dz = rho_b g - sigma_h / (A/P) mu_w
    /// with sigma_h = K sigma_v and sigma_v(0) = 0, integrated here by small explicit steps.
    #[test]
    fn the_profile_solves_the_slice_balance() {
        let (rho_g, span, mu, k) = (150.0, 0.1, 0.35, 0.7);
        let (sat, lambda) = (saturation(rho_g, span, mu), decay_length(span, mu, k));
        let (dz, mut sv, mut z) = (1e-5, 0.0, 0.0);
        while z < 1.0 {
            sv += dz * (rho_g - k * sv * mu / area_over_perimeter(span));
            z += dz;
        }
        let want = profile(z, sat, lambda);
        assert!((k * sv - want).abs() < 1e-3 * sat, "{} {}", k * sv, want);
        // Near the top it is hydrostatic with ratio K: sigma_h ~ K rho_b g z.
        assert!((profile(1e-4, sat, lambda) / (k * rho_g * 1e-4) - 1.0).abs() < 1e-2);
    }

    /// The fit finds the K a profile was made with, and a misfit near zero for it.
    #[test]
    fn the_fit_recovers_k() {
        let (sat, span, mu) = (6.0, 0.1, 0.35);
        for k in [0.3, 0.8, 2.0] {
            let lambda = decay_length(span, mu, k);
            let pts: Vec<_> = (1..30)
                .map(|i| {
                    let z = 0.02 * i as Real;
                    (z, profile(z, sat, lambda))
                })
                .collect();
            let (kf, rms) = fit_k(&pts, sat, span, mu);
            assert!((kf / k - 1.0).abs() < 1e-6 && rms < 1e-6, "{k} {kf} {rms}");
        }
    }
}
