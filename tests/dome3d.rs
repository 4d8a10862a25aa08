//! The 3-D arch (dome) detector against constructed cases: a ring of five touching spheres
//! wedged in a 45-degree cone over a round hole (its centres r / sin 36 degrees from the axis,
//! closer than two radii: no bean passes its middle) is a dome, holds under gravity and is
//! found, with its five beans, its span (the ring's longest chord, 2 rho sin 72 degrees) and
//! height; a ring of seven (rho = r / sin(180/7 degrees) > 2 r: a bean falls through its
//! middle), two beans of the five and an empty outlet are not; a row of spheres from one hopper plane
//! of a slot to the other closes a slot two beans deep, and without its end bean it does not.
//! The detector confirms the dome once the flow has stopped, and reports its collapse.

extern crate siloflow3d as siloflow;

use siloflow::config::Scenario;
use siloflow::contact::{ContactLaw, Damping};
use siloflow::engine::particles::{MassModel, ParticleInit, Particles};
use siloflow::engine::World;
use siloflow::integrate::Integrator;
use siloflow::math::{Real, Vector, PI};
use siloflow::measure::arch::{find_chain, ArchChange, ArchDetector, ArchSettings, Hole, Outlet};
use siloflow::walls::{Wall, Walls};

const R: Real = 0.003;
const TOL: Real = 2e-5;

fn bean(pos: Vector) -> ParticleInit {
    ParticleInit {
        radius: R,
        pos,
        vel: Vector::zeros(),
        omega: Vector::zeros(),
        class: 0,
    }
}

/// The 45-degree cone from the hole's rim (radius `hole`, z = 0) up to radius 0.05 m.
fn cone(hole: Real) -> Wall {
    Wall::cone("hopper", Vector::zeros(), (hole, 0.0), (0.05, 0.05 - hole))
}

/// `n` touching spheres on a horizontal ring about the axis (radius R / sin(pi / n)), resting
/// on the cone whose hole has the ring's radius: their centres sqrt(2) R above the hole's plane
/// (a centre R from the cone's generator), those of `skip` left out.
fn ring(n: usize, skip: &[usize]) -> (Particles, Real) {
    let rho = R / (PI / n as Real).sin();
    let mut p = Particles::default();
    for k in (0..n).filter(|k| !skip.contains(k)) {
        let a = 2.0 * PI * k as Real / n as Real;
        let x = Vector::new(rho * a.cos(), rho * a.sin(), 2f64.sqrt() * R);
        p.push(&bean(x), 1033.0, MassModel::Sphere);
    }
    (p, rho)
}

fn round(hole: Real) -> Outlet {
    Outlet {
        centre: Vector::zeros(),
        hole: Hole::Round { radius: hole },
        walls: vec![cone(hole)],
    }
}

#[test]
fn a_ring_of_five_in_a_cone_is_a_dome_and_rings_that_leave_a_way_down_are_not() {
    let (p, rho) = ring(5, &[]);
    let c = find_chain(&p, &round(rho), TOL).expect("the ring closes the hole");
    assert_eq!(c.ids.len(), 5);
    let chord = 2.0 * rho * (0.4 * PI).sin();
    assert!((c.span_m - chord).abs() < 1e-12, "span {} m", c.span_m);
    assert!((c.height_m - 2f64.sqrt() * R).abs() < 1e-12);
    // Seven touching spheres make a ring 2.3 R wide: a bean passes through its middle.
    let (p, rho) = ring(7, &[]);
    assert!(rho > 2.0 * R);
    assert!(find_chain(&p, &round(rho), TOL).is_none());
    // Two of the five (at 0 and 72 degrees): a bean falls through 0.7 R from the axis at 216
    // degrees, 2.3 R from both.
    let (p, rho) = ring(5, &[2, 3, 4]);
    assert!(find_chain(&p, &round(rho), TOL).is_none());
    // Nothing over the hole.
    assert!(find_chain(&Particles::default(), &round(0.01), TOL).is_none());
}

#[test]
fn the_ring_holds_under_gravity_and_the_detector_confirms_it_once_the_flow_stopped() {
    let (p, rho) = ring(5, &[]);
    let law = ContactLaw {
        kn: 2.8322e4,
        ks: 2.5740e4,
        mu: 0.33,
        mu_r: 0.0,
        damping: Damping::Restitution(0.3),
    };
    let pw = ContactLaw {
        kn: 5.6645e4,
        ks: 4.5314e4,
        mu: 0.35,
        ..law
    };
    let mut walls = Walls::default();
    walls.push(cone(rho));
    let g = Vector::new(0.0, 0.0, -9.81);
    let mut w = World::new(
        p,
        walls,
        law,
        pw,
        g,
        5e-6,
        Integrator::VelocityVerlet,
        0.001,
    );
    let settings = ArchSettings {
        window_s: 0.1,
        ..ArchSettings::default()
    };
    let mut d = ArchDetector::new(round(rho), settings, 0.0);
    // Frames every 0.02 s over 0.3 s: nothing leaves, the ring comes to rest.
    let mut formed = None;
    for f in 1..=15 {
        for _ in 0..4000 {
            w.step();
        }
        if d.update(&w.particles, w.time, 0) == ArchChange::Formed {
            formed = Some(f);
        }
    }
    let p = &w.particles;
    assert!(
        p.pos.iter().all(|x| x.z > 0.0),
        "the ring held: {:?}",
        p.pos
    );
    assert!(p.vel.iter().all(|v| v.norm() < 1e-3), "at rest");
    let f = formed.expect("the dome is confirmed");
    assert!(f as Real * 0.02 >= settings.window_s, "frame {f}");
    let e = &d.events[0];
    assert_eq!((e.n_particles, e.t_formed, e.t_broken), (5, 0.0, None));
    // Take three beans away: a way down opens, the dome is reported broken.
    let mut gone = w.particles.clone();
    gone.remove[2..].fill(true);
    gone.compact();
    assert_eq!(d.update(&gone, w.time + 0.02, 0), ArchChange::Broken);
    assert!(d.events[0].t_broken.is_some());
}

#[test]
fn a_row_from_hopper_plane_to_hopper_plane_closes_a_slot_two_beans_deep() {
    // A slot 0.02 m wide, 0.012 m long (two beans) between 45-degree hopper planes through
    // its edges x = -0.01 and 0.01 m. Five beans in a row at z = 0.004 m, the outer two a
    // radius from the planes (x = 0.01 + 0.004 - sqrt(2) R), centres 4.9 mm apart.
    let (half, z) = (0.01, 0.004);
    let plane = |name: &str, sx: Real| {
        Wall::rectangle(
            name,
            Vector::new(sx * half, -0.006, 0.0),
            Vector::new(sx * 0.03, 0.0, 0.03),
            Vector::new(0.0, 0.012, 0.0),
        )
    };
    let outlet = Outlet {
        centre: Vector::zeros(),
        hole: Hole::Slot {
            half_x: half,
            half_y: 0.006,
        },
        walls: vec![plane("left_hopper", -1.0), plane("right_hopper", 1.0)],
    };
    let x_end = half + z - 2f64.sqrt() * R;
    let row = |skip: Option<usize>| {
        let mut p = Particles::default();
        for k in (0..5).filter(|&k| Some(k) != skip) {
            let x = -x_end + 2.0 * x_end * k as Real / 4.0;
            p.push(&bean(Vector::new(x, 0.0, z)), 1033.0, MassModel::Sphere);
        }
        p
    };
    for w in &outlet.walls {
        let d = w.closest(&Vector::new(x_end, 0.0, z)).dist;
        let e = w.closest(&Vector::new(-x_end, 0.0, z)).dist;
        assert!(
            (d.min(e) - R).abs() < 1e-12,
            "the end beans touch the planes"
        );
    }
    let c = find_chain(&row(None), &outlet, TOL).expect("the row closes the slot");
    assert_eq!(c.ids.len(), 5);
    assert!((c.span_m - 2.0 * x_end).abs() < 1e-12);
    // Without its left end it rests on the right plane only.
    assert!(find_chain(&row(Some(0)), &outlet, TOL).is_none());
}

#[test]
fn the_reader_turns_arch_detection_on_in_3d() {
    let src = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/silo3d_small.toml"),
    )
    .unwrap();
    let s = Scenario::from_str(&format!("{src}\n[arch]\nwindow_s = 0.5\n"), "t")
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.arch.map(|a| a.window_s), Some(0.5));
    let sc = siloflow::scene::setup(&s);
    let a = sc.arch.as_ref().expect("a detector over the round outlet");
    assert_eq!(a.outlet.hole, Hole::Round { radius: 0.015 });
}
