//! Rolling resistance (the EPSD model, `contact::rolling`) in 2-D against analytic values: a
//! bean rests on a slope below tan(theta) = mu_r and rolls down a steeper one at
//! a = 5/7 g (sin theta - mu_r cos theta); a bean rolling on a floor stops after
//! d = 7 v0^2 / (10 mu_r g); and with rolling on, a saved run resumes bitwise and 1 and 2
//! threads give the same bits.

extern crate siloflow2d as siloflow;

mod common;
use common::*;
use siloflow::config::Scenario;
use siloflow::contact::{ContactLaw, Damping};
use siloflow::engine::World;
use siloflow::integrate::Integrator;
use siloflow::math::{Real, Vector, PI};
use siloflow::scene::{self, SavedState};
use siloflow::walls::Wall;

const G: Real = 9.81;
const R: Real = 0.003;
/// Sliding friction high enough that the bean never slips (tan theta < 7/2 mu).
const MU: Real = 0.5;
const MU_R: Real = 0.05;

/// Table 1's particle-wall law with sliding and rolling friction.
fn wall_law() -> ContactLaw {
    ContactLaw {
        kn: 5.6645e4,
        ks: 4.5314e4,
        mu: MU,
        mu_r: MU_R,
        damping: Damping::Restitution(0.3),
    }
}

fn mass() -> Real {
    4.0 / 3.0 * PI * R.powi(3) * 1033.0
}

/// A bean resting (at its static overlap) on a wall from `a` along the unit `dir`, whose
/// outward normal is `nrm`, at `along` m from `a`, with velocity `v` (m/s) and spin `w`
/// (rad/s).
fn bean_on(a: Vector, dir: Vector, nrm: Vector, along: Real, v: Vector, w: Real) -> World {
    let law = wall_law();
    let sink = mass() * G * nrm.y / law.kn;
    let start = a + dir * along + nrm * (R - sink);
    let mut bean = disk(R, (start.x, start.y), (v.x, v.y));
    bean.omega = w;
    let pp = ContactLaw {
        kn: 2.8322e4,
        ks: 2.574e4,
        ..law
    };
    world(
        &[bean],
        vec![Wall::new("wall", a, a + dir * 2.0)],
        pp,
        law,
        (0.0, -G),
        5e-6,
        Integrator::VelocityVerlet,
    )
}

/// A bean released at rest on a slope of angle theta (rad): after 0.02 s of settling, its
/// displacement down the slope over the next 0.2 s (m), its acceleration fitted over them
/// (m/s^2), and its largest speed (m/s) and spin times radius (m/s) over their last 0.1 s.
fn slope(theta: Real) -> (Real, Real, Real, Real) {
    let (c, s) = (theta.cos(), theta.sin());
    let dir = Vector::new(c, -s);
    let mut w = bean_on(
        Vector::zeros(),
        dir,
        Vector::new(s, c),
        0.05,
        Vector::zeros(),
        0.0,
    );
    for _ in 0..4000 {
        w.step();
    }
    let (s0, v0, t0) = (
        w.particles.pos[0].dot(&dir),
        w.particles.vel[0].dot(&dir),
        w.time,
    );
    let (mut v_max, mut spin_max) = (0.0 as Real, 0.0 as Real);
    for k in 0..40000 {
        w.step();
        if k >= 20000 {
            v_max = v_max.max(w.particles.vel[0].norm());
            spin_max = spin_max.max(w.particles.omega[0].abs() * R);
        }
    }
    let t = w.time - t0;
    let ds = w.particles.pos[0].dot(&dir) - s0;
    (ds, 2.0 * (ds - v0 * t) / (t * t), v_max, spin_max)
}

#[test]
fn a_bean_rests_on_a_slope_below_the_rolling_friction_angle() {
    // tan(theta) = 0.8 mu_r: the rolling spring holds the bean. Without rolling damping it
    // rocks about its rest by M / k_r, a fraction of a micrometre (contact::rolling).
    let theta = (0.8 * MU_R).atan();
    let (ds, _, v_max, spin_max) = slope(theta);
    assert!(ds.abs() < 1e-6, "it moved {ds} m down the slope");
    assert!(
        v_max < 5e-4 && spin_max < 5e-4,
        "speed {v_max}, spin x r {spin_max} m/s"
    );
    // Without rolling friction the same bean rolls away at 5/7 g sin(theta).
    let mut free = bean_on(
        Vector::zeros(),
        Vector::new(theta.cos(), -theta.sin()),
        Vector::new(theta.sin(), theta.cos()),
        0.05,
        Vector::zeros(),
        0.0,
    );
    free.pw.mu_r = 0.0;
    for _ in 0..44000 {
        free.step();
    }
    assert!(free.particles.vel[0].norm() > 0.05);
}

#[test]
fn a_bean_rolls_down_a_steeper_slope_at_five_sevenths_g_sin_minus_mu_r_cos() {
    for tan in [2.0 * MU_R, 4.0 * MU_R] {
        let theta: Real = Real::atan(tan);
        let (_, acc, _, _) = slope(theta);
        let expect = 5.0 / 7.0 * G * (theta.sin() - MU_R * theta.cos());
        assert!(
            (acc - expect).abs() / expect < 0.02,
            "tan(theta) {tan}: a = {acc}, expected {expect}"
        );
    }
}

#[test]
fn a_bean_rolling_on_a_floor_stops_after_seven_v0_squared_over_ten_mu_r_g() {
    let v0 = 0.1;
    // Rolling without slip to +x on a floor below it turns it clockwise: omega = -v / r.
    let mut w = bean_on(
        Vector::new(-0.1, 0.0),
        Vector::new(1.0, 0.0),
        Vector::new(0.0, 1.0),
        0.1,
        Vector::new(v0, 0.0),
        -v0 / R,
    );
    let x0 = w.particles.pos[0].x;
    let mut stopped = None;
    for _ in 0..200_000 {
        w.step();
        if w.particles.vel[0].x <= 0.0 {
            stopped = Some(w.particles.pos[0].x - x0);
            break;
        }
    }
    let d = stopped.expect("it must stop");
    let expect = 7.0 * v0 * v0 / (10.0 * MU_R * G);
    assert!(
        (d - expect).abs() / expect < 0.03,
        "stopped after {d} m, expected {expect}"
    );
}

/// The silo of tests/processes.rs with rolling friction on both contact types.
const SILO: &str = r#"
[time]
dt_s = 5.2711e-6
duration_s = 0.3
[silo]
width_m = 0.2
height_m = 0.5
hopper_angle_deg = 45
outlet_width_m = 0.04
[particles]
density_kg_m3 = 1033
seed = 3
classes = [{ diameter_m = 0.006, count = 200 }, { diameter_m = 0.0075, count = 200 }]
[particles.fill]
method = "lattice"
settle_s = 0.05
settle_damping = { restitution = 0.1 }
[discharge]
mode = "constant"
[pressure]
[materials.particle_particle]
damping = { restitution = 0.5 }
rolling_friction = 0.05
[materials.particle_wall]
damping = { restitution = 0.5 }
rolling_friction = 0.1
"#;

#[test]
fn a_resumed_run_with_rolling_friction_continues_bitwise() {
    let scn = Scenario::from_str(SILO, "t").unwrap();
    let mut a = scene::setup(&scn);
    let n1 = (0.15 / a.world.dt) as usize; // 0.1 s past the gate opening
    let n2 = 6000;
    for _ in 0..n1 {
        a.step();
    }
    let dir = std::env::temp_dir().join(format!("siloflow-roll-resume-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("mid.state.json");
    a.save_state("t").write(&path).unwrap();
    // The state holds the rolling springs of pairs and wall contacts.
    let saved = SavedState::read(&path).unwrap();
    let rolling = |m: &Real| *m != 0.0;
    assert!(saved.world.nl.roll.iter().filter(|m| rolling(m)).count() > 100);
    assert!(saved
        .world
        .particles
        .wall_rolls
        .iter()
        .flatten()
        .any(rolling));
    for _ in 0..n2 {
        a.step();
    }
    let mut b = scene::setup(&scn);
    b.load_state(saved).unwrap();
    for _ in 0..n2 {
        b.step();
    }
    assert!(a.log.discharged > 0 && a.world.contact_count() > 50);
    assert_eq!(a.world.steps, b.world.steps);
    assert_eq!(a.world.particles.id, b.world.particles.id);
    let (pa, pb) = (&a.world.particles, &b.world.particles);
    for i in 0..pa.len() {
        assert_eq!(pa.pos[i], pb.pos[i], "slot {i}");
        assert_eq!(pa.vel[i], pb.vel[i]);
        assert_eq!(pa.omega[i], pb.omega[i]);
        assert_eq!(pa.wall_rolls[i], pb.wall_rolls[i]);
    }
    assert_eq!(a.world.nl.roll, b.world.nl.roll);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn one_and_two_threads_give_the_same_bits_with_rolling_friction() {
    let scn = Scenario::from_str(SILO, "t").unwrap();
    let run = |threads: usize| {
        let mut sc = scene::setup(&scn);
        sc.world.parallel_min_particles = 0;
        sc.world.set_threads(threads);
        for _ in 0..((0.1 / sc.world.dt) as usize) {
            sc.step();
        }
        // Steps in one job (the kick left due, parts made ahead and undone at rebuilds).
        let mut made = 0;
        while made < 4000 {
            made += sc.steps_deferring_kick(50.min(4000 - made) as u64) as usize;
        }
        sc.world.complete_kick();
        sc.world
    };
    let (a, b) = (run(1), run(2));
    assert_eq!(a.steps, b.steps);
    assert!(a.contact_count() > 100, "the pile should be in contact");
    assert!(a.nl.roll.iter().filter(|m| **m != 0.0).count() > 100);
    assert_eq!(a.particles.id, b.particles.id);
    for i in 0..a.particles.len() {
        assert_eq!(a.particles.pos[i], b.particles.pos[i], "particle {i}");
        assert_eq!(a.particles.vel[i], b.particles.vel[i]);
        assert_eq!(a.particles.omega[i], b.particles.omega[i]);
    }
    assert_eq!(a.nl.roll, b.nl.roll);
}
