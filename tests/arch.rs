//! Arch detection: hand-built bridges across an outlet are found with the right chain; a chain
//! touching one side only is not an arch; a free-flowing discharge reports none; an arch that
//! collapses is reported broken.

extern crate siloflow2d as siloflow;

use siloflow::config::silo::{AngleFrom, Silo};
use siloflow::config::Scenario;
use siloflow::engine::particles::{MassModel, ParticleInit, Particles};
use siloflow::math::{Real, Vector};
use siloflow::measure::arch::{find_chain, ArchChange, ArchDetector, ArchSettings, Outlet};
use siloflow::scene;

const R: Real = 0.005;

fn silo() -> Silo {
    // Lips at x = 0.08 and 0.12; 45-degree hopper walls x + y = 0.08 and x - y = 0.12.
    Silo {
        width: 0.2,
        height: 0.5,
        hopper_angle_deg: 45.0,
        angle_from: AngleFrom::Horizontal,
        outlet_width: 0.04,
    }
}

fn outlet() -> Outlet {
    let w = silo().walls();
    Outlet {
        left: Vector::new(0.08, 0.0),
        right: Vector::new(0.12, 0.0),
        left_wall: w[1].clone(),
        right_wall: w[2].clone(),
    }
}

/// Five disks of radius 5 mm in a row at y = sqrt(2) R, the outer two touching the hopper
/// walls: a flat bridge over the 0.04 m outlet. Extra disks above it, not part of the chain.
fn bridge(skip: Option<usize>) -> Particles {
    let mut p = Particles::default();
    let y = 2f64.sqrt() * R;
    for i in 0..5 {
        if Some(i) == skip {
            continue;
        }
        p.push(
            &ParticleInit {
                radius: R,
                pos: Vector::new(0.08 + 0.009999 * i as Real, y),
                vel: Vector::zeros(),
                omega: 0.0,
                class: 0,
            },
            1033.0,
            MassModel::Sphere,
        );
    }
    // Two resting on top (higher than the bridge).
    for x in [0.095, 0.105] {
        p.push(
            &ParticleInit {
                radius: R,
                pos: Vector::new(x, y + 0.0087),
                vel: Vector::zeros(),
                omega: 0.0,
                class: 0,
            },
            1033.0,
            MassModel::Sphere,
        );
    }
    p
}

#[test]
fn hand_built_bridge_is_found_with_its_chain() {
    let p = bridge(None);
    let c = find_chain(&p, &outlet(), 2e-5).expect("the bridge spans the outlet");
    assert_eq!(
        c.ids,
        vec![0, 1, 2, 3, 4],
        "chain from left to right, not through the top ones"
    );
    assert!((c.span_m - 0.04).abs() < 1e-4, "span {}", c.span_m);
    assert!((c.height_m - 2f64.sqrt() * R).abs() < 1e-9);
}

#[test]
fn a_chain_touching_one_side_only_is_not_an_arch() {
    // Without the rightmost disk the chain rests on the left wall only.
    let p = bridge(Some(4));
    assert!(find_chain(&p, &outlet(), 2e-5).is_none());
    // A gap in the middle: two half-chains, each on one wall.
    let p = bridge(Some(2));
    assert!(find_chain(&p, &outlet(), 2e-5).is_none());
}

#[test]
fn detector_confirms_only_after_the_flow_stopped_and_reports_the_collapse() {
    let settings = ArchSettings {
        window_s: 1.0,
        ..ArchSettings::default()
    };
    let mut d = ArchDetector::new(outlet(), settings, 0.0);
    let p = bridge(None);
    // A particle left at t = 2.0: the flow has not been stopped long enough at 2.5.
    assert_eq!(d.update(&p, 2.0, 10), ArchChange::None);
    assert_eq!(d.update(&p, 2.5, 10), ArchChange::None);
    assert_eq!(d.update(&p, 3.1, 10), ArchChange::Formed);
    let e = &d.events[0];
    assert_eq!((e.t_formed, e.t_detected, e.n_particles), (2.0, 3.1, 5));
    assert_eq!(d.update(&p, 3.5, 10), ArchChange::None, "it holds");
    // The middle disk goes: the arch collapses.
    let broken = bridge(Some(2));
    assert_eq!(d.update(&broken, 4.0, 10), ArchChange::Broken);
    assert_eq!(d.events[0].t_broken, Some(4.0));
    // Particles moving near the outlet are not an arch even when none left.
    let mut moving = bridge(None);
    moving
        .vel
        .iter_mut()
        .for_each(|v| *v = Vector::new(0.0, -0.2));
    let mut d2 = ArchDetector::new(outlet(), settings, 0.0);
    assert_eq!(d2.update(&moving, 5.0, 0), ArchChange::None);
}

#[test]
fn free_flowing_discharge_reports_no_arch() {
    // D/d = 10: a 2-D hopper this wide does not clog.
    let src = r#"
[time]
dt_s = 5.2711e-6
duration_s = 0.4
[silo]
width_m = 0.2
height_m = 0.4
hopper_angle_deg = 45
outlet_width_m = 0.06
[particles]
density_kg_m3 = 1033
classes = [{ diameter_m = 0.006, count = 250 }]
[particles.fill]
method = "lattice"
settle_s = 0.1
settle_damping = { restitution = 0.1 }
[arch]
window_s = 0.05
[materials.particle_particle]
damping = { restitution = 0.5 }
[materials.particle_wall]
damping = { restitution = 0.5 }
"#;
    let scn = Scenario::from_str(src, "flow").unwrap();
    let mut sc = scene::setup(&scn);
    let frame_every = (1.0 / (100.0 * scn.dt)) as u64;
    let mut frames = 0;
    while sc.world.time < 0.4 {
        sc.step();
        if sc.world.time >= 0.0 && sc.world.steps.is_multiple_of(frame_every) {
            let (t, n) = (sc.world.time, sc.log.discharged);
            let a = sc.arch.as_mut().unwrap();
            assert_eq!(
                a.update(&sc.world.particles, t, n),
                ArchChange::None,
                "no arch at t = {t}"
            );
            frames += 1;
        }
    }
    assert!(
        frames > 30 && sc.log.discharged > 50,
        "it flowed: {} out",
        sc.log.discharged
    );
    assert!(sc.arch.unwrap().events.is_empty());
}
