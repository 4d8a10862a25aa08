//! Helpers shared by the physics tests: small worlds built through the public API.
#![allow(dead_code)]

use siloflow::contact::{ContactLaw, Damping};
use siloflow::integrator::Integrator;
use siloflow::math::{Real, Vector};
use siloflow::particles::{MassModel, ParticleInit, Particles};
use siloflow::walls::{Wall, Walls};
use siloflow::world::World;

/// Table 1's particle-particle column with a chosen damping.
pub fn law(damping: Damping, mu: Real) -> ContactLaw {
    ContactLaw {
        kn: 2.8322e4,
        ks: 2.5740e4,
        mu,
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
