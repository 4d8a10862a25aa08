//! Triangle-mesh walls (3-D, from STL) in use, against analytic values and against the round
//! walls they facet: a pile settled in a faceted cylinder on a faceted floor, one mesh, weighs
//! its weight on the mesh and nothing goes through; the shipped mesh silo
//! (`scenarios/silo3d_mesh.toml`) is what `siloflow mesh` writes for `silo3d_small.toml`; with
//! its gate shut, the mesh and the gate carry the settled fill's weight; and it discharges as
//! the round silo does.

extern crate siloflow3d as siloflow;

use siloflow::config::Scenario;
use siloflow::contact::{ContactLaw, Damping};
use siloflow::engine::particles::{MassModel, Particles};
use siloflow::engine::World;
use siloflow::integrate::Integrator;
use siloflow::math::{Real, Vector};
use siloflow::walls::facets::{facets, of_walls};
use siloflow::walls::forces::WallForce;
use siloflow::walls::mesh::Mesh;
use siloflow::walls::{stl, Wall, Walls};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

mod pile3d;
mod slope3d;

const G: Real = 9.81;

fn scenario(file: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(file)
}

/// Table 1's particle-particle or particle-wall column, restitution 0.2.
fn law(wall: bool) -> ContactLaw {
    let (kn, ks, mu) = if wall {
        (5.6645e4, 4.5314e4, 0.35)
    } else {
        (2.8322e4, 2.5740e4, 0.33)
    };
    ContactLaw {
        kn,
        ks,
        mu,
        mu_r: 0.0,
        damping: Damping::Restitution(0.2),
    }
}

/// The vertical load of the beans on each wall in the last step (N, down positive).
fn loads(w: &World) -> Vec<Real> {
    let mut f = vec![0.0; w.walls.len()];
    for r in w.wall_force_records().flat_map(WallForce::live) {
        f[r.wall as usize] -= r.force.z;
    }
    f
}

#[test]
fn a_pile_in_a_faceted_cylinder_on_a_faceted_floor_weighs_its_weight_on_the_mesh() {
    // 300 beans of the paper's two sizes dropped from a jittered lattice into a cylinder of
    // radius 0.03 m on a floor, both one mesh of 24 facets round (the floor a fan), settled for
    // 0.45 s: the mesh carries the pile's weight (floor and, by friction, the side).
    let (radius, o) = (0.03, Vector::zeros());
    let tris: Vec<[Vector; 3]> = [
        Wall::cylinder("wall", o, radius, (0.0, 0.3)),
        Wall::disc("floor", o, 0.0, (0.0, radius)),
    ]
    .iter()
    .flat_map(|w| facets(w, 24))
    .collect();
    let mesh = Mesh::new(&tris, 0.00375 + 0.001).expect("a mesh");
    let mut walls = Walls::default();
    walls.push(Wall::mesh("silo", mesh));
    let mut p = Particles::default();
    for init in pile3d::cylinder_pile(radius, 300) {
        p.push(&init, 1033.0, MassModel::Sphere);
    }
    let mut w = World::new(
        p,
        walls,
        law(false),
        law(true),
        Vector::new(0.0, 0.0, -G),
        5e-6,
        Integrator::VelocityVerlet,
        0.001,
    );
    w.record_wall_forces = true;
    for _ in 0..90_000 {
        w.step();
    }
    let weight: Real = w.particles.mass.iter().sum::<Real>() * G;
    let n = 4000;
    let mut load = 0.0;
    for _ in 0..n {
        w.step();
        load += loads(&w)[0];
    }
    let load = load / n as Real;
    eprintln!(
        "faceted pile of {} beans, {weight:.4} N: the mesh carries {load:.4} N, KE {:.2e} J",
        w.particles.len(),
        w.particles.kinetic_energy()
    );
    assert!(
        (load - weight).abs() < 0.01 * weight,
        "the mesh carries {load} N of {weight} N"
    );
    assert!(w.crossing().is_none());
    // Inside the facets (whose middles are at the radius) and above the floor.
    assert!(w
        .particles
        .pos
        .iter()
        .all(|x| x.x.hypot(x.y) < radius / (std::f64::consts::PI / 24.0).cos() && x.z > 0.0));
}

#[test]
fn the_shipped_mesh_is_what_siloflow_mesh_writes_for_the_round_silo() {
    let round = Scenario::from_path(&scenario("silo3d_small.toml")).unwrap();
    // (What `siloflow mesh` writes.)
    let written: Vec<stl::Triangle> = of_walls(&round.all_walls(), 48)
        .into_iter()
        .map(|t| t.map(|v| [v.x, v.y, v.z]))
        .collect();
    let shipped = stl::read(&scenario("meshes/silo3d_small.stl")).unwrap();
    assert_eq!(shipped.len(), 192);
    // The file holds the coordinates to the digits `{:e}` writes (shortest round trip).
    assert_eq!(shipped, written);
    // The scenario reads it in place of the cylinder and the cone.
    let scn = Scenario::from_path(&scenario("silo3d_mesh.toml")).unwrap_or_else(|e| panic!("{e}"));
    let names: Vec<String> = scn
        .all_walls()
        .list
        .iter()
        .map(|w| w.name.clone())
        .collect();
    assert_eq!(names, ["gate", "silo"]);
    // `siloflow check` says what the mesh is and what it replaces.
    let rep = siloflow::config::check::check(&scn).to_string();
    assert!(
        rep.contains("wall silo: a mesh of 192 triangles (0 without area left out), in place of the silo's hopper, wall"),
        "{rep}"
    );
}

/// Runs a 3-D scenario for `duration` s after t = 0 (1 thread) from its settled fill; returns
/// the beans discharged, the summary's status and the saved final state.
fn run(scn: &Scenario, duration: Real) -> (usize, String, siloflow::scene::SavedState) {
    let (tx, rx) = crossbeam_channel::unbounded();
    drop(rx);
    let stop = AtomicBool::new(false);
    let opts = siloflow::scene::RunOptions {
        duration: Some(duration),
        threads: 1,
        stop: &stop,
        progress: false,
        max_overlap_ratio: 0.5,
    };
    let state = std::env::temp_dir().join(format!(
        "siloflow-mesh3d-{}-{}-{:?}.state.json",
        std::process::id(),
        scn.name,
        scn.discharge
    ));
    let start = siloflow::scene::StartFrom {
        save_state: Some(state.clone()),
        ..Default::default()
    };
    let s = siloflow::scene::run(scn, &opts, &start, &tx).expect("the run starts");
    let saved = siloflow::scene::SavedState::read(&state).expect("the state");
    let _ = std::fs::remove_file(&state);
    eprintln!(
        "{}: {} beans out in {duration} s ({}), settled {:.2} s",
        scn.name, s.discharged, s.status, s.settle_time_s
    );
    (s.discharged, s.status, saved)
}

#[test]
fn the_mesh_silo_holds_its_fill_and_discharges_as_the_round_one() {
    let mesh = Scenario::from_path(&scenario("silo3d_mesh.toml")).unwrap();
    // With the gate shut (a closed discharge), the settled fill rests on the mesh and the gate:
    // their vertical loads add up to its weight.
    let mut shut = mesh.clone();
    shut.discharge = siloflow::config::DischargeMode::Closed;
    let (_, status, state) = run(&shut, 0.02);
    assert_eq!(status, "completed");
    let mut sc = siloflow::scene::setup(&shut);
    sc.start_from_state(state, &shut).expect("the state loads");
    sc.world.record_wall_forces = true;
    let n = 2000;
    let mut load = 0.0;
    for _ in 0..n {
        sc.step();
        load += loads(&sc.world).iter().sum::<Real>();
    }
    let w = &sc.world;
    let load = load / n as Real;
    let weight: Real = w.particles.mass.iter().sum::<Real>() * G;
    eprintln!(
        "mesh silo, gate shut: walls carry {load:.4} N of {weight:.4} N, KE {:.2e} J",
        w.particles.kinetic_energy()
    );
    assert_eq!(w.particles.len(), 1000);
    assert!(
        (load - weight).abs() < 0.02 * weight,
        "the mesh and the gate carry {load} N of {weight} N"
    );
    assert!(w.crossing().is_none());
    // The same 0.5 s of discharge through the 0.03 m outlet, round and faceted.
    let round = Scenario::from_path(&scenario("silo3d_small.toml")).unwrap();
    let (out_round, s1, _) = run(&round, 0.5);
    let (out_mesh, s2, _) = run(&mesh, 0.5);
    assert!(s1 == "completed" && s2 == "completed", "{s1}, {s2}");
    assert!(
        out_round > 100,
        "only {out_round} beans out of the round silo"
    );
    let diff = (out_mesh as Real - out_round as Real).abs() / out_round as Real;
    assert!(
        diff < 0.10,
        "{out_mesh} beans out of the mesh silo against {out_round} from the round one"
    );
}

#[test]
fn the_reader_names_what_does_not_make_a_mesh_wall() {
    let src = std::fs::read_to_string(scenario("silo3d_mesh.toml")).unwrap();
    let base = scenario("");
    let err = |s: &str| {
        Scenario::from_str_in(s, "t", &base)
            .map(|_| ())
            .expect_err("must be refused")
    };
    // A file that is not there: its path, read from the scenario's folder.
    let e = err(&src.replace("meshes/silo3d_small.stl", "meshes/none.stl"));
    assert!(
        e.key == "walls.0.stl" && e.message.contains("none.stl"),
        "{e}"
    );
    assert!(e.message.contains("scenario's folder"), "{e}");
    // The gate stays; an unknown wall is named with the silo's.
    let e = err(&src.replace(r#"replaces = ["hopper", "wall"]"#, r#"replaces = ["gate"]"#));
    assert!(
        e.key == "walls.0.replaces" && e.message.contains("opens it"),
        "{e}"
    );
    let e = err(&src.replace(r#"replaces = ["hopper", "wall"]"#, r#"replaces = ["roof"]"#));
    assert!(
        e.message.contains("\"roof\"") && e.message.contains("\"hopper\", \"wall\""),
        "{e}"
    );
    let e = err(&src.replace("stl_unit_m = 1.0", "stl_unit_m = -1.0"));
    assert_eq!(e.key, "walls.0.stl_unit_m", "{e}");
    // Mesh keys on a rectangle, and rectangle keys on a mesh.
    let e = err(&src.replace(
        r#"stl = "meshes/silo3d_small.stl""#,
        "corner_m = [0, 0, 0]\nedge_a_m = [1, 0, 0]\nedge_b_m = [0, 1, 0]",
    ));
    assert!(
        e.key == "walls.0.stl_unit_m" && e.message.contains("mesh"),
        "{e}"
    );
    let e = err(&src.replace("stl_unit_m = 1.0", "corner_m = [0, 0, 0]"));
    assert!(
        e.key == "walls.0.corner_m" && e.message.contains("STL"),
        "{e}"
    );
    // A mesh smaller than the `[silo]` the lattice is placed in cuts into the fill.
    let e = err(&src.replace("stl_unit_m = 1.0", "stl_unit_m = 0.9"));
    assert!(
        e.key == "particles.fill" && e.message.contains("mesh wall cuts into the lattice"),
        "{e}"
    );
    // A file in millimetres read as metres, or the other way round, and an offset that puts
    // the mesh beside the silo or above it: refused, naming the key to fix.
    for (unit, what) in [("1000.0", "stl_unit_m"), ("0.001", "stl_unit_m")] {
        let e = err(&src.replace("stl_unit_m = 1.0", &format!("stl_unit_m = {unit}")));
        assert!(
            e.key == format!("walls.0.{what}") && e.message.contains("millimetres"),
            "{e}"
        );
    }
    for offset in ["[1.0, 0.0, 0.0]", "[0.0, 0.0, 10.0]"] {
        let e = err(&src.replace(
            "stl_unit_m = 1.0",
            &format!("stl_unit_m = 1.0\noffset_m = {offset}"),
        ));
        assert!(
            e.key == "walls.0.offset_m" && e.message.contains("misses the silo"),
            "{e}"
        );
    }
    let e = err(&src.replace(
        r#"replaces = ["hopper", "wall"]"#,
        r#"replaces = ["hopper", "wall", "hopper"]"#,
    ));
    assert!(e.message.contains("named twice"), "{e}");
    // A mesh does not slide as the side walls it replaces would.
    let e = err(&src.replace("[silo]\n", "[silo]\nwall_slide_m_s = 0.002\n"));
    assert!(
        e.key == "silo.wall_slide_m_s" && e.message.contains("\"silo\""),
        "{e}"
    );
    // Corners that are not numbers are refused with the triangle's index (slivers without
    // area are left out).
    let dir = std::env::temp_dir().join(format!("siloflow-mesh3d-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let flat = [
        [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        [[0.0; 3], [f64::INFINITY, 1.0, 1.0], [2.0, 2.0, 2.0]],
    ];
    std::fs::write(dir.join("bad.stl"), stl::write_binary(&flat)).unwrap();
    let e = Scenario::from_str_in(
        &src.replace("meshes/silo3d_small.stl", "bad.stl")
            .replace(r#"replaces = ["hopper", "wall"]"#, "")
            .replace("[pressure]\nsegments = 10\n", ""),
        "t",
        &dir,
    )
    .map(|_| ())
    .expect_err("a corner that is not a number");
    assert!(
        e.key == "walls.0.stl" && e.message.contains("triangle 1") && e.message.contains("finite"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A 6 mm bean released on a plane inclined by theta about y, the plane a mesh of triangles of
/// 4 mm (a bean rolls over an edge every few millimetres), with sliding friction `mu` and
/// rolling friction `mu_r`, from over a corner where six triangles meet; returns its
/// displacement down the slope after settling (m), its acceleration (m/s^2) and the slip ratio
/// |v - (w x r_c)| / |v| at the end.
fn mesh_incline(theta: Real, mu: Real, mu_r: Real) -> (Real, Real, Real) {
    let r: Real = 0.003;
    let (down, nrm) = slope3d::axes(theta);
    let a = 0.004;
    let at =
        |i: usize, j: usize| down * (i as Real * a) + Vector::new(0.0, j as Real * a - 0.02, 0.0);
    let tris: Vec<[Vector; 3]> = (0..150)
        .flat_map(|i| (0..10).map(move |j| (i, j)))
        .flat_map(|(i, j)| {
            [
                [at(i, j), at(i + 1, j), at(i + 1, j + 1)],
                [at(i, j), at(i + 1, j + 1), at(i, j + 1)],
            ]
        })
        .collect();
    let mut walls = Walls::default();
    walls.push(Wall::mesh("slope", Mesh::new(&tris, r + 0.001).unwrap()));
    let pw = ContactLaw {
        mu,
        mu_r,
        damping: Damping::Restitution(0.3),
        ..law(true)
    };
    let pp = ContactLaw {
        mu,
        mu_r,
        ..law(false)
    };
    let mass = 4.0 / 3.0 * std::f64::consts::PI * r.powi(3) * 1033.0;
    let sink = mass * G * theta.cos() / pw.kn;
    let mut p = Particles::default();
    let init = siloflow::engine::particles::ParticleInit {
        radius: r,
        pos: down * (3.0 * a) + nrm * (r - sink),
        vel: Vector::zeros(),
        omega: Vector::zeros(),
        class: 0,
    };
    p.push(&init, 1033.0, MassModel::Sphere);
    let mut w = World::new(
        p,
        walls,
        pp,
        pw,
        Vector::new(0.0, 0.0, -G),
        5e-6,
        Integrator::VelocityVerlet,
        0.001,
    );
    let (ds, acc, slip) = slope3d::roll(&mut w, theta, r);
    eprintln!(
        "mesh incline {:.2} deg, mu {mu}, mu_r {mu_r}: moved {ds:.3e} m ({:.1} triangle lengths), a = {acc:.5} m/s^2",
        theta.to_degrees(),
        ds / a
    );
    (ds, acc, slip)
}

#[test]
fn a_sphere_rolls_down_a_mesh_at_five_sevenths_g_sin_theta_and_slides_above_the_slip_angle() {
    // Below tan(theta) = 7/2 mu it rolls without slipping, across the triangles' edges, as on a
    // plane: 5/7 g sin(theta); above, it slides at g (sin(theta) - mu cos(theta)).
    for (mu, theta) in [(0.33, 20f64.to_radians()), (0.1, 30f64.to_radians())] {
        let (_, acc, slip) = mesh_incline(theta, mu, 0.0);
        slope3d::assert_rolls_or_slides(theta, mu, acc, slip);
    }
}

#[test]
fn a_sphere_rests_over_a_mesh_corner_below_the_rolling_friction_angle() {
    // tan(theta) = 0.8 mu_r, the bean over a corner that six triangles share: its springs held
    // from one triangle to the next, it stays, as on a plane (tests/rolling3d.rs).
    let mu_r: Real = 0.05;
    let (ds, _, _) = mesh_incline((0.8 * mu_r).atan(), 0.5, mu_r);
    assert!(ds.abs() < 1e-6, "it moved {ds} m down the slope");
}

#[test]
fn a_mesh_wider_than_its_silo_holds_the_fill_as_it_spreads() {
    // The shipped mesh scaled by 1.2 (0.12 m across, the fill placed in the 0.1 m `[silo]`):
    // the settling beans spread to the mesh's walls, inside its footprint, not through it.
    let src = std::fs::read_to_string(scenario("silo3d_mesh.toml"))
        .unwrap()
        .replace("stl_unit_m = 1.0", "stl_unit_m = 1.2");
    let scn = Scenario::from_str_in(&src, "wide", &scenario("")).unwrap_or_else(|e| panic!("{e}"));
    let (_, status, state) = run(&scn, 0.02);
    assert_eq!(status, "completed");
    let p = &state.world.particles;
    assert_eq!(p.pos.len(), 1000);
    let widest = p.pos.iter().map(|x| x.x.hypot(x.y)).fold(0.0, Real::max);
    assert!(
        widest > 0.05,
        "the fill did not spread past the silo's radius: {widest} m"
    );
}
