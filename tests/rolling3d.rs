//! Rolling resistance (the EPSD model, `contact::rolling`) in 3-D against analytic values: a
//! sphere rests on an inclined rectangle below tan(theta) = mu_r and rolls down a steeper one
//! at a = 5/7 g (sin theta - mu_r cos theta); a sphere rolling on a floor stops after
//! d = 7 v0^2 / (10 mu_r g); a spin about the contact normal feels no rolling torque; and 1
//! and 2 threads give the same bits with rolling on.

extern crate siloflow3d as siloflow;

use siloflow::contact::{ContactLaw, Damping};
use siloflow::engine::particles::{MassModel, ParticleInit, Particles};
use siloflow::engine::World;
use siloflow::integrate::Integrator;
use siloflow::math::{Real, Vector, PI};
use siloflow::walls::{Wall, Walls};

const G: Real = 9.81;
const RHO: Real = 1033.0;
const R: Real = 0.003;
/// Sliding friction high enough that the sphere never slips (tan theta < 7/2 mu).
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

/// Table 1's particle-particle law with sliding and rolling friction.
fn pair_law() -> ContactLaw {
    ContactLaw {
        kn: 2.8322e4,
        ks: 2.574e4,
        ..wall_law()
    }
}

fn world(inits: &[ParticleInit], walls: Vec<Wall>) -> World {
    let mut p = Particles::default();
    for i in inits {
        p.push(i, RHO, MassModel::Sphere);
    }
    let mut w = Walls::default();
    for wall in walls {
        w.push(wall);
    }
    w.update_shared();
    World::new(
        p,
        w,
        pair_law(),
        wall_law(),
        Vector::new(0.0, 0.0, -G),
        5e-6,
        Integrator::VelocityVerlet,
        0.001,
    )
}

/// A sphere resting (at its static overlap) on a rectangle that runs from the origin along the
/// unit `down` (2 m, and 0.4 m across along y), whose normal is `nrm`, at 0.05 m along it,
/// with velocity `v` (m/s) and spin `w` (rad/s).
fn sphere_on(down: Vector, nrm: Vector, v: Vector, w: Vector) -> World {
    let mass = 4.0 / 3.0 * PI * R.powi(3) * RHO;
    let sink = mass * G * nrm.z / wall_law().kn;
    let plane = Wall::rectangle(
        "plane",
        Vector::new(0.0, -0.2, 0.0),
        down * 2.0,
        Vector::new(0.0, 0.4, 0.0),
    );
    let bean = ParticleInit {
        radius: R,
        pos: down * 0.05 + nrm * (R - sink),
        vel: v,
        omega: w,
        class: 0,
    };
    world(&[bean], vec![plane])
}

/// A sphere released at rest on a slope of angle theta (rad, tilted about y): after 0.02 s of
/// settling, its displacement down the slope over the next 0.2 s (m), its acceleration fitted
/// over them (m/s^2), and its largest speed (m/s) and spin times radius (m/s) over their last
/// 0.1 s.
fn slope(theta: Real) -> (Real, Real, Real, Real) {
    let (c, s) = (theta.cos(), theta.sin());
    let down = Vector::new(c, 0.0, -s);
    let mut w = sphere_on(
        down,
        Vector::new(s, 0.0, c),
        Vector::zeros(),
        Vector::zeros(),
    );
    for _ in 0..4000 {
        w.step();
    }
    let (s0, v0, t0) = (
        w.particles.pos[0].dot(&down),
        w.particles.vel[0].dot(&down),
        w.time,
    );
    let (mut v_max, mut spin_max) = (0.0 as Real, 0.0 as Real);
    for k in 0..40000 {
        w.step();
        if k >= 20000 {
            v_max = v_max.max(w.particles.vel[0].norm());
            spin_max = spin_max.max(w.particles.omega[0].norm() * R);
        }
    }
    let t = w.time - t0;
    let ds = w.particles.pos[0].dot(&down) - s0;
    assert!(w.particles.pos[0].y.abs() < 1e-9, "it left its plane");
    (ds, 2.0 * (ds - v0 * t) / (t * t), v_max, spin_max)
}

#[test]
fn a_sphere_rests_on_a_slope_below_the_rolling_friction_angle() {
    // tan(theta) = 0.8 mu_r: the rolling spring holds it, rocking by a fraction of a
    // micrometre (no rolling damping, contact::rolling).
    let (ds, _, v_max, spin_max) = slope((0.8 * MU_R).atan());
    assert!(ds.abs() < 1e-6, "it moved {ds} m down the slope");
    assert!(
        v_max < 5e-4 && spin_max < 5e-4,
        "speed {v_max}, spin x r {spin_max} m/s"
    );
}

#[test]
fn a_sphere_rolls_down_a_steeper_slope_at_five_sevenths_g_sin_minus_mu_r_cos() {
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
fn a_sphere_rolling_on_a_floor_stops_after_seven_v0_squared_over_ten_mu_r_g() {
    // Rolling without slip along the diagonal of the floor: v = w x (r z).
    let v0 = 0.1;
    let dir = Vector::new(1.0, 1.0, 0.0).normalize();
    let spin = Vector::z().cross(&dir) * (v0 / R);
    let mut w = sphere_on(Vector::x(), Vector::z(), dir * v0, spin);
    let x0 = w.particles.pos[0];
    let mut stopped = None;
    for _ in 0..200_000 {
        w.step();
        if w.particles.vel[0].dot(&dir) <= 0.0 {
            stopped = Some((w.particles.pos[0] - x0).dot(&dir));
            break;
        }
    }
    let d = stopped.expect("it must stop");
    let expect = 7.0 * v0 * v0 / (10.0 * MU_R * G);
    assert!(
        (d - expect).abs() / expect < 0.03,
        "stopped after {d} m, expected {expect}"
    );
    let sideways = (w.particles.pos[0] - x0).cross(&dir).norm();
    assert!(sideways < 1e-6, "it strayed {sideways} m off its line");
}

#[test]
fn a_spin_about_the_contact_normal_feels_no_rolling_torque() {
    // Twisting is not rolling: a sphere spinning about the vertical on a floor keeps its spin
    // (no twisting friction in the law), and its rolling springs stay zero.
    let mut w = sphere_on(
        Vector::x(),
        Vector::z(),
        Vector::zeros(),
        Vector::new(0.0, 0.0, 50.0),
    );
    for _ in 0..20000 {
        w.step();
    }
    let om = w.particles.omega[0];
    assert!(
        (om.z - 50.0).abs() < 1e-9 && om.x.abs() < 1e-9 && om.y.abs() < 1e-9,
        "{om}"
    );
    assert!(w.particles.wall_rolls[0].iter().all(|m| m.norm() < 1e-15));
}

#[test]
fn one_and_two_threads_give_the_same_bits_with_rolling_friction() {
    // A heap falling into a box of five rectangles, as in tests/physics3d.rs.
    let run = |threads: usize| {
        let mut inits = Vec::new();
        for i in 0..2000u32 {
            let (a, b, c) = (i % 12, (i / 12) % 12, i / 144);
            let jitter = ((i * 2654435761u32) % 1000) as Real * 1e-6;
            inits.push(ParticleInit {
                radius: 0.003 + 0.00075 * (i % 2) as Real,
                pos: Vector::new(
                    -0.05 + 0.0085 * a as Real + jitter,
                    -0.05 + 0.0085 * b as Real,
                    0.005 + 0.0085 * c as Real,
                ),
                vel: Vector::new(0.0, 0.0, -0.5),
                omega: Vector::new(jitter * 1e4, 0.0, -jitter * 1e4),
                class: 0,
            });
        }
        let side = Wall::rectangle;
        let (lo, w12, h) = (-0.06, 0.12, 0.3);
        let walls = vec![
            side(
                "floor",
                Vector::new(lo, lo, 0.0),
                Vector::new(w12, 0.0, 0.0),
                Vector::new(0.0, w12, 0.0),
            ),
            side(
                "left",
                Vector::new(lo, lo, 0.0),
                Vector::new(0.0, w12, 0.0),
                Vector::new(0.0, 0.0, h),
            ),
            side(
                "right",
                Vector::new(-lo, lo, 0.0),
                Vector::new(0.0, w12, 0.0),
                Vector::new(0.0, 0.0, h),
            ),
            side(
                "front",
                Vector::new(lo, lo, 0.0),
                Vector::new(w12, 0.0, 0.0),
                Vector::new(0.0, 0.0, h),
            ),
            side(
                "back",
                Vector::new(lo, -lo, 0.0),
                Vector::new(w12, 0.0, 0.0),
                Vector::new(0.0, 0.0, h),
            ),
        ];
        let mut w = world(&inits, walls);
        w.set_threads(threads);
        for _ in 0..16000 {
            w.step();
        }
        // Steps that leave the last kick to the next (on two threads: in one job, with parts
        // made ahead of the rebuild decision).
        for _ in 0..4000 {
            w.step_deferring_kick();
        }
        w.complete_kick();
        assert!(w.contact_count() > 1000, "{} contacts", w.contact_count());
        assert!(w.nl.roll.iter().filter(|m| m.norm() > 0.0).count() > 1000);
        let p = &w.particles;
        (
            p.pos.clone(),
            p.vel.clone(),
            p.omega.clone(),
            w.nl.roll.clone(),
            p.wall_rolls.clone(),
        )
    };
    let (a, b) = (run(1), run(2));
    assert!(a == b, "1 and 2 threads differ");
}
