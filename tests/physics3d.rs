//! The 3-D engine (spheres, a 3-vector spin, the tangential spring as a vector, rectangle walls)
//! against analytic results: a head-on pair's restitution and contact time, momentum in an
//! oblique frictional collision, a sphere rolling at 5/7 g sin(theta) below tan(theta) = 7/2 mu
//! and slipping above it, a bounce on a plane, and the same run on 1 and 2 threads.

extern crate siloflow3d as siloflow;

use siloflow::contact::damping::contact_time;
use siloflow::contact::{ContactLaw, Damping};
use siloflow::engine::particles::{MassModel, ParticleInit, Particles};
use siloflow::engine::World;
use siloflow::integrate::Integrator;
use siloflow::math::{Real, Vector, DIM, PI};
use siloflow::walls::{Wall, Walls};

mod slope3d;

const G: Real = 9.81;
const RHO: Real = 1033.0;

/// Table 1's particle-particle stiffnesses (N/m) with a chosen damping and friction.
fn law(damping: Damping, mu: Real) -> ContactLaw {
    ContactLaw {
        kn: 2.8322e4,
        ks: 2.5740e4,
        mu,
        mu_r: 0.0,
        damping,
    }
}

fn sphere(r: Real, pos: Vector, vel: Vector) -> ParticleInit {
    ParticleInit {
        radius: r,
        pos,
        vel,
        omega: Vector::zeros(),
        class: 0,
    }
}

fn world(
    inits: &[ParticleInit],
    walls: Vec<Wall>,
    pp: ContactLaw,
    pw: ContactLaw,
    gravity: Vector,
    dt: Real,
) -> World {
    let mut p = Particles::default();
    for i in inits {
        p.push(i, RHO, MassModel::Sphere);
    }
    let mut w = Walls::default();
    for wall in walls {
        w.push(wall);
    }
    w.update_shared();
    World::new(p, w, pp, pw, gravity, dt, Integrator::VelocityVerlet, 0.001)
}

fn mass(r: Real) -> Real {
    4.0 / 3.0 * PI * r.powi(3) * RHO
}

#[test]
fn the_engine_is_three_dimensional() {
    assert_eq!(DIM, 3);
}

#[test]
fn head_on_pair_restitution_and_contact_time() {
    // Along a diagonal, so all three components take part.
    let dir = Vector::new(1.0, 2.0, -2.0).normalize();
    let (r1, r2) = (0.003, 0.00375);
    for &e_req in &[0.3, 0.5, 0.9] {
        let l = law(Damping::Restitution(e_req), 0.0);
        let me = mass(r1) * mass(r2) / (mass(r1) + mass(r2));
        let tc = contact_time(l.kn, l.eta(me), me);
        let dt = tc / 50.0;
        let v0 = 0.5;
        let mut w = world(
            &[
                sphere(r1, Vector::zeros(), dir * v0),
                sphere(r2, dir * (r1 + r2 + 1e-9), -dir * v0),
            ],
            vec![],
            l,
            l,
            Vector::zeros(),
            dt,
        );
        let gap = |w: &World| (w.particles.pos[1] - w.particles.pos[0]).norm() - (r1 + r2);
        let (mut t_start, mut t_end) = (None, None);
        let mut g_prev = gap(&w);
        for _ in 0..500 {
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
        let e = (p.vel[1] - p.vel[0]).dot(&dir) / (2.0 * v0);
        let tc_meas = t_end.expect("the pair must separate") - t_start.unwrap();
        // First-order errors in dt from the abrupt switch-on: a few % at t_c/dt = 50.
        assert!((e - e_req).abs() < 0.03, "e = {e} for requested {e_req}");
        assert!((tc_meas - tc).abs() / tc < 0.02, "t_c {tc_meas} vs {tc}");
        // Head-on: no sideways velocity, no spin.
        let side = (p.vel[0] - dir * p.vel[0].dot(&dir)).norm();
        assert!(side < 1e-12, "sideways {side}");
        assert!(p.omega[0].norm() < 1e-9);
    }
}

#[test]
fn oblique_frictional_collision_conserves_momentum_and_spins_about_the_right_axis() {
    let l = law(Damping::Restitution(0.5), 0.33);
    let start = || {
        world(
            &[
                sphere(0.003, Vector::zeros(), Vector::new(1.0, 0.0, 0.0)),
                sphere(
                    0.00375,
                    Vector::new(0.0075, 0.002, 0.0),
                    Vector::new(-0.6, 0.0, 0.0),
                ),
            ],
            vec![],
            l,
            l,
            Vector::zeros(),
            2e-6,
        )
    };
    let mut w = start();
    let p0 = w.particles.momentum();
    let mut touched = false;
    for _ in 0..20000 {
        w.step();
        touched |= w.contact_count() > 0;
    }
    assert!(touched, "the spheres never met");
    let p1 = w.particles.momentum();
    assert!((p1 - p0).norm() < 1e-12 * p0.norm(), "{p0} -> {p1}");
    // The contact lies in the x-y plane and slides along x: the torques r x F point along z
    // only, and both spheres turn the same way (their contact points move oppositely).
    let (o0, o1) = (w.particles.omega[0], w.particles.omega[1]);
    assert!(o0.z.abs() > 1.0 && o1.z.abs() > 1.0, "{o0} {o1}");
    assert!(o0.x.abs() + o0.y.abs() < 1e-9 * o0.z.abs(), "{o0}");
    assert!(o0.z * o1.z > 0.0, "{o0} {o1}");
    // Angular momentum about the origin: sum m x × v + I w. The torque arms are the radii (as
    // in LAMMPS gran/hooke/history), not the distances to the overlap's middle, so a contact
    // adds overlap n × F_t: the change stays under the peak overlap / (r1 + r2), about 1 %.
    let ang = |w: &World| {
        let p = &w.particles;
        (0..2)
            .map(|i| {
                let m = mass(p.radius[i]);
                p.pos[i].cross(&(p.vel[i] * m)) + p.omega[i] * (0.4 * m * p.radius[i].powi(2))
            })
            .fold(Vector::zeros(), |a, b| a + b)
    };
    let w0 = start();
    let (l0, l1) = (ang(&w0), ang(&w));
    assert!((l1 - l0).norm() < 0.01 * l0.norm(), "{l0} -> {l1}");
}

/// A sphere released on a rectangle inclined by theta about the y axis; returns the
/// acceleration along the slope (m/s^2) and the slip ratio |v - (w x r_c)| / |v| at the end.
fn incline(theta: Real, mu: Real) -> (Real, Real) {
    let r: Real = 0.003;
    let (c, s) = (theta.cos(), theta.sin());
    let down = Vector::new(c, 0.0, -s);
    let nrm = Vector::new(s, 0.0, c);
    let slope = Wall::rectangle(
        "slope",
        Vector::new(0.0, -0.1, 0.0),
        down * 2.0,
        Vector::new(0.0, 0.2, 0.0),
    );
    let pw = ContactLaw {
        kn: 5.6645e4,
        ks: 4.5314e4,
        mu,
        mu_r: 0.0,
        damping: Damping::Restitution(0.3),
    };
    let sink = mass(r) * G * c / pw.kn;
    let start = down * 0.1 + nrm * (r - sink);
    let mut w = world(
        &[sphere(r, start, Vector::zeros())],
        vec![slope],
        law(Damping::Restitution(0.3), mu),
        pw,
        Vector::new(0.0, 0.0, -G),
        5e-6,
    );
    let (_, acc, slip) = slope3d::roll(&mut w, theta, r);
    let y = w.particles.pos[0].y;
    assert!(y.abs() < 1e-9, "it left its plane: y = {y}");
    (acc, slip)
}

#[test]
fn sphere_rolls_at_five_sevenths_g_sin_theta_below_the_slip_angle() {
    let (mu, theta) = (0.33, 20f64.to_radians());
    assert!(theta.tan() < 3.5 * mu);
    let (acc, slip) = incline(theta, mu);
    slope3d::assert_rolls_or_slides(theta, mu, acc, slip);
}

#[test]
fn sphere_slides_above_the_slip_angle() {
    let (mu, theta) = (0.1, 30f64.to_radians());
    assert!(theta.tan() > 3.5 * mu);
    let (acc, slip) = incline(theta, mu);
    slope3d::assert_rolls_or_slides(theta, mu, acc, slip);
}

#[test]
fn bounce_on_a_plane_loses_e_squared_of_its_height() {
    let e = 0.5;
    let r = 0.00375;
    let floor = Wall::rectangle(
        "floor",
        Vector::new(-0.05, -0.05, 0.0),
        Vector::new(0.1, 0.0, 0.0),
        Vector::new(0.0, 0.1, 0.0),
    );
    let l = law(Damping::Restitution(e), 0.3);
    let h0 = 0.1;
    let mut w = world(
        &[sphere(r, Vector::new(0.01, -0.02, r + h0), Vector::zeros())],
        vec![floor],
        l,
        ContactLaw { kn: 5.6645e4, ..l },
        Vector::new(0.0, 0.0, -G),
        2e-6,
    );
    // The first apex after the first rebound: (h - r) / h0 = e^2.
    let (mut up, mut apex) = (false, None);
    for _ in 0..200_000 {
        w.step();
        let vz = w.particles.vel[0].z;
        if vz > 0.0 {
            up = true;
        } else if up {
            apex = Some(w.particles.pos[0].z - r);
            break;
        }
    }
    let ratio = apex.expect("it must rebound") / h0;
    assert!(
        (ratio - e * e).abs() / (e * e) < 0.02,
        "rebound ratio {ratio}, expected {}",
        e * e
    );
    let p = &w.particles;
    assert!((p.pos[0].x - 0.01).abs() < 1e-12 && (p.pos[0].y + 0.02).abs() < 1e-12);
}

#[test]
fn one_and_two_threads_give_the_same_bits() {
    // A small random-ish heap falling into a box of five rectangles.
    let run = |threads: usize| {
        let l = law(Damping::Restitution(0.5), 0.4);
        let mut inits = Vec::new();
        for i in 0..2000u32 {
            let (a, b, c) = (i % 12, (i / 12) % 12, i / 144);
            let jitter = ((i * 2654435761u32) % 1000) as Real * 1e-6;
            inits.push(sphere(
                0.003 + 0.00075 * (i % 2) as Real,
                Vector::new(
                    -0.05 + 0.0085 * a as Real + jitter,
                    -0.05 + 0.0085 * b as Real,
                    0.005 + 0.0085 * c as Real,
                ),
                Vector::new(0.0, 0.0, -0.5),
            ));
        }
        let side =
            |name: &str, corner: Vector, a: Vector, b: Vector| Wall::rectangle(name, corner, a, b);
        let walls = vec![
            side(
                "floor",
                Vector::new(-0.06, -0.06, 0.0),
                Vector::new(0.12, 0.0, 0.0),
                Vector::new(0.0, 0.12, 0.0),
            ),
            side(
                "left",
                Vector::new(-0.06, -0.06, 0.0),
                Vector::new(0.0, 0.12, 0.0),
                Vector::new(0.0, 0.0, 0.3),
            ),
            side(
                "right",
                Vector::new(0.06, -0.06, 0.0),
                Vector::new(0.0, 0.12, 0.0),
                Vector::new(0.0, 0.0, 0.3),
            ),
            side(
                "front",
                Vector::new(-0.06, -0.06, 0.0),
                Vector::new(0.12, 0.0, 0.0),
                Vector::new(0.0, 0.0, 0.3),
            ),
            side(
                "back",
                Vector::new(-0.06, 0.06, 0.0),
                Vector::new(0.12, 0.0, 0.0),
                Vector::new(0.0, 0.0, 0.3),
            ),
        ];
        let mut w = world(
            &inits,
            walls,
            l,
            ContactLaw { kn: 5.6645e4, ..l },
            Vector::new(0.0, 0.0, -G),
            5e-6,
        );
        w.set_threads(threads);
        for _ in 0..20000 {
            w.step();
        }
        assert!(
            w.contact_count() > 1000,
            "too few contacts: {}",
            w.contact_count()
        );
        let p = &w.particles;
        (p.pos.clone(), p.vel.clone(), p.omega.clone())
    };
    let (a, b) = (run(1), run(2));
    assert!(a == b, "1 and 2 threads differ");
}
