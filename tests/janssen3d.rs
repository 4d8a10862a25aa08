//! Janssen's column in 3-D (`scenarios/janssen_column3d.toml`): a random bidisperse pour into
//! a cylinder 0.05 m across whose wall slides slowly upwards past the beans, so that its
//! friction is fully mobilised. Deep in the column the wall normal stress must be Janssen's
//! 3-D saturation rho_b g D / (4 mu_w) within 15 % (A/P = D/4, src/measure/janssen.rs), with
//! rho_b measured from the beans, and flat over the deep zone (no growth with depth, where a
//! column whose wall carried nothing grows in proportion). Two seeds, run side by side, are
//! pooled.

use siloflow3d::app::janssen::{run_column, Column};
use siloflow3d::math::Real;
use siloflow3d::measure::janssen::fit_k;
use std::path::Path;

/// The shipped column with the fill's seed `seed`.
fn column(seed: u64) -> Column {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/janssen_column3d.toml");
    let src = std::fs::read_to_string(path).expect("the shipped file");
    assert!(src.contains("\nseed = 1\n"), "the file names its seed");
    let src = src.replace("\nseed = 1\n", &format!("\nseed = {seed}\n"));
    run_column(&src, 1).expect("a valid column")
}

#[test]
fn a_poured_cylinder_with_a_sliding_wall_saturates_at_janssens_3d_stress() {
    let runs: Vec<Column> = std::thread::scope(|s| {
        let h: Vec<_> = [1, 2].map(|seed| s.spawn(move || column(seed))).into();
        h.into_iter().map(|h| h.join().expect("the run")).collect()
    });
    let d = runs[0].width;
    for c in &runs {
        eprintln!(
            "surface {:.3} m, rho_b g {:.1} N/m^3, sat {:.1} Pa, deep {:.1} Pa ({:.3}), K {:.2}, lambda {:.3} m, misfit {:.2}, mobilised {:.3}",
            c.surface, c.rho_b_g, c.sat, c.deep(), c.deep() / c.sat, c.k, c.lambda(), c.misfit, c.mobilised
        );
        // The wall slides past the beans: its friction is (nearly) fully mobilised.
        assert!(c.mobilised > 0.85, "mobilised {:.3}", c.mobilised);
        // A random pour of spheres: a bulk density of about 0.55-0.65 of the beans'.
        let phi = c.rho_b_g / (1033.0 * 9.81);
        assert!((0.5..0.7).contains(&phi), "packing fraction {phi:.3}");
    }
    let sat = 0.5 * (runs[0].sat + runs[1].sat);
    let pooled: Vec<(Real, Real)> = runs[0]
        .profile
        .iter()
        .zip(&runs[1].profile)
        .map(|(a, b)| (0.5 * (a.0 + b.0), 0.5 * (a.1 + b.1)))
        .collect();
    let mut c = runs[0].clone();
    c.profile = pooled;
    c.sat = sat;
    (c.k, c.misfit) = fit_k(&c.profile, sat, d, c.mu_w);
    let deep = c.deep();
    // The deep zone split at its middle depth: Janssen's plateau is flat, where a column whose
    // wall carried nothing would press K rho_b g z, in proportion to the depth.
    let (z0, z1) = (2.5 * d, c.profile.last().map_or(0.0, |p| p.0));
    let mid = 0.5 * (z0 + z1);
    let (upper, lower) = (c.mean_between(z0, mid), c.mean_between(mid, z1));
    let hydrostatic = (0.5 * (mid + z1)) / (0.5 * (z0 + mid));
    eprintln!(
        "pooled: deep / sat {:.3}, K {:.2}, lambda {:.3} m, misfit {:.2}; deep zone {upper:.1} Pa above {mid:.3} m, {lower:.1} Pa below (a hydrostatic column: x {hydrostatic:.2})",
        deep / sat,
        c.k,
        c.lambda(),
        c.misfit
    );
    // Saturation: the mean deeper than 2.5 D within 15 % of rho_b g D / (4 mu_w).
    assert!(
        (deep / sat - 1.0).abs() < 0.15,
        "deep {deep:.1} Pa, saturation {sat:.1} Pa"
    );
    assert!(
        (lower / upper - 1.0).abs() < 0.2 && hydrostatic > 1.3,
        "deep zone {upper:.1} Pa above {mid:.3} m, {lower:.1} Pa below"
    );
}
