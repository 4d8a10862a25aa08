//! 3-D inflow at a volume rate: through a round inlet over the round silo and a rectangular
//! one over the slot silo, the delivered volume after t is Q t to within one bean (the inflow
//! inserts a bean as soon as the owed volume covers it), every bean enters inside its inlet
//! (its surface within the disc or the rectangle), and the reader refuses an inlet that is
//! not one or does not fit, naming the key and the fix.

extern crate siloflow3d as siloflow;

use siloflow::config::Scenario;
use siloflow::math::{Real, PI};
use siloflow::scene;
use std::collections::HashSet;

const ROUND: &str = r#"
dimension = 3
[time]
dt_s = 5.2711e-6
duration_s = 0.2
[silo]
diameter_m = 0.1
height_m = 0.2
hopper_angle_deg = 45
outlet_diameter_m = 0.03
[particles]
density_kg_m3 = 1033
classes = [{ diameter_m = 0.006, count = 200 }, { diameter_m = 0.0075, count = 200 }]
[particles.fill]
method = "inflow"
rate_ml_s = 40
inlet_diameter_m = 0.05
inlet_speed_m_s = 0.5
[discharge]
mode = "closed"
[materials.particle_particle]
damping = { restitution = 0.5 }
[materials.particle_wall]
damping = { restitution = 0.5 }
"#;

fn slot() -> String {
    ROUND
        .replace(
            "diameter_m = 0.1\n",
            "shape = \"slot\"\nwidth_m = 0.1\ndepth_m = 0.03\n",
        )
        .replace("outlet_diameter_m = 0.03", "outlet_width_m = 0.03")
        .replace(
            "inlet_diameter_m = 0.05",
            "inlet_width_m = 0.06\ninlet_depth_m = 0.02",
        )
}

/// Runs the fill for `t` s, checking each bean where it first appears with `inside`
/// (centre, radius); returns the volume delivered (m^3), the rate set (m^3/s), the beans in
/// and the largest |y| a bean entered at (m): the inlet has a depth, not only the x-z plane.
fn fill(
    src: &str,
    t: Real,
    inside: impl Fn(&[Real; 3], Real) -> bool,
) -> (Real, Real, usize, Real) {
    let s = Scenario::from_str(src, "t").unwrap_or_else(|e| panic!("{e}"));
    let mut sc = scene::setup(&s);
    let (mut seen, mut off) = (HashSet::new(), 0.0 as Real);
    while sc.world.time < t - 0.5 * sc.world.dt {
        sc.step();
        let p = &sc.world.particles;
        for i in 0..p.len() {
            if seen.insert(p.id[i]) {
                let x = [p.pos[i].x, p.pos[i].y, p.pos[i].z];
                assert!(inside(&x, p.radius[i]), "bean {} entered at {x:?}", p.id[i]);
                off = off.max(x[1].abs());
            }
        }
    }
    (sc.log.inserted_volume, 40e-6, seen.len(), off)
}

/// Volume of the larger bean (m^3): the most the delivered volume may lag.
fn v_max() -> Real {
    4.0 / 3.0 * PI * 0.00375f64.powi(3)
}

#[test]
fn a_round_inlet_delivers_its_volume_rate_inside_its_disc() {
    let t = 0.2;
    let (v, q, n, off) = fill(ROUND, t, |x, r| {
        x[0].hypot(x[1]) <= 0.025 - r + 1e-12 && x[2] <= 0.2
    });
    assert!(n > 40 && off > 0.01, "{n} beans in, out to |y| = {off} m");
    assert!(
        v <= q * t + 1e-15 && v > q * t - v_max(),
        "{v:e} m^3 delivered in {t} s, set {:e}",
        q * t
    );
}

#[test]
fn a_rectangular_inlet_over_the_slot_delivers_its_volume_rate_inside_it() {
    let t = 0.2;
    let (v, q, n, off) = fill(&slot(), t, |x, r| {
        x[0].abs() <= 0.03 - r + 1e-12 && x[1].abs() <= 0.01 - r + 1e-12
    });
    assert!(n > 40 && off > 0.004, "{n} beans in, out to |y| = {off} m");
    assert!(
        v <= q * t + 1e-15 && v > q * t - v_max(),
        "{v:e} m^3 delivered in {t} s, set {:e}",
        q * t
    );
}

#[test]
fn the_reader_names_what_does_not_make_a_3d_inlet() {
    let err = |src: &str| Scenario::from_str(src, "t").expect_err("must be refused");
    let e = err(&ROUND.replace(
        "inlet_diameter_m = 0.05",
        "inlet_diameter_m = 0.05\ninlet_width_m = 0.05",
    ));
    assert_eq!(e.key, "particles.fill.inlet_diameter_m", "{e}");
    let e = err(&ROUND.replace("inlet_diameter_m = 0.05", "inlet_width_m = 0.05"));
    assert!(e.message.contains("inlet_depth_m"), "{e}");
    let e = err(&ROUND.replace("inlet_diameter_m = 0.05", "inlet_diameter_m = 0.12"));
    assert_eq!(e.key, "particles.fill.inlet_diameter_m", "{e}");
    assert!(e.message.contains("fit"), "{e}");
    // A rectangle over the round silo must fit inside its circle: 0.08 x 0.08 does not.
    let e = err(&ROUND.replace(
        "inlet_diameter_m = 0.05",
        "inlet_width_m = 0.08\ninlet_depth_m = 0.08",
    ));
    assert!(e.message.contains("fit"), "{e}");
    let e = err(&slot().replace("inlet_depth_m = 0.02", "inlet_depth_m = 0.04"));
    assert!(e.message.contains("fit"), "{e}");
    let e = err(&slot().replace("inlet_depth_m = 0.02", "inlet_depth_m = 0.01"));
    assert_eq!(e.key, "particles.fill.inlet_depth_m", "{e}");
    // Without keys the inlet is the silo's top.
    let s = Scenario::from_str(&ROUND.replace("inlet_diameter_m = 0.05\n", ""), "t").unwrap();
    let f = format!("{:?}", s.fill.unwrap().method);
    assert!(f.contains("inlet_width_m: 0.1, inlet_depth_m: None"), "{f}");
    // A 2-D inlet has a width only.
    let e = siloflow2d::config::Scenario::from_str(
        &ROUND
            .replace("dimension = 3", "dimension = 2")
            .replace("diameter_m = 0.1\n", "width_m = 0.1\n")
            .replace("outlet_diameter_m", "outlet_width_m"),
        "t",
    )
    .expect_err("a 2-D inlet has no diameter");
    assert_eq!(e.key, "particles.fill.inlet_diameter_m", "{e}");
}
