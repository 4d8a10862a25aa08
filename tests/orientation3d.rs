//! The 3-D orientation, a unit quaternion integrated from the spin: a free sphere spun at a
//! constant omega (no gravity, no contact) turns by |omega| t about omega / |omega| in every
//! integrator (the exact rotation, Allen & Tildesley sec. 3.3.1), one turn agrees with the
//! exponential map for small and large angles (series and trigonometric branches), and a run
//! of colliding, spinning spheres saved through JSON continues bitwise, orientations included.

extern crate siloflow3d as siloflow;

use siloflow::contact::{ContactLaw, Damping};
use siloflow::engine::particles::{MassModel, ParticleInit, Particles};
use siloflow::engine::state::WorldState;
use siloflow::engine::World;
use siloflow::integrate::Integrator;
use siloflow::math::{Real, Rotation, Vector};
use siloflow::walls::{Wall, Walls};

const RHO: Real = 1033.0;

fn law() -> ContactLaw {
    ContactLaw {
        kn: 2.8322e4,
        ks: 2.5740e4,
        mu: 0.33,
        mu_r: 0.0,
        damping: Damping::Restitution(0.5),
    }
}

fn world(inits: &[ParticleInit], walls: Vec<Wall>, g: Vector, integ: Integrator) -> World {
    let mut p = Particles::default();
    for i in inits {
        p.push(i, RHO, MassModel::Sphere);
    }
    let mut w = Walls::default();
    for wall in walls {
        w.push(wall);
    }
    w.update_shared();
    World::new(p, w, law(), law(), g, 5.2711e-6, integ, 0.001)
}

#[test]
fn a_free_sphere_turns_by_omega_t_about_its_spin_axis_in_every_integrator() {
    let omega = Vector::new(3.0, -7.0, 11.0); // rad/s, |omega| = 13.38 rad/s
    let n = 20_000;
    for integ in Integrator::ALL {
        let spun = ParticleInit {
            radius: 0.003,
            pos: Vector::new(0.0, 0.0, 0.1),
            vel: Vector::zeros(),
            omega,
            class: 0,
        };
        let mut w = world(&[spun], Vec::new(), Vector::zeros(), integ);
        for _ in 0..n {
            w.step();
        }
        let t = n as Real * w.dt;
        let q = w.particles.rot[0];
        let exact = Rotation::from_scaled_axis(omega * t);
        // The angle t |omega| is about 1.41 rad; each step's rotation is exact, so what is
        // left is rounding (a few 1e-16 per step).
        assert!(
            q.angle_to(&exact) < 1e-10,
            "{}: {} rad off after {} rad",
            integ.name(),
            q.angle_to(&exact),
            omega.norm() * t
        );
        assert!(
            (q.quaternion().norm() - 1.0).abs() < 1e-14,
            "a unit quaternion"
        );
        // A body-fixed vector along x is carried round the spin axis (Rodrigues' formula).
        let (k, th, v) = (omega.normalize(), omega.norm() * t, Vector::x());
        let rodrigues = v * th.cos() + k.cross(&v) * th.sin() + k * k.dot(&v) * (1.0 - th.cos());
        assert!((q * v - rodrigues).norm() < 1e-10, "{}", integ.name());
        assert_eq!(w.particles.omega[0], omega, "no torque, the spin is kept");
    }
}

#[test]
fn colliding_spheres_resume_bitwise_with_their_orientations() {
    // Spheres dropped in a row onto a frictional floor, off-centre on each other: they spin.
    let inits: Vec<ParticleInit> = (0..40)
        .map(|i| ParticleInit {
            radius: 0.003 + 0.00075 * (i % 2) as Real,
            pos: Vector::new(
                0.004 * (i % 5) as Real + 0.001 * (i / 5) as Real,
                0.0015 * (i % 3) as Real,
                0.004 + 0.0085 * (i / 5) as Real,
            ),
            vel: Vector::new(0.1, 0.0, -0.3),
            omega: Vector::zeros(),
            class: 0,
        })
        .collect();
    let floor = Wall::rectangle(
        "floor",
        Vector::new(-0.05, -0.05, 0.0),
        Vector::new(0.1, 0.0, 0.0),
        Vector::new(0.0, 0.1, 0.0),
    );
    let g = Vector::new(0.0, 0.0, -9.81);
    let make = || world(&inits, vec![floor.clone()], g, Integrator::VelocityVerlet);
    let mut a = make();
    for _ in 0..20_000 {
        a.step();
    }
    let text = serde_json::to_string(&a.export()).unwrap();
    for _ in 0..10_000 {
        a.step();
    }
    let mut b = make();
    let saved: WorldState = serde_json::from_str(&text).unwrap();
    b.import(saved).unwrap();
    for _ in 0..10_000 {
        b.step();
    }
    let (pa, pb) = (&a.particles, &b.particles);
    let turned = pa.rot.iter().filter(|q| q.angle() > 0.1).count();
    assert!(
        turned > 10,
        "the run must turn the spheres ({turned} turned)"
    );
    assert_eq!(pa.id, pb.id);
    for i in 0..pa.len() {
        assert_eq!(pa.pos[i], pb.pos[i], "slot {i}");
        assert_eq!(pa.omega[i], pb.omega[i], "slot {i}");
        assert_eq!(pa.rot[i], pb.rot[i], "slot {i}");
    }
}

#[test]
fn one_turn_is_the_exponential_map_for_small_and_large_angles() {
    let q0 = Rotation::from_scaled_axis(Vector::new(0.3, -1.1, 0.7));
    for theta in [1e-9, 1e-5, 3e-3, 9.9e-3, 1.01e-2, 0.2, 2.5] {
        let w = Vector::new(1.0, 2.0, -2.0) / 3.0 * theta / 1e-3;
        let q = siloflow::math::rotate_by(&q0, w, 1e-3);
        let exact = Rotation::from_scaled_axis(w * 1e-3) * q0;
        assert!(
            q.angle_to(&exact) < 1e-15,
            "{theta} rad: {}",
            q.angle_to(&exact)
        );
        assert!((q.quaternion().norm() - 1.0).abs() < 1e-15, "{theta} rad");
    }
}

#[test]
fn the_spin_mark_turns_with_the_bean() {
    // The slice view's mark, the body x axis, of a sphere spun about +y at 20 rad/s: after t
    // it points along (cos 20 t, 0, -sin 20 t) (a right-handed turn about y takes x to -z).
    let spun = ParticleInit {
        radius: 0.003,
        pos: Vector::new(0.0, 0.0, 0.1),
        vel: Vector::zeros(),
        omega: Vector::new(0.0, 20.0, 0.0),
        class: 0,
    };
    let mut w = world(
        &[spun],
        Vec::new(),
        Vector::zeros(),
        Integrator::VelocityVerlet,
    );
    for _ in 0..10_000 {
        w.step();
    }
    let a = 20.0 * w.time;
    let axis = siloflow::math::body_axis(&w.particles.rot[0]);
    let expect = Vector::new(a.cos(), 0.0, -a.sin());
    assert!(
        a > 1.0 && (axis - expect).norm() < 1e-9,
        "{axis} vs {expect}"
    );
}
