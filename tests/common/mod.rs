//! Helpers shared by the physics tests: small worlds built through the public API.
#![allow(dead_code)]

use siloflow::contact::{ContactLaw, Damping};
use siloflow::engine::particles::{MassModel, ParticleInit, Particles};
use siloflow::engine::World;
use siloflow::integrate::Integrator;
use siloflow::math::{Real, Vector};
use siloflow::walls::{Wall, Walls};

/// Table 1's particle-particle column with a chosen damping.
pub fn law(damping: Damping, mu: Real) -> ContactLaw {
    ContactLaw {
        kn: 2.8322e4,
        ks: 2.5740e4,
        mu,
        mu_r: 0.0,
        damping,
    }
}

/// A particle of radius `r` at `pos` with velocity `vel`.
pub fn disk(r: Real, pos: (Real, Real), vel: (Real, Real)) -> ParticleInit {
    ParticleInit {
        radius: r,
        pos: Vector::new(pos.0, pos.1),
        vel: Vector::new(vel.0, vel.1),
        omega: 0.0,
        class: 0,
    }
}

/// A world with these particles and walls, density 1033 kg/m^3, sphere masses.
pub fn world(
    inits: &[ParticleInit],
    walls: Vec<Wall>,
    pp: ContactLaw,
    pw: ContactLaw,
    gravity: (Real, Real),
    dt: Real,
    integ: Integrator,
) -> World {
    let mut p = Particles::default();
    for i in inits {
        p.push(i, 1033.0, MassModel::Sphere);
    }
    let mut w = Walls::default();
    for wall in walls {
        w.push(wall);
    }
    World::new(
        p,
        w,
        pp,
        pw,
        Vector::new(gravity.0, gravity.1),
        dt,
        integ,
        0.001,
    )
}

/// A frictionless 6 mm particle pressed onto a floor by a strong gravity (3000 m/s^2, so it
/// never leaves the contact), started 5 um off its equilibrium (less than the 12 um static
/// overlap). Returns the oscillation amplitude over the last 200 steps divided by the initial
/// one; infinite if it blew up.
pub fn pressed(
    integ: Integrator,
    damping: siloflow::contact::Damping,
    dt: Real,
    steps: usize,
) -> Real {
    let l = ContactLaw {
        kn: 2.8322e4,
        ks: 0.0,
        mu: 0.0,
        mu_r: 0.0,
        damping,
    };
    let r: Real = 0.003;
    let m = 4.0 / 3.0 * std::f64::consts::PI * r.powi(3) * 1033.0;
    let g = 3000.0;
    let y_eq = r - m * g / l.kn;
    let mut w = world(
        &[disk(r, (0.0, y_eq - 5e-6), (0.0, 0.0))],
        vec![Wall::new(
            "floor",
            Vector::new(-1.0, 0.0),
            Vector::new(1.0, 0.0),
        )],
        l,
        l,
        (0.0, -g),
        dt,
        integ,
    );
    let mut amp: Real = 0.0;
    for s in 0..steps {
        w.step();
        let y = w.particles.pos[0].y;
        if !y.is_finite() || (y - y_eq).abs() > 1.0 {
            return Real::INFINITY;
        }
        if s + 200 >= steps {
            amp = amp.max((y - y_eq).abs());
        }
    }
    amp / 5e-6
}
