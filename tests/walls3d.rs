//! The round walls of the 3-D engine (cylinder, cone, disc) in use, against analytic values:
//! a sphere dropped on the inside of a hopper cone rolls down into the closed outlet and the
//! walls then carry its weight; a pile settled in a cylinder on a disc floor weighs on the walls
//! exactly its weight (with whatever share the cylinder carries by friction), which its
//! floor's ring pressures times their areas hold; a bean running
//! round the inside of a cylinder is held on its circle by m v^2 / rho (the wall's normal force
//! alone when sliding), rolls there with the spin that rolling on two walls needs, and never
//! goes through; and the wall masks find a bean deep inside a cylinder far from it.

extern crate siloflow3d as siloflow;

use siloflow::contact::{ContactLaw, Damping};
use siloflow::engine::particles::{MassModel, ParticleInit, Particles};
use siloflow::engine::World;
use siloflow::integrate::Integrator;
use siloflow::math::{Real, Vector, PI};
use siloflow::measure::pressure::WallPressure;
use siloflow::walls::forces::WallForce;
use siloflow::walls::{Wall, Walls};

mod pile3d;

const G: Real = 9.81;
const RHO: Real = 1033.0;

/// Table 1's stiffnesses (N/m) and friction of the particle-particle (or, `wall`, the
/// particle-wall) column, with a chosen damping.
fn law(wall: bool, damping: Damping) -> ContactLaw {
    if wall {
        ContactLaw {
            kn: 5.6645e4,
            ks: 4.5314e4,
            mu: 0.35,
            mu_r: 0.0,
            damping,
        }
    } else {
        ContactLaw {
            kn: 2.8322e4,
            ks: 2.5740e4,
            mu: 0.33,
            mu_r: 0.0,
            damping,
        }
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

fn world(inits: &[ParticleInit], walls: Vec<Wall>, damping: Damping, dt: Real) -> World {
    let mut p = Particles::default();
    for i in inits {
        p.push(i, RHO, MassModel::Sphere);
    }
    let mut w = Walls::default();
    for wall in walls {
        w.push(wall);
    }
    let mut w = World::new(
        p,
        w,
        law(false, damping),
        law(true, damping),
        Vector::new(0.0, 0.0, -G),
        dt,
        Integrator::VelocityVerlet,
        0.001,
    );
    w.record_wall_forces = true;
    w
}

/// The force of the beans on each wall in the last step (N), by wall index.
fn wall_forces(w: &World) -> Vec<Vector> {
    let mut f = vec![Vector::zeros(); w.walls.len()];
    for r in w.wall_force_records().flat_map(WallForce::live) {
        f[r.wall as usize] += r.force;
    }
    f
}

fn total_mass(w: &World) -> Real {
    w.particles.mass.iter().sum()
}

#[test]
fn a_sphere_in_a_hopper_rolls_into_the_closed_outlet_and_the_walls_carry_its_weight() {
    // A 45-degree hopper from r = 0.005 m at z = 0 to 0.05 m at z = 0.045 m, its outlet closed
    // by a gate disc; a 7.5 mm bean dropped 0.02 m above the slant, off the axis.
    let o = Vector::zeros();
    let walls = vec![
        Wall::cone("hopper", o, (0.005, 0.0), (0.05, 0.045)),
        Wall::disc("gate", o, 0.0, (0.0, 0.005)),
    ];
    let r = 0.00375;
    let start = Vector::new(0.02, 0.01, 0.045);
    let mut w = world(
        &[sphere(r, start, Vector::zeros())],
        walls,
        Damping::Restitution(0.3),
        5e-6,
    );
    let m = total_mass(&w);
    let (mut impulse, mut inside) = (0.0, true);
    for _ in 0..200_000 {
        w.step();
        // The cone pushes the bean in and up: its force on the cone points out and down.
        let x = w.particles.pos[0];
        let f = wall_forces(&w)[0];
        impulse += (f.x * x.x + f.y * x.y) / x.x.hypot(x.y).max(1e-9) - f.z;
        inside &= w.walls.list[0].closest(&x).n.z >= 0.0;
    }
    assert!(impulse > 0.0, "the cone's impulse out and down: {impulse}");
    assert!(inside, "it left the inside of the cone");
    assert!(w.crossing().is_none());
    // At rest in the outlet pocket, on the gate: over the last 0.05 s the walls' mean force is
    // its weight, straight down.
    let mut sum = Vector::zeros();
    let n = 10_000;
    for _ in 0..n {
        w.step();
        sum += wall_forces(&w).iter().sum::<Vector>();
    }
    let mean = sum / n as Real;
    let weight = Vector::new(0.0, 0.0, -m * G);
    assert!(
        (mean - weight).norm() < 1e-3 * m * G,
        "mean wall force {mean}, weight {weight}"
    );
    let x = w.particles.pos[0];
    assert!(
        x.x.hypot(x.y) < 0.005 && (x.z - r).abs() < 0.01 * r,
        "at {x}"
    );
}

#[test]
fn a_pile_in_a_cylinder_on_a_disc_floor_weighs_its_weight_on_the_walls() {
    // 300 beans of the paper's two sizes, dropped from a jittered lattice into a cylinder of
    // radius 0.03 m standing on a disc floor, settled for 0.45 s.
    let (radius, o) = (0.03, Vector::zeros());
    let walls = vec![
        Wall::cylinder("wall", o, radius, (0.0, 0.3)),
        Wall::disc("floor", o, 0.0, (0.0, radius)),
    ];
    let inits = pile3d::cylinder_pile(radius, 300);
    let mut w = world(&inits, walls, Damping::Restitution(0.2), 5e-6);
    for _ in 0..90_000 {
        w.step();
    }
    let weight = total_mass(&w) * G;
    let (mut floor, mut side) = (0.0, 0.0);
    let n = 4000;
    // The floor's pressure in 6 rings (and the cylinder's in 6 bands of height).
    let mut pressure = WallPressure::new(&w, vec![0, 1], 6, 1.0, (Real::MIN, Real::MAX));
    for _ in 0..n {
        w.step();
        pressure.accumulate(&w);
        let f = wall_forces(&w);
        side -= f[0].z;
        floor -= f[1].z;
    }
    // The rings' mean pressures times their areas add up to the floor's load.
    let rings = pressure.summary(&w);
    let ring_load: Real = rings
        .iter()
        .filter(|s| s.wall == "floor")
        .map(|s| {
            let (a, b) = (
                s.index as Real * radius / 6.0,
                (s.index + 1) as Real * radius / 6.0,
            );
            s.mean_normal_pressure_pa * PI * (b * b - a * a)
        })
        .sum();
    let (side, floor) = (side / n as Real, floor / n as Real);
    let total = side + floor;
    eprintln!(
        "pile of {} beans, {:.4} N: floor {:.4} N, cylinder {:.4} N (friction), KE {:.2e} J",
        w.particles.len(),
        weight,
        floor,
        side,
        w.particles.kinetic_energy()
    );
    assert!(
        (total - weight).abs() < 0.01 * weight,
        "walls carry {total} N of {weight} N"
    );
    assert!(
        (ring_load - floor).abs() < 1e-9 * floor,
        "the floor's rings hold {ring_load} N of {floor} N"
    );
    assert!(w.crossing().is_none());
    assert!(w
        .particles
        .pos
        .iter()
        .all(|x| x.x.hypot(x.y) < radius && x.z > 0.0));
}

/// A 6 mm bean sent at 1.5 m/s along the inside of a cylinder of radius 0.05 m, on a disc
/// floor, with the wall friction `mu`, for 3 turns (it must stay inside and not go through).
/// Returns, over its last turn, the largest relative differences from the centripetal force
/// m v_phi^2 / rho of its centre's circle (rho = R - r + overlap, 15 times its weight at the
/// start) of the cylinder's normal force alone and of the horizontal force of all walls towards
/// the axis; and its velocity (m/s) and spin (rad/s) at the end.
fn round_the_cylinder(mu: Real) -> (Real, Real, Vector, Vector) {
    let (radius, o, r, v0) = (0.05, Vector::zeros(), 0.003, 1.5);
    let walls = vec![
        Wall::cylinder("wall", o, radius, (0.0, 0.1)),
        Wall::disc("floor", o, 0.0, (0.0, radius)),
    ];
    let start = Vector::new(radius - r, 0.0, r);
    let mut w = world(
        &[sphere(r, start, Vector::new(0.0, v0, 0.0))],
        walls,
        Damping::Restitution(0.5),
        2e-6,
    );
    w.pw.mu = mu;
    let m = total_mass(&w);
    let (mut angle, mut last, mut steps) = (0.0, start, 0);
    let (mut worst_normal, mut worst_total): (Real, Real) = (0.0, 0.0);
    while angle < 3.0 * 2.0 * PI {
        w.step();
        steps += 1;
        let x = w.particles.pos[0];
        let rho = x.x.hypot(x.y);
        assert!(rho < radius - 0.9 * r, "at rho = {rho} after {steps} steps");
        assert!(w.crossing().is_none());
        angle += (last.x * x.y - last.y * x.x).atan2(last.x * x.x + last.y * x.y);
        last = x;
        // After the start's transients (the overlap's damped oscillation, the slip until it
        // rolls): the last turn.
        if angle > 4.0 * PI {
            let e_r = Vector::new(x.x, x.y, 0.0) / rho;
            let v = w.particles.vel[0];
            let v_phi = v - e_r * v.dot(&e_r) - Vector::z() * v.z;
            let expect = m * v_phi.norm_squared() / rho;
            let recs: Vec<&WallForce> = w.wall_force_records().flat_map(WallForce::live).collect();
            let normal: Real = recs.iter().filter(|f| f.wall == 0).map(|f| f.normal).sum();
            // The walls' force on the bean towards the axis (the records hold the bean's force
            // on the walls).
            let inward: Real = recs.iter().map(|f| f.force.dot(&e_r)).sum();
            worst_normal = worst_normal.max((normal - expect).abs() / expect);
            worst_total = worst_total.max((inward - expect).abs() / expect);
        }
        assert!(steps < 1_000_000, "it stopped going round");
    }
    let p = &w.particles;
    (worst_normal, worst_total, p.vel[0], p.omega[0])
}

#[test]
fn a_bean_sliding_round_a_cylinder_is_held_on_its_circle_by_m_v2_over_rho() {
    // Without friction the cylinder's normal force alone turns it.
    let (normal, _, v, _) = round_the_cylinder(0.0);
    assert!(
        normal < 0.005,
        "normal force off m v^2 / rho by {:.2} %",
        100.0 * normal
    );
    // Nothing slows it: its speed is the start's.
    assert!((v.norm() - 1.5).abs() < 1e-3, "v = {v}");
}

#[test]
fn a_bean_rolling_round_a_cylinder_stays_inside_and_turns_by_m_v2_over_rho() {
    // With friction it slips at first, then rolls on the floor and on the wall at once: the
    // contact points at -r z and +r e_r are at rest for the spin w = -(v / r) (e_r + z). Its
    // spin turns round with it, by friction forces (part of them radial, on the floor): the
    // walls' force towards the axis, not the cylinder's normal force alone, is m v^2 / rho.
    let (_, total, v, w) = round_the_cylinder(0.35);
    assert!(
        total < 0.005,
        "the force to the axis off m v^2 / rho by {:.2} %",
        100.0 * total
    );
    let (r, speed) = (0.003, v.norm());
    assert!(
        (w.z + speed / r).abs() < 1e-3 * speed / r,
        "spin {w}, v {v}"
    );
    assert!(
        (w.xy().norm() - speed / r).abs() < 1e-3 * speed / r,
        "spin {w}, v {v}"
    );
    assert!(speed < 1.5, "rolling costs the slip's energy");
}

#[test]
fn the_wall_masks_find_a_bean_inside_a_cylinder_far_from_it() {
    // A bean on the axis of a cylinder is 0.05 m from it (R - rho, not its distance from the
    // wall's box, which holds it): its mask leaves the cylinder out; one by the wall has it.
    let o = Vector::zeros();
    let walls = vec![Wall::cylinder("wall", o, 0.05, (0.0, 0.2))];
    let inits = [
        sphere(0.003, Vector::new(0.0, 0.0, 0.1), Vector::zeros()),
        sphere(0.003, Vector::new(0.0465, 0.0, 0.1), Vector::zeros()),
    ];
    let mut w = world(&inits, walls, Damping::Restitution(0.5), 5e-6);
    w.gravity = Vector::zeros();
    w.step();
    let slot = |id: u32| w.particles.id.iter().position(|&i| i == id).unwrap();
    assert_eq!(w.wall_mask[slot(0)], 0);
    assert_eq!(w.wall_mask[slot(1)], 1);
}
