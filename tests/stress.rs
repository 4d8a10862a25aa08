//! Stress suite: stability limits measured against the predicted ones, heavy damping, fast
//! impacts, mixed sizes and long undamped runs. (The slow sweeps live in the work-precision
//! benchmark, `siloflow bench`.)

extern crate siloflow2d as siloflow;

mod common;
use common::*;
use siloflow::contact::damping::{damping_ratio, zeta_from_restitution};
use siloflow::contact::{ContactLaw, Damping};
use siloflow::integrate::{Integrator, Stability};
use siloflow::math::{Real, Vector, PI};
use siloflow::pairs::grid::{brute_force_pairs, NeighbourList};
use siloflow::walls::Wall;

fn mass(r: Real) -> Real {
    4.0 / 3.0 * PI * r.powi(3) * 1033.0
}

#[test]
fn verlet_blows_up_where_the_predicted_limit_says() {
    let m = mass(0.003);
    let w0 = (2.8322e4 / m).sqrt();
    for &e in &[1.0, 0.5, 0.1] {
        let d = if e == 1.0 {
            Damping::Eta(0.0)
        } else {
            Damping::Restitution(e)
        };
        let zeta = if e == 1.0 {
            0.0
        } else {
            zeta_from_restitution(e)
        };
        let Stability::Below(lim) = Integrator::VelocityVerlet.stability(w0, zeta, 0.0) else {
            panic!()
        };
        let below = pressed(Integrator::VelocityVerlet, d, 0.95 * lim, 4000);
        let above = pressed(Integrator::VelocityVerlet, d, 1.2 * lim, 20000);
        assert!(
            below.is_finite() && below < 10.0,
            "e = {e}: stable at 0.95 x limit, got {below}"
        );
        assert!(above > 1e3, "e = {e}: unstable at 1.2 x limit, got {above}");
    }
}

#[test]
fn implicit_dashpot_survives_the_literal_damping_at_the_paper_dt() {
    // Table 1 read literally: eta = 130.48 N s/m, zeta ~ 50 for this particle on a wall.
    let m = mass(0.003);
    let z = damping_ratio(2.8322e4, 130.48, m);
    assert!(z > 20.0);
    let dt = 5.2711e-6;
    let plain = pressed(Integrator::VelocityVerlet, Damping::Eta(130.48), dt, 2000);
    let implicit = pressed(
        Integrator::VerletImplicitDashpot,
        Damping::Eta(130.48),
        dt,
        2000,
    );
    assert!(
        plain.is_infinite() || plain > 1e3,
        "plain Verlet must blow up: {plain}"
    );
    assert!(
        implicit < 1.0,
        "the implicit dashpot must stay stable and damp: {implicit}"
    );
    let Stability::Below(lim) =
        Integrator::VerletImplicitDashpot.stability((2.8322e4 / m).sqrt(), z, dt)
    else {
        panic!()
    };
    assert!(lim > dt, "predicted limit {lim} must admit the paper's dt");
}

#[test]
fn fast_impacts_are_resolved_or_stopped_by_the_guard() {
    // 20 m/s onto a wall: overlap ~ v sqrt(m/k) = 0.3 R, resolved with the rebound speed
    // given by e; 60 m/s: ~0.65 R, which the guard (limit 0.5 R) refuses to call physical.
    let r = 0.003;
    let l = law(Damping::Restitution(0.5), 0.0);
    let pw = ContactLaw { kn: 5.6645e4, ..l };
    for (v, allowed) in [(20.0, true), (60.0, false)] {
        let mut w = world(
            &[disk(r, (0.0, r + 1e-4), (0.0, -v))],
            vec![Wall::new(
                "floor",
                Vector::new(-1.0, 0.0),
                Vector::new(1.0, 0.0),
            )],
            l,
            pw,
            (0.0, 0.0),
            1e-7,
            Integrator::VelocityVerlet,
        );
        let mut worst: Real = 0.0;
        for _ in 0..4000 {
            w.step();
            worst = worst.max(w.max_overlap_ratio());
        }
        let tripped = siloflow::scene::guard(&w, 0.5, worst).is_some();
        assert_eq!(!tripped, allowed, "v = {v}: worst overlap {worst}");
        if allowed {
            let e = w.particles.vel[0].y / v;
            assert!((e - 0.5).abs() < 0.02, "rebound e = {e}");
        }
    }
}

#[test]
fn mixed_tiny_and_large_particles_are_paired_correctly() {
    let mut inits = Vec::new();
    let mut rng = siloflow::math::rng::Rng::new(9);
    while inits.len() < 300 {
        let r = if inits.len() % 10 == 0 { 0.01 } else { 0.0005 };
        let p = Vector::new(0.3 * rng.uniform(), 0.3 * rng.uniform());
        if inits
            .iter()
            .all(|q: &siloflow::engine::particles::ParticleInit| (q.pos - p).norm() > q.radius + r)
        {
            inits.push(disk(r, (p.x, p.y), (0.0, 0.0)));
        }
    }
    let l = law(Damping::Restitution(0.5), 0.3);
    let mut w = world(
        &inits,
        vec![],
        l,
        l,
        (0.0, 0.0),
        1e-6,
        Integrator::VelocityVerlet,
    );
    let mut nl = NeighbourList::new(0.0003);
    nl.save_history(&w.particles);
    nl.build(&mut w.particles);
    let mut got: Vec<(u32, u32)> = (0..nl.len()).map(|k| (nl.first[k], nl.second[k])).collect();
    got.sort();
    assert_eq!(got, brute_force_pairs(&w.particles, 0.0003));
}

#[test]
fn long_undamped_run_keeps_its_energy() {
    // Two elastic frictionless beans bouncing in a closed box for 2 million steps.
    let l = ContactLaw {
        kn: 2.8322e4,
        ks: 0.0,
        mu: 0.0,
        mu_r: 0.0,
        damping: Damping::Eta(0.0),
    };
    let b = |a: (Real, Real), c: (Real, Real)| {
        Wall::new("w", Vector::new(a.0, a.1), Vector::new(c.0, c.1))
    };
    let mut w = world(
        &[
            disk(0.003, (0.02, 0.03), (0.7, -0.3)),
            disk(0.00375, (0.05, 0.05), (-0.4, 0.5)),
        ],
        vec![
            b((0.0, 0.0), (0.1, 0.0)),
            b((0.1, 0.0), (0.1, 0.1)),
            b((0.1, 0.1), (0.0, 0.1)),
            b((0.0, 0.1), (0.0, 0.0)),
        ],
        l,
        l,
        (0.0, -9.81),
        2e-6,
        Integrator::VelocityVerlet,
    );
    let energy = |w: &siloflow::engine::World| {
        w.particles.kinetic_energy() + w.potential_energy() + w.elastic_energy()
    };
    let e0 = energy(&w);
    let mut worst: Real = 0.0;
    for s in 0..2_000_000 {
        w.step();
        if s % 1000 == 0 {
            worst = worst.max(((energy(&w) - e0) / e0).abs());
        }
    }
    assert!(worst < 5e-3, "relative energy drift {worst}");
}

#[test]
fn guard_stops_a_dense_pile_above_the_stable_dt_and_lets_it_run_below() {
    let pile = |dt: Real| {
        format!(
            r#"
[time]
dt_s = {dt}
duration_s = 0.1
[silo]
width_m = 0.1
height_m = 0.3
hopper_angle_deg = 30
outlet_width_m = 0.03
[particles]
density_kg_m3 = 1033
classes = [{{ diameter_m = 0.006, count = 150 }}, {{ diameter_m = 0.0075, count = 150 }}]
[particles.fill]
method = "lattice"
settle_s = 0.3
[discharge]
mode = "closed"
[materials.particle_particle]
damping = {{ gamma_per_s = 130.48 }}
[materials.particle_wall]
damping = {{ gamma_per_s = 139.62 }}
"#
        )
    };
    let run = |dt: Real| {
        let scn = siloflow::config::Scenario::from_str(&pile(dt), "pile").unwrap();
        let stable = siloflow::config::check::check(&scn).stable_dt.unwrap();
        let (tx, rx) = crossbeam_channel::unbounded();
        let stop = std::sync::atomic::AtomicBool::new(false);
        let opts = siloflow::scene::RunOptions {
            duration: None,
            threads: 1,
            stop: &stop,
            progress: false,
            max_overlap_ratio: 0.5,
        };
        let s = siloflow::scene::run(&scn, &opts, &Default::default(), &tx).unwrap();
        drop(rx);
        (s.status, s.stop_reason, stable)
    };
    let (ok, _, stable) = run(2e-5);
    assert_eq!(ok, "completed");
    // Twice the predicted limit: the pile blows up and the guard must say so (it once ran to
    // the end with beans tunnelling out through the walls).
    let (bad, why, _) = run(2.0 * stable);
    assert_eq!(bad, "blown_up", "{why:?}");
}

#[test]
fn implicit_dashpot_keeps_a_dense_pile_at_rest_when_the_literal_damping_is_switched_on() {
    // A pile settled under weak damping (restitution 0.1), then Table 1's damping read as eta
    // in N s/m (x = eta dt / m* ~ 12 at the paper's dt) under the implicit dashpot. Removing a
    // whole pair's relative velocity per contact in one step over-corrects a bean pressed by
    // several neighbours: uncapped, this pile rang up until the energy guard stopped it at
    // t = 0.00075 s; capped (IMPLICIT_DASHPOT_CAP) it rests, the gate closed, no input.
    let src = r#"
[time]
dt_s = 5.2711e-6
duration_s = 0.02
integrator = "verlet_implicit_dashpot"
[silo]
width_m = 0.12
height_m = 0.3
hopper_angle_deg = 30
outlet_width_m = 0.026
[particles]
density_kg_m3 = 1033
classes = [{ diameter_m = 0.006, count = 280 }, { diameter_m = 0.0075, count = 320 }]
[particles.fill]
method = "lattice"
settle_s = 0.5
settle_damping = { restitution = 0.1 }
[discharge]
mode = "closed"
[materials.particle_particle]
damping = { eta_n_s_per_m = 130.48 }
[materials.particle_wall]
damping = { eta_n_s_per_m = 139.62 }
"#;
    let scn = siloflow::config::Scenario::from_str(src, "literal_pile").unwrap();
    let s = run_quietly(&scn);
    assert_eq!(s.status, "completed", "{:?}", s.stop_reason);
    assert_eq!(s.particles_final, 600);
}

/// A small open silo holding one bean with the given velocity (m/s), at the time step `dt_s`.
fn thrown_bean(pos: (f64, f64), vel: (f64, f64), dt_s: f64) -> siloflow::config::Scenario {
    let src = format!(
        r#"
[time]
dt_s = {dt_s}
duration_s = 0.3
[silo]
width_m = 0.2
height_m = 0.5
hopper_angle_deg = 45
outlet_width_m = 0.04
[discharge]
mode = "closed"
[materials.particle_particle]
damping = {{ restitution = 0.5 }}
[materials.particle_wall]
damping = {{ restitution = 0.5 }}
[[bodies]]
diameter_m = 0.0075
position_m = [{}, {}]
velocity_m_s = [{}, {}]
"#,
        pos.0, pos.1, vel.0, vel.1
    );
    siloflow::config::Scenario::from_str(&src, "thrown").unwrap()
}

fn run_quietly(scn: &siloflow::config::Scenario) -> siloflow::io::summary::Summary {
    let (tx, _rx) = crossbeam_channel::unbounded();
    let stop = std::sync::atomic::AtomicBool::new(false);
    let opts = siloflow::scene::RunOptions {
        duration: None,
        threads: 1,
        stop: &stop,
        progress: false,
        max_overlap_ratio: 0.5,
    };
    siloflow::scene::run(scn, &opts, &siloflow::scene::StartFrom::default(), &tx).unwrap()
}

#[test]
fn a_bean_through_a_side_wall_stops_the_run_as_tunnelling_with_the_dt_advice() {
    // 80 m/s into the right wall: the wall spring (w0 = 1.6e4 rad/s) cannot stop it within its
    // radius (v / w0 = 5.1 mm > 3.75 mm), and its centre goes through in one of the steps.
    let s = run_quietly(&thrown_bean((0.1, 0.3), (80.0, 0.0), 2e-5));
    assert_eq!(s.status, "blown_up");
    let why = s.stop_reason.unwrap();
    for part in [
        "particle 0",
        "went through the wall \"right_wall\"",
        "tunnelling",
        "dt",
    ] {
        assert!(why.contains(part), "{part}: {why}");
    }
    assert_eq!(
        s.lost, 0,
        "a bean through a wall is not a bean lost over an open boundary"
    );
}

#[test]
fn a_bean_thrown_over_the_top_is_removed_with_a_warning_and_the_run_goes_on() {
    let scn = thrown_bean((0.1, 0.45), (1.0, 3.0), 5e-6);
    let s = run_quietly(&scn);
    assert_eq!(s.status, "completed", "{:?}", s.stop_reason);
    assert_eq!((s.lost, s.particles_final), (1, 0));
    // The warning names the bean and where it went.
    let mut sc = siloflow::scene::setup(&scn);
    while sc.log.lost == 0 && sc.world.time < 0.3 {
        sc.step();
        sc.sweep_boundaries();
    }
    let (t, text) = sc.log.events.last().expect("a warning").clone();
    assert!(text.starts_with(siloflow::scene::WARNING), "{text}");
    assert!(text.contains("bean 0 left over the top"), "{text}");
    // It left the footprint after flying over the wall's top (0.1 m across at 1 m/s).
    assert!(t > 0.1 && t < 0.2, "t = {t}");
}

#[test]
fn the_wall_contacts_find_a_crossing_in_the_step_it_happens() {
    // A bean at 120 m/s (2.4 mm a step) into a vertical wall at x = 0: the wall spring cannot
    // stop it within its radius (v / w0 = 7.6 mm); no crossing is reported before its centre
    // passes the wall, and one is in that step.
    let r = 0.00375;
    let law_w = law(Damping::Restitution(0.9), 0.35);
    let wall = Wall::new("wall", Vector::new(0.0, -0.1), Vector::new(0.0, 0.1));
    let mut w = world(
        &[disk(r, (-0.01, 0.0), (120.0, 0.0))],
        vec![wall],
        law_w,
        ContactLaw {
            kn: 5.6645e4,
            ..law_w
        },
        (0.0, 0.0),
        2e-5,
        Integrator::VelocityVerlet,
    );
    let mut passed_at = None;
    for step in 0..100 {
        let before = w.particles.pos[0].x;
        w.step();
        let after = w.particles.pos[0].x;
        if before < 0.0 && after > 0.0 {
            passed_at = Some(step);
        }
        if w.crossing().is_some() {
            assert_eq!(passed_at, Some(step), "reported in another step");
            let c = w.crossing().unwrap();
            assert_eq!((c.id, c.wall), (0, 0));
            return;
        }
    }
    panic!("the crossing was not found (centre passed at step {passed_at:?})");
}
