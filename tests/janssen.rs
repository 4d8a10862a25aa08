//! Janssen's column (`scenarios/janssen_column.toml`): a random bidisperse pour into a 2-D
//! column 0.08 m wide whose side walls slide slowly upwards past the beans, so that their
//! friction is fully mobilised. Deep in the column the wall normal force per length must be
//! Janssen's saturation rho_b g W / (2 mu_w) within 15 %, with rho_b measured from the beans,
//! and the profile over depth Janssen's exponential (src/measure/janssen.rs): a rise over a
//! decay length W / (2 K mu_w) to a plateau, better fitted so than by the hydrostatic line of
//! a column without wall friction. Two seeds, run side by side, are pooled.

extern crate siloflow2d as siloflow;

use siloflow::app::janssen::{run_column, Column};
use siloflow::math::Real;
use siloflow::measure::janssen::fit_k;
use std::path::Path;

/// The shipped column with the fill's seed `seed`.
fn column(seed: u64) -> Column {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/janssen_column.toml");
    let src = std::fs::read_to_string(path).expect("the shipped file");
    assert!(src.contains("\nseed = 1\n"), "the file names its seed");
    let src = src.replace("\nseed = 1\n", &format!("\nseed = {seed}\n"));
    run_column(&src, 1).expect("a valid column")
}

/// The rms misfit over `sat` of the best line sigma = c z through the origin (the hydrostatic
/// profile K rho_b g z of a column whose walls carry nothing), over the points (z m, sigma).
fn line_misfit(pts: &[(Real, Real)], sat: Real) -> Real {
    let c =
        pts.iter().map(|p| p.0 * p.1).sum::<Real>() / pts.iter().map(|p| p.0 * p.0).sum::<Real>();
    (pts.iter().map(|p| (c * p.0 - p.1).powi(2)).sum::<Real>() / pts.len() as Real).sqrt() / sat
}

#[test]
fn a_poured_column_with_sliding_walls_saturates_at_janssens_stress() {
    let runs: Vec<Column> = std::thread::scope(|s| {
        let h: Vec<_> = [1, 2].map(|seed| s.spawn(move || column(seed))).into();
        h.into_iter().map(|h| h.join().expect("the run")).collect()
    });
    let w = runs[0].width;
    for c in &runs {
        eprintln!(
            "surface {:.3} m, rho_b g {:.1} N/m^2, sat {:.3} N/m, deep {:.3} N/m ({:.3}), K {:.2}, lambda {:.3} m, misfit {:.2}, mobilised {:.3}",
            c.surface, c.rho_b_g, c.sat, c.deep(), c.deep() / c.sat, c.k, c.lambda(), c.misfit, c.mobilised
        );
        // The walls slide past the beans: their friction is (nearly) fully mobilised.
        assert!(c.mobilised > 0.85, "mobilised {:.3}", c.mobilised);
    }
    // Pooled: the two runs' segments at the same heights averaged.
    let sat = 0.5 * (runs[0].sat + runs[1].sat);
    let pooled: Vec<(Real, Real)> = runs[0]
        .profile
        .iter()
        .zip(&runs[1].profile)
        .map(|(a, b)| (0.5 * (a.0 + b.0), 0.5 * (a.1 + b.1)))
        .collect();
    let mut c = runs[0].clone();
    c.profile = pooled.clone();
    c.sat = sat;
    (c.k, c.misfit) = fit_k(&pooled, sat, w, c.mu_w);
    let deep = c.deep();
    eprintln!(
        "pooled: deep / sat {:.3}, K {:.2}, lambda {:.3} m",
        deep / sat,
        c.k,
        c.lambda()
    );
    // Saturation: the mean deeper than 2.5 W within 15 % of rho_b g W / (2 mu_w), and that
    // zone at least two fitted decay lengths deep (over 86 % saturated on Janssen's profile).
    assert!(
        (deep / sat - 1.0).abs() < 0.15,
        "deep {deep:.3} N/m, saturation {sat:.3} N/m"
    );
    assert!(
        c.lambda() < 1.25 * w,
        "decay length {:.3} m, width {w} m",
        c.lambda()
    );
    // Shape: near the surface (the top half width) well below the plateau, and Janssen's curve
    // fits the profile clearly better than any hydrostatic line, in bands of three segments.
    let top = c.mean_between(0.0, 0.5 * w);
    eprintln!("top {top:.3} N/m");
    assert!(top < 0.75 * deep, "top {top:.3} N/m, deep {deep:.3} N/m");
    let bands: Vec<(Real, Real)> = pooled
        .chunks_exact(3)
        .map(|b| {
            (
                b.iter().map(|p| p.0).sum::<Real>() / 3.0,
                b.iter().map(|p| p.1).sum::<Real>() / 3.0,
            )
        })
        .collect();
    let (_, janssen) = fit_k(&bands, sat, w, c.mu_w);
    let line = line_misfit(&bands, sat);
    eprintln!("bands: Janssen misfit {janssen:.3}, hydrostatic line {line:.3}");
    assert!(
        janssen < 0.25 && janssen < 0.7 * line,
        "Janssen {janssen:.3}, line {line:.3}"
    );
}
