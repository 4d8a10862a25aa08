//! The 3-D silo of a scenario (`[silo]` with `dimension = 3`): its walls match its keys (the
//! cone from the outlet's rim rises at the hopper angle to the cylinder), `siloflow check`
//! accepts the shipped one, its lattice fill lies inside and touches nothing, and the reader
//! refuses what does not make a 3-D silo, naming the key and the fix.

extern crate siloflow3d as siloflow;

use siloflow::config::check::check;
use siloflow::config::Scenario;
use siloflow::math::{Real, Vector};
use siloflow::walls::Shape;
use std::path::Path;

fn shipped() -> Scenario {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/silo3d_small.toml");
    Scenario::from_path(&p).unwrap_or_else(|e| panic!("{e}"))
}

const SMALL: &str = r#"
dimension = 3
[time]
dt_s = 5e-6
duration_s = 0.1
[silo]
diameter_m = 0.08
height_m = 0.15
hopper_angle_deg = 60
outlet_diameter_m = 0.025
[particles]
density_kg_m3 = 1033
classes = [{ diameter_m = 0.006, count = 100 }]
[particles.fill]
method = "lattice"
settle_s = 0.1
[materials.particle_particle]
damping = { restitution = 0.5 }
[materials.particle_wall]
damping = { restitution = 0.5 }
"#;

fn err(src: &str) -> siloflow::config::ScenarioError {
    Scenario::from_str(src, "t").expect_err("must be refused")
}

#[test]
fn the_shipped_silo_has_its_hopper_at_its_angle_and_check_accepts_it() {
    let scn = shipped();
    let silo = scn.silo.as_ref().expect("a silo");
    let walls = scn.all_walls();
    let names: Vec<&str> = walls.list.iter().map(|w| w.name.as_str()).collect();
    assert_eq!(names, ["hopper", "wall", "gate"]);
    // The cone: the outlet's radius at z = 0, the cylinder's at the hopper's top, which is
    // (D - d)/2 tan(45 deg) = 0.035 m high, the generator rising at 45 degrees.
    let Shape::Cone(c) = &walls.list[0].shape else {
        panic!("the hopper is a cone")
    };
    assert_eq!((c.r0, c.z0), (0.015, 0.0));
    let h = (0.05 - 0.015) * 45f64.to_radians().tan();
    assert!((c.r1 - 0.05).abs() < 1e-15 && (c.z1 - h).abs() < 1e-15);
    assert!(((c.z1 - c.z0) / (c.r1 - c.r0) - 1.0).abs() < 1e-12);
    assert!((silo.hopper_height() - h).abs() < 1e-15);
    let Shape::Cylinder(cyl) = &walls.list[1].shape else {
        panic!("the side wall is a cylinder")
    };
    assert_eq!((cyl.radius, cyl.z0, cyl.z1), (0.05, c.z1, 0.2));
    let Shape::Disc(g) = &walls.list[2].shape else {
        panic!("the gate is a disc")
    };
    assert_eq!((g.ri, g.ro, g.z), (0.0, 0.015, 0.0));
    // `siloflow check`: stable at Table 1's dt.
    let rep = check(&scn);
    assert!(rep.is_stable(), "{rep}");
    assert!((scn.dt - 5.2711e-6).abs() < 1e-12);
}

#[test]
fn the_lattice_fill_lies_inside_the_silo_touching_nothing() {
    let scn = shipped();
    let silo = scn.silo.as_ref().unwrap();
    let p = scn.initial_particles();
    assert_eq!(p.len(), 1000);
    let walls = scn.all_walls();
    for (x, &r) in p.pos.iter().zip(&p.radius) {
        assert!(silo.contains(x, r, 0.0), "{x}");
        assert!(walls.list.iter().all(|w| w.closest(x).dist >= r), "{x}");
    }
    for i in 0..p.len() {
        for j in 0..i {
            let d = (p.pos[i] - p.pos[j]).norm();
            assert!(d >= p.radius[i] + p.radius[j], "beans {i} and {j} overlap");
        }
    }
    // The fill starts in the hopper: its lowest beans sit just above the gate, near the axis.
    let low = p.pos.iter().map(|x| x.z).fold(Real::INFINITY, Real::min);
    assert!(low < 0.0075, "lowest at {low}");
    // The lattice's centre of mass is on the axis (layers are filled from the axis out).
    let c: Vector = p.pos.iter().sum::<Vector>() / p.len() as Real;
    assert!(c.x.hypot(c.y) < 0.003, "centre {c}");
}

#[test]
fn a_steep_hopper_and_an_angle_from_the_vertical() {
    let s = Scenario::from_str(SMALL, "t").unwrap_or_else(|e| panic!("{e}"));
    let h = s.silo.as_ref().unwrap().hopper_height();
    assert!((h - 0.0275 * 3f64.sqrt()).abs() < 1e-15);
    let v = SMALL.replace(
        "hopper_angle_deg = 60",
        "hopper_angle_deg = 30\nangle_from = \"vertical\"",
    );
    let s = Scenario::from_str(&v, "t").unwrap_or_else(|e| panic!("{e}"));
    assert!((s.silo.as_ref().unwrap().hopper_height() - h).abs() < 1e-15);
}

#[test]
fn the_reader_names_what_does_not_make_a_3d_silo() {
    let e = err(&SMALL.replace("outlet_diameter_m = 0.025", "outlet_diameter_m = 0.09"));
    assert_eq!(e.key, "silo.outlet_diameter_m", "{e}");
    assert!(
        e.message.contains("0.09") && e.message.contains("0.08") && e.message.contains("smaller"),
        "{e}"
    );
    let e = err(&SMALL.replace("diameter_m = 0.08", "width_m = 0.08"));
    assert_eq!(e.key, "silo.width_m", "{e}");
    assert!(e.message.contains("diameter_m"), "{e}");
    let e = err(&SMALL.replace("outlet_diameter_m = 0.025", ""));
    assert!(e.message.contains("outlet_diameter_m"), "{e}");
    let e = err(&SMALL.replace("height_m = 0.15", "height_m = 0.04"));
    assert_eq!(e.key, "silo.hopper_angle_deg", "{e}");
    assert!(e.message.contains("height_m"), "{e}");
    let e = err(&SMALL.replace("count = 100", "count = 5000"));
    assert_eq!(e.key, "particles.classes", "{e}");
    assert!(e.message.contains("do not fit"), "{e}");
    let e = err(&SMALL.replace(
        "method = \"lattice\"\nsettle_s = 0.1",
        "method = \"inflow\"\nrate_ml_s = 10\ninlet_diameter_m = 0.2",
    ));
    assert_eq!(e.key, "particles.fill.inlet_diameter_m", "{e}");
    assert!(e.message.contains("fit"), "{e}");
    // Arch detection needs an outlet that opens.
    let e = err(&format!(
        "{SMALL}[discharge]\nmode = \"closed\"\n[arch]\ndetect = true\n"
    ));
    assert_eq!(e.key, "arch.detect", "{e}");
    assert!(e.message.contains("opens"), "{e}");
}
