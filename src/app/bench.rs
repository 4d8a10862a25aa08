//! `siloflow bench`: the standard scenes of the work-precision benchmark
//! ([`crate::app::work_precision`]) and of the validation runs (a head-on collision, a bean on
//! an incline, a small silo's discharge) and the host probe.

use crate::config::Scenario;
use crate::contact::damping::contact_time;
use crate::contact::{ContactLaw, Damping};
use crate::engine::particles::{MassModel, ParticleInit, Particles};
use crate::engine::World;
use crate::integrate::Integrator;
use crate::math::{Real, Vector, PI};
use crate::scene;
use crate::walls::{Wall, Walls};
use std::time::Instant;

fn table1(damping: Damping, mu: Real) -> (ContactLaw, ContactLaw) {
    (
        ContactLaw {
            kn: 2.8322e4,
            ks: 2.5740e4,
            mu,
            mu_r: 0.0,
            damping,
        },
        ContactLaw {
            kn: 5.6645e4,
            ks: 4.5314e4,
            mu,
            mu_r: 0.0,
            damping,
        },
    )
}

fn small_world(
    inits: &[ParticleInit],
    walls: Vec<Wall>,
    pp: ContactLaw,
    pw: ContactLaw,
    g: Vector,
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
    let mut world = World::new(p, w, pp, pw, g, dt, integ, 0.001);
    world.set_threads(1);
    world
}

fn disk(r: Real, x: Vector, v: Vector, omega: Real) -> ParticleInit {
    ParticleInit {
        radius: r,
        pos: x,
        vel: v,
        omega,
        class: 0,
    }
}

/// Head-on collision of a 6 mm and a 7.5 mm bean at e = 0.5: (restitution, contact time) measured,
/// or None if it blew up.
pub fn collision(integ: Integrator, steps_per_tc: Real) -> (Option<(Real, Real)>, Real, Real) {
    collision_with(integ, steps_per_tc, Damping::Restitution(0.5))
}

/// Head-on collision of a 6 mm and a 7.5 mm bean with the given damping; returns the measured
/// (restitution, contact time) or None, the analytic contact time and the dt used.
pub fn collision_with(
    integ: Integrator,
    steps_per_tc: Real,
    damping: Damping,
) -> (Option<(Real, Real)>, Real, Real) {
    let (r1, r2) = (0.003, 0.00375);
    let (law, _) = table1(damping, 0.0);
    let m = |r: Real| 4.0 / 3.0 * PI * r.powi(3) * 1033.0;
    let me = m(r1) * m(r2) / (m(r1) + m(r2));
    let tc = contact_time(law.kn, law.eta(me), me);
    let dt = tc / steps_per_tc;
    let v0 = 0.5;
    let mut w = small_world(
        &[
            disk(r1, Vector::new(0.0, 0.0), Vector::new(v0, 0.0), 0.0),
            disk(
                r2,
                Vector::new(r1 + r2 + 1e-9, 0.0),
                Vector::new(-v0, 0.0),
                0.0,
            ),
        ],
        vec![],
        law,
        law,
        Vector::zeros(),
        dt,
        integ,
    );
    // Contact start and end: zero crossings of the gap, linearly interpolated within a step.
    let (mut t0, mut t1) = (None, None);
    let gap = |w: &World| (w.particles.pos[1] - w.particles.pos[0]).norm() - (r1 + r2);
    let mut g_prev = gap(&w);
    for _ in 0..(20.0 * steps_per_tc) as usize {
        let t_prev = w.time;
        w.step();
        if !w.particles.vel[0].x.is_finite() {
            return (None, tc, dt);
        }
        let g = gap(&w);
        let cross = t_prev + dt * g_prev / (g_prev - g);
        if g < 0.0 && g_prev >= 0.0 && t0.is_none() {
            t0 = Some(cross);
        }
        if g >= 0.0 && g_prev < 0.0 && t0.is_some() {
            t1 = Some(cross);
            break;
        }
        g_prev = g;
    }
    let p = &w.particles;
    let e = (p.vel[1] - p.vel[0]).x / (2.0 * v0);
    match (t0, t1) {
        (Some(a), Some(b)) if e.is_finite() && e.abs() < 10.0 => (Some((e, b - a)), tc, dt),
        _ => (None, tc, dt),
    }
}

/// A 7.5 mm bean rolling down a 20-degree incline (mu = 0.33): the measured acceleration along
/// the slope (analytic 5/7 g sin 20 for sphere inertia), or None if it blew up.
pub fn incline(integ: Integrator, steps_per_tc: Real) -> (Option<Real>, Real) {
    let r: Real = 0.00375;
    let th: Real = 20f64.to_radians();
    let (pp, pw) = table1(Damping::Restitution(0.3), 0.33);
    let m = 4.0 / 3.0 * PI * r.powi(3) * 1033.0;
    let tc = contact_time(pw.kn, pw.eta(m), m);
    let dt = tc / steps_per_tc;
    let a = Vector::new(0.0, 0.0);
    let b = Vector::new(2.0 * th.cos(), -2.0 * th.sin());
    let n = Vector::new(th.sin(), th.cos());
    let sink = m * 9.81 * th.cos() / pw.kn;
    let x0 = a + (b - a) * 0.05 + n * (r - sink);
    let mut w = small_world(
        &[disk(r, x0, Vector::zeros(), 0.0)],
        vec![Wall::new("slope", a, b)],
        pp,
        pw,
        Vector::new(0.0, -9.81),
        dt,
        integ,
    );
    let tdir = (b - a).normalize();
    let settle = (0.02 / dt) as usize;
    for _ in 0..settle {
        w.step();
    }
    let (s0, v0, t0) = (
        w.particles.pos[0].dot(&tdir),
        w.particles.vel[0].dot(&tdir),
        w.time,
    );
    let n_meas = (0.2 / dt) as usize;
    for _ in 0..n_meas {
        w.step();
    }
    let t = w.time - t0;
    let s1 = w.particles.pos[0].dot(&tdir);
    let acc = 2.0 * (s1 - s0 - v0 * t) / (t * t);
    (
        acc.is_finite().then_some(acc).filter(|a| a.abs() < 100.0),
        dt,
    )
}

/// The shortest contact time of the small silo of [`discharge`] (s), from `check`.
pub fn silo_min_contact_time() -> Real {
    let scn = Scenario::from_str(SILO, "wp").expect("the benchmark's silo");
    crate::config::check::check(&scn).min_contact_time
}

/// A small silo (400 beans, 45 degrees, 0.04 m outlet, Table 1 with the gamma damping
/// reading), discharged for 0.6 s.
const SILO: &str = r#"
[time]
dt_s = 5.2711e-6
duration_s = 0.6
[silo]
width_m = 0.16
height_m = 0.4
hopper_angle_deg = 45
outlet_width_m = 0.04
[particles]
density_kg_m3 = 1033
classes = [{ diameter_m = 0.006, count = 200 }, { diameter_m = 0.0075, count = 200 }]
[particles.fill]
method = "lattice"
settle_s = 0.25
settle_damping = { restitution = 0.1 }
[pressure]
average_from_s = 0.0
[materials.particle_particle]
damping = { gamma_per_s = 130.48 }
[materials.particle_wall]
damping = { gamma_per_s = 139.62 }
"#;

/// Discharge of a small silo (400 beans, 45 degrees, 0.04 m outlet, Table 1 with the gamma
/// damping reading, 0.6 s): (discharged count, mean normal pressure on the hopper walls in Pa),
/// or None if the guard stopped it.
pub fn discharge(integ: Integrator, dt: Real, seed: u64) -> Option<(Real, Real)> {
    let src = SILO
        .replace("dt_s = 5.2711e-6", &format!("dt_s = {dt:e}"))
        .replace("[particles]", &format!("[particles]\nseed = {seed}"));
    let mut scn = Scenario::from_str(&src, "wp").ok()?;
    scn.integrator = integ;
    let mut sc = scene::setup(&scn);
    sc.world.set_threads(1);
    let mut guard = scene::Guard::new(0.5);
    let frame_every = ((0.01 / dt) as u64).max(1);
    while sc.world.time < scn.duration {
        sc.step();
        if sc.world.steps.is_multiple_of(frame_every) {
            let scan = sc.world.overlap_and_elastic_energy();
            if guard.check(&sc, scan).is_some() {
                return None;
            }
        }
    }
    let segs = sc.pressure.as_ref()?.summary(&sc.world);
    let hop: Vec<Real> = segs
        .iter()
        .filter(|s| s.wall.ends_with("hopper"))
        .map(|s| s.mean_normal_pressure_pa)
        .collect();
    Some((
        sc.log.discharged as Real,
        hop.iter().sum::<Real>() / hop.len() as Real,
    ))
}

/// What `siloflow bench host` measures of the machine, to read the speed figures by: a shared
/// host's speed can change by a factor of two within a day, and these say which of its parts
/// changed.
#[derive(Clone, Copy, Debug)]
pub struct HostProbe {
    /// Round trip of one cache line between two threads (ns): both cores in one cache complex
    /// give tens of ns; hundreds mean the two cores share no cache (another die, or socket).
    pub core_to_core_ns: f64,
    /// A fixed floating-point loop alone on one thread (s).
    pub compute_one_s: f64,
    /// The same loop on two threads at once, the slower of the two (s): about `compute_one_s`
    /// when the two cores are the machine's own; more when they share a physical core or the
    /// host takes them away.
    pub compute_two_s: f64,
    /// A dependent load into a 4 MiB buffer, in random order (ns; a shared last-level cache).
    pub load_4mib_ns: f64,
    /// The same into 64 MiB (ns; main memory).
    pub load_64mib_ns: f64,
}

/// Measures [`HostProbe`] (about two seconds).
pub fn host_probe() -> HostProbe {
    use std::sync::atomic::{AtomicU64, Ordering};
    use std::sync::Arc;
    // Ping-pong: the caller writes odd values, the other thread answers with the next even one.
    let trips = 100_000u64;
    let mut core_to_core_ns = f64::INFINITY;
    for _ in 0..5 {
        let flag = Arc::new(AtomicU64::new(0));
        let f = flag.clone();
        let other = std::thread::spawn(move || {
            for i in 0..trips {
                while f.load(Ordering::Acquire) != 2 * i + 1 {
                    std::hint::spin_loop();
                }
                f.store(2 * i + 2, Ordering::Release);
            }
        });
        let t = Instant::now();
        for i in 0..trips {
            flag.store(2 * i + 1, Ordering::Release);
            while flag.load(Ordering::Acquire) != 2 * i + 2 {
                std::hint::spin_loop();
            }
        }
        core_to_core_ns = core_to_core_ns.min(t.elapsed().as_secs_f64() / trips as f64 * 1e9);
        other.join().expect("the ping-pong thread");
    }
    // Eight independent multiply-add chains (no memory traffic).
    fn compute() -> f64 {
        let t = Instant::now();
        let mut a = [1.0f64; 8];
        for _ in 0..40_000_000 {
            for x in a.iter_mut() {
                *x = *x * 0.999_999_9 + 1e-7;
            }
            std::hint::black_box(&mut a);
        }
        std::hint::black_box(a);
        t.elapsed().as_secs_f64()
    }
    let compute_one_s = (0..2).map(|_| compute()).fold(f64::INFINITY, f64::min);
    let other = std::thread::spawn(compute);
    let mine = compute();
    let compute_two_s = mine.max(other.join().expect("the compute thread"));
    // Pointer chase through one random cycle over the buffer (a cache line per step).
    fn chase(bytes: usize) -> f64 {
        let n = bytes / 64;
        let stride = 8; // u64s per cache line
        let mut order: Vec<usize> = (0..n).collect();
        let mut s = 0x9E37_79B9_7F4A_7C15u64;
        for i in (1..n).rev() {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            order.swap(i, (s % (i as u64 + 1)) as usize);
        }
        let mut next = vec![0u64; n * stride];
        for k in 0..n {
            next[order[k] * stride] = (order[(k + 1) % n] * stride) as u64;
        }
        let loads = 2_000_000;
        let mut at = 0usize;
        let t = Instant::now();
        for _ in 0..loads {
            at = next[at] as usize;
        }
        std::hint::black_box(at);
        t.elapsed().as_secs_f64() / loads as f64 * 1e9
    }
    HostProbe {
        core_to_core_ns,
        compute_one_s,
        compute_two_s,
        load_4mib_ns: chase(4 << 20),
        load_64mib_ns: chase(64 << 20),
    }
}
