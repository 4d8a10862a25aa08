//! Named materials (`[materials] name`, config::materials): each gives what its source says,
//! measured where it is a measurement (soybean: a restitution of 0.6 in a head-on collision and
//! in a bounce on a wall, Boac et al. 2010), and every key of the contact sections overrides
//! one value.

extern crate siloflow2d as siloflow;

mod common;
use common::*;
use siloflow::config::Scenario;
use siloflow::contact::damping::{contact_time, damping_ratio, restitution_from_zeta};
use siloflow::contact::{ContactLaw, Damping};
use siloflow::integrate::Integrator;
use siloflow::math::{Real, Vector, PI};
use siloflow::walls::Wall;

/// A scene of one bean with `materials` as its materials sections.
fn read(materials: &str) -> Scenario {
    let src = format!(
        "[time]\ndt_s = 5e-6\nduration_s = 0.1\n{materials}\n[[bodies]]\ndiameter_m = 0.0075\nposition_m = [0.0, 0.1]\n"
    );
    Scenario::from_str(&src, "t").unwrap_or_else(|e| panic!("{e}"))
}

fn mass(r: Real) -> Real {
    4.0 / 3.0 * PI * r.powi(3) * 1033.0
}

/// The restitution measured in a head-on collision of beans of radii `r1`, `r2` (m) with the
/// particle-particle law `l`, at 50 steps per contact time.
fn head_on(l: ContactLaw, r1: Real, r2: Real) -> Real {
    let me = mass(r1) * mass(r2) / (mass(r1) + mass(r2));
    let dt = contact_time(l.kn, l.eta(me), me) / 50.0;
    let v0 = 0.5;
    let mut w = world(
        &[
            disk(r1, (0.0, 0.0), (v0, 0.0)),
            disk(r2, (r1 + r2 + 1e-9, 0.0), (-v0, 0.0)),
        ],
        vec![],
        l,
        l,
        (0.0, 0.0),
        dt,
        Integrator::VelocityVerlet,
    );
    for _ in 0..500 {
        w.step();
    }
    let p = &w.particles;
    assert!((p.pos[1] - p.pos[0]).norm() > r1 + r2, "still in contact");
    (p.vel[1] - p.vel[0]).x / (2.0 * v0)
}

/// The restitution measured when a bean of radius `r` (m) hits a floor at 0.5 m/s with the
/// particle-wall law `l`, without gravity, at 50 steps per contact time.
fn on_a_wall(l: ContactLaw, r: Real) -> Real {
    let dt = contact_time(l.kn, l.eta(mass(r)), mass(r)) / 50.0;
    let mut w = world(
        &[disk(r, (0.0, r + 1e-9), (0.0, -0.5))],
        vec![Wall::new(
            "floor",
            Vector::new(-0.1, 0.0),
            Vector::new(0.1, 0.0),
        )],
        l,
        l,
        (0.0, 0.0),
        dt,
        Integrator::VelocityVerlet,
    );
    for _ in 0..500 {
        w.step();
    }
    assert!(w.particles.pos[0].y > r, "still in contact");
    w.particles.vel[0].y / 0.5
}

#[test]
fn soybean_is_boac_et_als_single_sphere_bean() {
    let s = read("[materials]\nname = \"soybean\"");
    assert_eq!(s.material, "soybean");
    // Boac et al. 2010: static friction 0.45 between beans and 0.30 on steel, rolling friction
    // 0.05, restitution 0.6; the paper's Table 1 stiffnesses.
    assert_eq!((s.pp.mu, s.pw.mu), (0.45, 0.30));
    assert_eq!((s.pp.mu_r, s.pw.mu_r), (0.05, 0.05));
    assert_eq!((s.pp.kn, s.pp.ks), (2.8322e4, 2.5740e4));
    assert_eq!((s.pw.kn, s.pw.ks), (5.6645e4, 4.5314e4));
    // The restitution as measured, not only as set: a head-on pair of 6 and 7.5 mm beans, and
    // a bean on a steel wall.
    for (r1, r2) in [(0.003, 0.003), (0.003, 0.00375)] {
        let e = head_on(s.pp, r1, r2);
        assert!((e - 0.6).abs() < 0.03 * 0.6, "pair {r1} / {r2} m: e = {e}");
    }
    let e = on_a_wall(s.pw, 0.00375);
    assert!((e - 0.6).abs() < 0.03 * 0.6, "wall: e = {e}");
}

#[test]
fn paper_table1_is_the_laws_of_the_papers_scenes() {
    // The keys the paper's scene files give (Table 1's defaults with the gamma reading).
    let explicit = read(
        "[materials.particle_particle]\ndamping = { gamma_per_s = 130.48 }\n\
         [materials.particle_wall]\ndamping = { gamma_per_s = 139.62 }",
    );
    let named = read("[materials]\nname = \"paper_table1\"");
    assert_eq!(named.pp, explicit.pp);
    assert_eq!(named.pw, explicit.pw);
    assert_eq!((named.pp.mu, named.pw.mu), (0.33, 0.35));
    assert_eq!((named.pp.mu_r, named.pw.mu_r), (0.0, 0.0));
    assert_eq!(named.pp.damping, Damping::Gamma(130.48));
    assert_eq!(named.pw.damping, Damping::Gamma(139.62));
    // Its restitution is the gamma reading's, e = 0.991 for a 6 mm pair (notes/physics.md).
    let (r, m) = (0.003, mass(0.003));
    let expect = restitution_from_zeta(damping_ratio(named.pp.kn, named.pp.eta(m / 2.0), m / 2.0));
    assert!((expect - 0.991).abs() < 5e-4, "{expect}");
    let e = head_on(named.pp, r, r);
    assert!(
        (e - expect).abs() < 0.03 * expect,
        "e = {e}, expected {expect}"
    );
}

#[test]
fn each_key_overrides_one_value_of_a_named_material() {
    let s = read(
        "[materials]\nname = \"soybean\"\n[materials.particle_wall]\nmu = 0.2\n\
         damping = { restitution = 0.4 }\n[materials.particle_particle]\nrolling_friction = 0.1",
    );
    let soy = read("[materials]\nname = \"soybean\"");
    assert_eq!(s.pw.mu, 0.2);
    assert_eq!(s.pw.damping, Damping::Restitution(0.4));
    assert_eq!(
        ContactLaw {
            mu: soy.pw.mu,
            damping: soy.pw.damping,
            ..s.pw
        },
        soy.pw
    );
    assert_eq!(s.pp.mu_r, 0.1);
    assert_eq!(
        ContactLaw {
            mu_r: soy.pp.mu_r,
            ..s.pp
        },
        soy.pp
    );
    // Without a name: Table 1's stiffnesses and friction, no rolling friction, and the damping
    // the file gives.
    let plain = read(
        "[materials.particle_particle]\ndamping = { restitution = 0.5 }\n\
         [materials.particle_wall]\ndamping = { restitution = 0.5 }",
    );
    assert_eq!(plain.material, "");
    assert_eq!(
        (plain.pp.mu, plain.pp.mu_r, plain.pw.kn),
        (0.33, 0.0, 5.6645e4)
    );
}
