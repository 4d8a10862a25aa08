//! Physics against analytic results: free fall, a dashpot collision's restitution and contact
//! time, momentum conservation, an incline (roll below the slip angle, slide above), and the
//! integrators' stability claims.

extern crate siloflow2d as siloflow;

mod common;
use common::*;
use siloflow::contact::damping::{contact_time, damping_ratio};
use siloflow::contact::Damping;
use siloflow::integrate::Integrator;
use siloflow::math::{Real, Vector, PI};
use siloflow::walls::Wall;

const G: Real = 9.81;

#[test]
fn free_fall_matches_parabola() {
    // Velocity Verlet is exact for constant acceleration: y = y0 + v0 t - g t^2 / 2.
    let dt = 1e-4;
    let mut w = world(
        &[disk(0.003, (0.0, 1.0), (0.2, 1.5))],
        vec![],
        law(Damping::Restitution(0.5), 0.3),
        law(Damping::Restitution(0.5), 0.3),
        (0.0, -G),
        dt,
        Integrator::VelocityVerlet,
    );
    for _ in 0..5000 {
        w.step();
    }
    let t = w.time;
    let p = &w.particles;
    let y = 1.0 + 1.5 * t - 0.5 * G * t * t;
    assert!((p.pos[0].y - y).abs() < 1e-9, "y {} vs {}", p.pos[0].y, y);
    assert!((p.pos[0].x - 0.2 * t).abs() < 1e-12);
    assert!((p.vel[0].y - (1.5 - G * t)).abs() < 1e-9);
}

/// Head-on collision of two particles; returns (restitution, contact time) measured.
fn head_on(
    r1: Real,
    r2: Real,
    damping: Damping,
    steps_per_tc: Real,
    integ: Integrator,
) -> (Real, Real, Real, Real) {
    let l = law(damping, 0.0);
    let m1 = 4.0 / 3.0 * PI * r1.powi(3) * 1033.0;
    let m2 = 4.0 / 3.0 * PI * r2.powi(3) * 1033.0;
    let me = m1 * m2 / (m1 + m2);
    let eta = l.eta(me);
    let tc = contact_time(l.kn, eta, me);
    let dt = tc / steps_per_tc;
    let v0 = 0.5;
    // Start just touching so the contact begins at t = 0 within a step.
    let gap = 1e-9;
    let mut w = world(
        &[
            disk(r1, (0.0, 0.0), (v0, 0.0)),
            disk(r2, (r1 + r2 + gap, 0.0), (-v0, 0.0)),
        ],
        vec![],
        l,
        l,
        (0.0, 0.0),
        dt,
        integ,
    );
    // Contact start and end: zero crossings of the gap, interpolated within the step.
    let mut t_start = None;
    let mut t_end = None;
    let gap =
        |w: &siloflow::engine::World| (w.particles.pos[1] - w.particles.pos[0]).norm() - (r1 + r2);
    let mut g_prev = gap(&w);
    for _ in 0..(10.0 * steps_per_tc) as usize {
        let t_prev = w.time;
        w.step();
        let g = gap(&w);
        let cross = t_prev + dt * g_prev / (g_prev - g);
        if g < 0.0 && g_prev >= 0.0 && t_start.is_none() {
            t_start = Some(cross);
        }
        if g >= 0.0 && g_prev < 0.0 && t_start.is_some() {
            t_end = Some(cross);
            break;
        }
        g_prev = g;
    }
    let p = &w.particles;
    let rel_after = (p.vel[1] - p.vel[0]).x;
    let e = rel_after / (2.0 * v0);
    let measured_tc = t_end.unwrap() - t_start.unwrap();
    (e, measured_tc, tc, damping_ratio(l.kn, eta, me))
}

#[test]
fn collision_restitution_and_contact_time_at_50_steps() {
    for &e_req in &[0.3, 0.5, 0.9] {
        let (e, tc_meas, tc, _) = head_on(
            0.003,
            0.00375,
            Damping::Restitution(e_req),
            50.0,
            Integrator::VelocityVerlet,
        );
        // Expect first-order errors in dt from the abrupt switch-on (a few % at t_c/dt = 50).
        assert!((e - e_req).abs() < 0.03, "e = {e} for requested {e_req}");
        assert!((tc_meas - tc).abs() / tc < 0.02, "t_c {tc_meas} vs {tc}");
    }
}

#[test]
fn undamped_collision_is_elastic() {
    let (e, tc_meas, tc, z) = head_on(
        0.003,
        0.003,
        Damping::Eta(0.0),
        50.0,
        Integrator::VelocityVerlet,
    );
    assert_eq!(z, 0.0);
    assert!((e - 1.0).abs() < 0.01, "e = {e}");
    assert!((tc_meas - tc).abs() / tc < 0.02);
}

#[test]
fn restitution_converges_with_dt() {
    // Error against the formula must shrink as t_c/dt grows (first order expected).
    let err = |s| {
        (head_on(
            0.003,
            0.00375,
            Damping::Restitution(0.5),
            s,
            Integrator::VelocityVerlet,
        )
        .0 - 0.5)
            .abs()
    };
    let (e25, e100, e400) = (err(25.0), err(100.0), err(400.0));
    assert!(e100 < e25 && e400 < e100, "{e25} {e100} {e400}");
    assert!(e400 < 0.005, "{e400}");
}

#[test]
fn momentum_is_conserved_in_an_oblique_frictional_collision() {
    let l = law(Damping::Restitution(0.5), 0.33);
    let mut w = world(
        &[
            disk(0.003, (0.0, 0.0), (1.0, 0.2)),
            disk(0.00375, (0.0075, 0.002), (-0.6, 0.0)),
        ],
        vec![],
        l,
        l,
        (0.0, 0.0),
        2e-6,
        Integrator::VelocityVerlet,
    );
    let p0 = w.particles.momentum();
    let mut touched = false;
    for _ in 0..20000 {
        w.step();
        touched |= w.contact_count() > 0;
    }
    assert!(touched, "the particles never met");
    let p1 = w.particles.momentum();
    assert!(
        (p1 - p0).norm() < 1e-12 * p0.norm().max(1e-6),
        "{p0} -> {p1}"
    );
    // Friction must have spun them up: the tangential force was active.
    assert!(w.particles.omega.iter().any(|o| o.abs() > 1.0));
}

/// A disk released on an incline of angle theta (rad) from the horizontal; returns the measured
/// acceleration along the slope (m/s^2) and the final slip ratio |v - omega r| / |v|.
fn incline(theta: Real, mu: Real) -> (Real, Real) {
    let l = law(Damping::Restitution(0.3), mu);
    let r: Real = 0.003;
    let len = 2.0;
    let (c, s) = (theta.cos(), theta.sin());
    // Wall from the top (x=0) down the slope; the disk rests on it.
    let a = Vector::new(0.0, 0.0);
    let b = Vector::new(len * c, -len * s);
    let nrm = Vector::new(s, c); // outward normal of the slope
    let m = 4.0 / 3.0 * PI * r.powi(3) * 1033.0;
    let sink = m * G * c / (2.0 * 2.8322e4); // static overlap for the wall stiffness 2 k
    let start = a + (b - a) * 0.05 + nrm * (r - sink);
    let mut w = world(
        &[disk(r, (start.x, start.y), (0.0, 0.0))],
        vec![Wall::new("slope", a, b)],
        l,
        siloflow::contact::ContactLaw {
            kn: 5.6645e4,
            ks: 4.5314e4,
            mu,
            mu_r: 0.0,
            damping: Damping::Restitution(0.3),
        },
        (0.0, -G),
        5e-6,
        Integrator::VelocityVerlet,
    );
    let tdir = (b - a).normalize();
    // Let the normal contact settle, then measure over 0.2 s.
    for _ in 0..4000 {
        w.step();
    }
    let s0 = w.particles.pos[0].dot(&tdir);
    let v0 = w.particles.vel[0].dot(&tdir);
    let t0 = w.time;
    for _ in 0..40000 {
        w.step();
    }
    let t = w.time - t0;
    let s1 = w.particles.pos[0].dot(&tdir);
    // s1 - s0 = v0 t + a t^2 / 2
    let acc = 2.0 * (s1 - s0 - v0 * t) / (t * t);
    let v = w.particles.vel[0].dot(&tdir);
    // Rolling down the slope in +tdir turns the disk clockwise (negative omega) at speed v = -omega r.
    let slip = (v + w.particles.omega[0] * r).abs() / v.abs();
    (acc, slip)
}

#[test]
fn disk_rolls_below_the_slip_angle() {
    // Sphere inertia (I = 2/5 m r^2): rolls without slip while tan(theta) <= 7/2 mu, a = 5/7 g sin.
    let mu = 0.33;
    let theta: Real = 20f64.to_radians();
    assert!(theta.tan() < 3.5 * mu);
    let (acc, slip) = incline(theta, mu);
    let expect = 5.0 / 7.0 * G * theta.sin();
    assert!(
        (acc - expect).abs() / expect < 0.01,
        "a = {acc}, expected {expect}"
    );
    assert!(slip < 0.01, "slip ratio {slip}");
}

#[test]
fn disk_slides_above_the_slip_angle() {
    // Above tan(theta) = 7/2 mu the contact slips: a = g (sin - mu cos), spinning up at 5 mu g cos / (2 r).
    let mu = 0.1;
    let theta: Real = 30f64.to_radians();
    assert!(theta.tan() > 3.5 * mu);
    let (acc, slip) = incline(theta, mu);
    let expect = G * (theta.sin() - mu * theta.cos());
    assert!(
        (acc - expect).abs() / expect < 0.01,
        "a = {acc}, expected {expect}"
    );
    assert!(slip > 0.1, "it should slip, slip ratio {slip}");
}

/// The pressed oscillator of `common::pressed` at dt = 2 us (w0 dt = 0.044).
fn pressed_oscillator(integ: Integrator, damping: Damping, steps: usize) -> Real {
    pressed(integ, damping, 2e-6, steps)
}

#[test]
fn paper_scheme_as_printed_grows_an_undamped_spring() {
    // notes/physics.md: the largest root of eq. 25-26 as printed is about 1 + w0 dt.
    let vv = pressed_oscillator(Integrator::VelocityVerlet, Damping::Eta(0.0), 2000);
    let paper = pressed_oscillator(Integrator::PaperCentralDifference, Damping::Eta(0.0), 2000);
    assert!((vv - 1.0).abs() < 0.05, "Verlet amplitude ratio {vv}");
    assert!(paper > 100.0, "paper scheme amplitude ratio {paper}");
}

#[test]
fn verlet_damps_a_damped_spring() {
    let vv = pressed_oscillator(Integrator::VelocityVerlet, Damping::Restitution(0.5), 2000);
    assert!(vv < 1e-3, "amplitude ratio {vv}");
}

#[test]
fn leapfrog_is_stable_undamped_and_grows_with_a_dashpot() {
    let undamped = pressed_oscillator(Integrator::Leapfrog, Damping::Eta(0.0), 20000);
    let damped = pressed_oscillator(Integrator::Leapfrog, Damping::Restitution(0.5), 20000);
    assert!(
        undamped < 1.1,
        "undamped leapfrog must stay bounded: {undamped}"
    );
    assert!(damped > 100.0, "damped leapfrog must blow up: {damped}");
}
