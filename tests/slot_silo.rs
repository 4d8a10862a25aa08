//! The 3-D slot silo (`[silo] shape = "slot"`): its walls match its keys, the reader refuses
//! what does not make one (naming the key and the fix), a bean resting on the joint of two
//! coplanar rectangles (a flat bottom's gate and hopper) feels one contact, its overlap
//! m g / k_n (statics), a settled slot's walls carry its beans' weight, a slot saved after its
//! gate opened resumes bitwise from the file (orientations included), and the shipped slot
//! and its 2-D twin hold the same bean mass per metre of depth.

extern crate siloflow3d as siloflow;

use siloflow::config::Scenario;
use siloflow::contact::{ContactLaw, Damping};
use siloflow::engine::particles::{MassModel, ParticleInit, Particles};
use siloflow::engine::World;
use siloflow::integrate::Integrator;
use siloflow::math::{Real, Vector};
use siloflow::scene;
use siloflow::walls::forces::WallForce;
use siloflow::walls::{Shape, Wall, Walls};

const G: Real = 9.81;

const SLOT: &str = r#"
dimension = 3
[time]
dt_s = 5.2711e-6
duration_s = 0.1
[silo]
shape = "slot"
width_m = 0.06
depth_m = 0.02
height_m = 0.15
hopper_angle_deg = 45
outlet_width_m = 0.02
[particles]
density_kg_m3 = 1033
classes = [{ diameter_m = 0.006, count = 150 }]
[particles.fill]
method = "lattice"
settle_s = 0.25
settle_damping = { restitution = 0.1 }
[discharge]
mode = "closed"
[materials.particle_particle]
damping = { restitution = 0.5 }
[materials.particle_wall]
damping = { restitution = 0.5 }
"#;

fn err(src: &str) -> siloflow::config::ScenarioError {
    Scenario::from_str(src, "t").expect_err("must be refused")
}

#[test]
fn the_slot_silo_is_its_keys_rectangles() {
    let s = Scenario::from_str(SLOT, "t").unwrap_or_else(|e| panic!("{e}"));
    let walls = s.all_walls();
    let names: Vec<&str> = walls.list.iter().map(|w| w.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "left_wall",
            "left_hopper",
            "right_hopper",
            "right_wall",
            "front",
            "back",
            "gate"
        ]
    );
    assert!(walls
        .list
        .iter()
        .all(|w| matches!(w.shape, Shape::Rectangle(_))));
    // The hopper is (0.06 - 0.02)/2 tan 45 = 0.02 m high; the gate spans the slot, the front
    // and back walls are the depth apart.
    let silo = s.silo.as_ref().unwrap();
    assert!((silo.hopper_height() - 0.02).abs() < 1e-15);
    let at = |name: &str, p: Vector| walls.list[walls.find(name).unwrap()].closest(&p).dist;
    assert!(at("gate", Vector::new(0.01, 0.01, 0.0)) < 1e-15);
    assert!(at("gate", Vector::new(0.0, 0.0, 0.0)) < 1e-15);
    assert!((at("gate", Vector::new(0.02, 0.0, 0.0)) - 0.01).abs() < 1e-15);
    assert!(at("left_hopper", Vector::new(-0.02, 0.0, 0.01)) < 1e-15);
    assert!(at("right_wall", Vector::new(0.03, -0.01, 0.15)) < 1e-15);
    assert!((at("front", Vector::new(0.0, 0.0, 0.1)) - 0.01).abs() < 1e-15);
    assert!((at("back", Vector::new(0.0, 0.005, 0.1)) - 0.005).abs() < 1e-15);
    // The lattice lies inside, touching no wall.
    let p = s.initial_particles();
    assert_eq!(p.len(), 150);
    for (x, &r) in p.pos.iter().zip(&p.radius) {
        assert!(walls.list.iter().all(|w| w.closest(x).dist >= r), "{x}");
    }
}

#[test]
fn the_reader_names_what_does_not_make_a_slot_silo() {
    let e = err(&SLOT.replace("depth_m = 0.02\n", ""));
    assert_eq!(e.key, "silo", "{e}");
    assert!(e.message.contains("depth_m"), "{e}");
    let e = err(&SLOT.replace("width_m = 0.06", "diameter_m = 0.06"));
    assert_eq!(e.key, "silo.diameter_m", "{e}");
    assert!(
        e.message.contains("width_m") && e.message.contains("slot"),
        "{e}"
    );
    let e = err(&SLOT.replace("shape = \"slot\"", "shape = \"square\""));
    assert_eq!(e.key, "silo.shape", "{e}");
    assert!(e.message.contains("\"slot\""), "{e}");
    let e = err(&SLOT.replace("depth_m = 0.02", "depth_m = -0.02"));
    assert_eq!(e.key, "silo.depth_m", "{e}");
    let e = err(&SLOT.replace("outlet_width_m = 0.02", "outlet_width_m = 0.07"));
    assert_eq!(e.key, "silo.outlet_width_m", "{e}");
    // A round silo has no depth; a 2-D silo no shape.
    let round = SLOT
        .replace("shape = \"slot\"\n", "")
        .replace("width_m = 0.06", "diameter_m = 0.06")
        .replace("outlet_width_m", "outlet_diameter_m");
    let e = err(&round);
    assert_eq!(e.key, "silo.depth_m", "{e}");
    let e = siloflow2d::config::Scenario::from_str(
        &SLOT
            .replace("dimension = 3", "dimension = 2")
            .replace("depth_m = 0.02\n", ""),
        "t",
    )
    .expect_err("a 2-D silo has no shape");
    assert_eq!(e.key, "silo.shape", "{e}");
}

#[test]
fn a_bean_on_the_joint_of_a_flat_bottom_rests_on_one_contact() {
    // A flat bottom: the gate (|x| <= 0.01) and the hopper beside it (0.01 <= x <= 0.05) in the
    // plane z = 0, their joint the line x = 0.01. A bean centred just past it (on the hopper's
    // edge side of the gate) touches the gate's face and the hopper's edge at one point: one
    // contact, so at rest its overlap is m g / k_n.
    let (r, rho, kn) = (0.003, 1033.0, 5.6645e4);
    let law = ContactLaw {
        kn,
        ks: 4.5314e4,
        mu: 0.35,
        mu_r: 0.0,
        damping: Damping::Restitution(0.3),
    };
    let across = Vector::new(0.0, 0.04, 0.0);
    let mut walls = Walls::default();
    walls.push(Wall::rectangle(
        "hopper",
        Vector::new(0.01, -0.02, 0.0),
        Vector::new(0.04, 0.0, 0.0),
        across,
    ));
    walls.push(Wall::rectangle(
        "gate",
        Vector::new(-0.01, -0.02, 0.0),
        Vector::new(0.02, 0.0, 0.0),
        across,
    ));
    let mut p = Particles::default();
    p.push(
        &ParticleInit {
            radius: r,
            pos: Vector::new(0.01 - 1e-6, 0.0, r),
            vel: Vector::zeros(),
            omega: Vector::zeros(),
            class: 0,
        },
        rho,
        MassModel::Sphere,
    );
    let m = p.mass[0];
    let g = Vector::new(0.0, 0.0, -G);
    let mut w = World::new(
        p,
        walls,
        law,
        law,
        g,
        5e-6,
        Integrator::VelocityVerlet,
        0.001,
    );
    for _ in 0..40_000 {
        w.step();
    }
    let p = &w.particles;
    assert!(p.vel[0].norm() < 1e-6, "at rest: {}", p.vel[0]);
    let overlap = r - p.pos[0].z;
    let expected = m * G / kn;
    assert!(
        (overlap / expected - 1.0).abs() < 1e-3,
        "overlap {overlap:e} m, m g / k_n = {expected:e} m (two contacts would give half)"
    );
}

#[test]
fn a_settled_slot_silos_walls_carry_its_weight() {
    let s = Scenario::from_str(SLOT, "t").unwrap_or_else(|e| panic!("{e}"));
    let mut sc = scene::setup(&s);
    sc.world.record_wall_forces = true;
    while sc.world.time < 0.0 {
        sc.step();
    }
    let w = &sc.world;
    let weight: Real = w.particles.mass.iter().sum::<Real>() * G;
    let mut on_walls = vec![Vector::zeros(); w.walls.len()];
    for r in w.wall_force_records().flat_map(WallForce::live) {
        on_walls[r.wall as usize] += r.force;
    }
    let total: Vector = on_walls.iter().sum();
    let ke = w.particles.kinetic_energy();
    assert!(ke < 1e-6 * weight, "settled: kinetic energy {ke} J");
    // Statics: the walls push up with the weight, and the beans press no net sideways force.
    assert!(
        (-total.z / weight - 1.0).abs() < 0.01,
        "walls carry {} N of {weight} N",
        -total.z
    );
    assert!(total.xy().norm() < 0.01 * weight, "sideways {}", total.xy());
}

#[test]
fn the_shipped_slot_and_its_2d_twin_hold_the_same_mass_per_metre_of_depth() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    let s3 = Scenario::from_path(&dir.join("slot_silo.toml")).unwrap_or_else(|e| panic!("{e}"));
    let s2 = siloflow2d::config::Scenario::from_path(&dir.join("slot_silo_2d.toml"))
        .unwrap_or_else(|e| panic!("{e}"));
    let (a, b) = (s3.silo.as_ref().unwrap(), s2.silo.as_ref().unwrap());
    // The same cross-section: width, height, hopper and outlet.
    assert_eq!(
        (a.span, a.height, a.outlet),
        (b.width, b.height, b.outlet_width)
    );
    assert_eq!(a.hopper_angle_deg, b.hopper_angle_deg);
    assert_eq!(format!("{:?}", a.angle_from), format!("{:?}", b.angle_from));
    assert_eq!(a.hopper_height(), b.hopper_height());
    // Four mean diameters deep; 2-D beans a slice one mean diameter thick (the pressure's).
    let classes = |c: &[siloflow::config::SizeClass]| -> Vec<(Real, usize)> {
        c.iter().map(|c| (c.diameter, c.count)).collect()
    };
    let c3 = classes(&s3.fill.as_ref().unwrap().classes);
    let thickness = s2.pressure.as_ref().unwrap().thickness_m;
    let n3: usize = c3.iter().map(|c| c.1).sum();
    let mean_d = c3.iter().map(|c| c.0 * c.1 as Real).sum::<Real>() / n3 as Real;
    let depth = a.depth.unwrap();
    assert!((depth / mean_d - 4.0).abs() < 0.05, "{depth} m deep");
    assert!((thickness - mean_d).abs() < 1e-4, "{thickness} m thick");
    let mass = |m: &[Real]| m.iter().sum::<Real>();
    let per_m3 = mass(&s3.initial_particles().mass) / depth;
    let per_m2 = mass(&s2.initial_particles().mass) / thickness;
    assert!(
        (per_m3 / per_m2 - 1.0).abs() < 0.01,
        "{per_m3} kg/m in 3-D, {per_m2} kg/m in 2-D"
    );
}

#[test]
fn a_slot_saved_after_its_gate_opened_resumes_bitwise() {
    let src = SLOT
        .replace("mode = \"closed\"", "mode = \"varied\"")
        .replace("settle_s = 0.25", "settle_s = 0.1");
    let s = Scenario::from_str(&src, "t").unwrap_or_else(|e| panic!("{e}"));
    let mut a = scene::setup(&s);
    while a.world.time < 0.03 {
        a.step();
    }
    let dir = std::env::temp_dir().join(format!("siloflow-slot-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("slot.state.json");
    a.save_state("t").write(&path).unwrap();
    let saved = scene::SavedState::read(&path).unwrap();
    for _ in 0..4000 {
        a.step();
    }
    let mut b = scene::setup(&s);
    b.load_state(saved).unwrap();
    for _ in 0..4000 {
        b.step();
    }
    let (pa, pb) = (&a.world.particles, &b.world.particles);
    assert!(pa.rot.iter().any(|q| q.angle() > 0.01), "the beans turned");
    assert_eq!(pa.id, pb.id);
    for i in 0..pa.len() {
        assert_eq!(pa.pos[i], pb.pos[i], "slot {i}");
        assert_eq!(pa.omega[i], pb.omega[i], "slot {i}");
        assert_eq!(pa.rot[i], pb.rot[i], "slot {i}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
