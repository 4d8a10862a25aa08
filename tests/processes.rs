//! The paper's processes: filling at a volume rate, varied and constant mass-flow discharge,
//! strata, wall pressure on segments, and saved states that resume bitwise.

extern crate siloflow2d as siloflow;

use siloflow::config::Scenario;
use siloflow::math::{Real, Vector};
use siloflow::scene::{self, SavedState, Scene};

const SILO: &str = r#"
[time]
dt_s = 5.2711e-6
duration_s = 0.3
[silo]
width_m = 0.2
height_m = 0.5
hopper_angle_deg = 45
outlet_width_m = 0.04
[particles]
density_kg_m3 = 1033
seed = 3
classes = [{ diameter_m = 0.006, count = 200 }, { diameter_m = 0.0075, count = 200 }]
[materials.particle_particle]
damping = { restitution = 0.5 }
[materials.particle_wall]
damping = { restitution = 0.5 }
"#;

fn scene(extra: &str) -> (Scenario, Scene) {
    let scn = Scenario::from_str(&format!("{SILO}\n{extra}"), "t").unwrap();
    let s = scene::setup(&scn);
    (scn, s)
}

fn min_gap_ratio(sc: &Scene) -> Real {
    // smallest centre distance / (r_i + r_j) over all pairs
    let p = &sc.world.particles;
    let mut worst = Real::INFINITY;
    for i in 0..p.len() {
        for j in i + 1..p.len() {
            worst = worst.min((p.pos[i] - p.pos[j]).norm() / (p.radius[i] + p.radius[j]));
        }
    }
    worst
}

#[test]
fn inflow_rate_matches_the_requested_volume_rate_and_never_overlaps() {
    // 60 ml/s of the mix: 60e-6 / mean sphere volume -> particles per second.
    let (_, mut sc) = scene("[particles.fill]\nmethod = \"inflow\"\nrate_ml_s = 60\n");
    let mut checked = 0;
    let steps = (0.25 / sc.world.dt) as usize;
    for _ in 0..steps {
        let before = sc.world.particles.len();
        sc.step();
        if sc.world.particles.len() > before && checked < 40 {
            // Right after an insertion, nothing overlaps the new particle.
            let p = &sc.world.particles;
            let k = p.len() - 1;
            for j in 0..k {
                let d = (p.pos[k] - p.pos[j]).norm();
                assert!(
                    d >= p.radius[k] + p.radius[j] - 1e-12,
                    "inserted particle overlaps {j}"
                );
            }
            checked += 1;
        }
    }
    let vol = sc.log.inserted_volume;
    let t = sc.world.time;
    let rate_ml_s = vol / t * 1e6;
    assert!(sc.log.inserted > 50, "{}", sc.log.inserted);
    assert!(
        (rate_ml_s - 60.0).abs() / 60.0 < 0.03,
        "inserted {rate_ml_s} ml/s"
    );
    // Mixed sizes, and the gate is closed: nothing leaves.
    let small = sc.world.particles.class.iter().filter(|&&c| c == 0).count();
    assert!(small > 10 && small < sc.log.inserted - 10);
    assert_eq!(sc.log.discharged, 0);
    assert!(min_gap_ratio(&sc) > 0.5);
}

#[test]
fn varied_discharge_counts_what_it_removes_and_constant_mass_flow_keeps_the_count() {
    let fill = "[particles.fill]\nmethod = \"lattice\"\nsettle_s = 0.15\nsettle_damping = { restitution = 0.1 }\n";
    for (mode, constant) in [("varied", false), ("constant", true)] {
        let (_, mut sc) = scene(&format!("{fill}[discharge]\nmode = \"{mode}\"\n"));
        let n0 = sc.world.particles.len();
        let steps = (0.45 / sc.world.dt) as usize;
        let mut max_queue = 0usize;
        for _ in 0..steps {
            sc.step();
            let live = sc.world.particles.remove.iter().filter(|r| !**r).count();
            if constant {
                // In flight between removal and re-entry: discharged - reinserted.
                let pending = sc.log.discharged - sc.log.reinserted;
                max_queue = max_queue.max(pending);
                assert_eq!(
                    live + pending,
                    n0,
                    "constant mass flow keeps every particle"
                );
            } else {
                assert_eq!(
                    live + sc.log.discharged,
                    n0,
                    "varied: in silo + discharged = initial"
                );
            }
        }
        assert!(
            sc.log.discharged > 20,
            "{mode}: {} discharged",
            sc.log.discharged
        );
        if constant {
            assert!(
                sc.log.reinserted > 10 && max_queue < 50,
                "{} {max_queue}",
                sc.log.reinserted
            );
        } else {
            assert_eq!(sc.log.reinserted, 0);
        }
    }
}

#[test]
fn strata_follow_height_at_the_discharge_start() {
    let (_, mut sc) = scene("[particles.fill]\nmethod = \"lattice\"\nsettle_s = 0.02\n[strata]\nlayer_height_m = 0.03\n");
    while sc.world.time < 0.0 {
        sc.step();
    }
    sc.step();
    let p = &sc.world.particles;
    for i in 0..p.len() {
        let layer = (p.pos[i].y / 0.03).floor() as i64;
        // Positions moved by at most one step since colouring: skip particles at a boundary.
        let frac = p.pos[i].y / 0.03 - layer as Real;
        if frac > 0.01 && frac < 0.99 {
            assert_eq!(
                p.stratum[i] as i64,
                1 + layer.rem_euclid(2),
                "particle {i} at y {}",
                p.pos[i].y
            );
        }
    }
}

#[test]
fn segment_forces_add_up_to_the_wall_force_and_carry_the_weight() {
    let (_, mut sc) = scene("[particles.fill]\nmethod = \"lattice\"\nsettle_s = 0.5\nsettle_damping = { restitution = 0.1 }\n[discharge]\nmode = \"closed\"\n[pressure]\nsegments = 10\nthickness_m = 0.01\n");
    sc.procs.clear(); // keep the settling damping: a static pile
    let steps = (0.5 / sc.world.dt) as usize;
    for _ in 0..steps {
        sc.step();
    }
    // A frame of exactly one step, to compare with that step's contact forces.
    let _ = sc.pressure.as_mut().unwrap().take_frame(&sc.world);
    sc.step();
    let w = &sc.world;
    let pr = sc.pressure.as_mut().unwrap();
    let frame = pr.take_frame(w);
    let mut total_y = 0.0;
    let mut walls_loaded = 0;
    for (k, wf) in frame.iter().enumerate() {
        let wall = &w.walls.list[pr.walls[k]];
        let seg_len = wall.extent() / 10.0;
        let t = wall.direction();
        let n = Vector::new(-t.y, t.x);
        let normal: Real = wf
            .normal_pa
            .iter()
            .map(|&p| p as Real * 0.01 * seg_len)
            .sum();
        let shear: Real = wf
            .shear_pa
            .iter()
            .map(|&p| p as Real * 0.01 * seg_len)
            .sum();
        let mut direct = Vector::zeros();
        for rec in &w.wall_forces {
            for r in rec.iter().filter(|r| r.wall as usize == pr.walls[k]) {
                direct += r.force;
            }
        }
        let tol = 1e-5 * direct.norm().max(1e-3);
        // All particles touch a silo wall from the same side: |sum F . n| = sum of normals.
        assert!(
            (direct.dot(&n).abs() - normal).abs() < tol,
            "{}: normal {normal} vs {}",
            wall.name,
            direct.dot(&n)
        );
        assert!(
            (direct.dot(&t) - shear).abs() < tol,
            "{}: shear {shear} vs {}",
            wall.name,
            direct.dot(&t)
        );
        if normal > 0.0 {
            walls_loaded += 1;
        }
        total_y += direct.y;
    }
    assert!(walls_loaded >= 2);
    // The gate is not measured; add its force for the weight balance.
    let gate = w.walls.find("gate").unwrap();
    for rec in &w.wall_forces {
        for r in rec.iter().filter(|r| r.wall as usize == gate) {
            total_y += r.force.y;
        }
    }
    let weight: Real = w.particles.mass.iter().sum::<Real>() * 9.81;
    assert!(
        (-total_y - weight).abs() / weight < 0.02,
        "walls carry {} N of {weight} N",
        -total_y
    );
}

#[test]
fn resumed_run_continues_bitwise() {
    let extra = "[particles.fill]\nmethod = \"lattice\"\nsettle_s = 0.05\nsettle_damping = { restitution = 0.1 }\n[strata]\nlayer_height_m = 0.04\n[discharge]\nmode = \"constant\"\n[pressure]\n";
    let (scn, mut a) = scene(extra);
    let n1 = (0.15 / a.world.dt) as usize; // 0.1 s past the gate opening
    let n2 = 6000;
    for _ in 0..n1 {
        a.step();
    }
    let dir = std::env::temp_dir().join(format!("siloflow-resume-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("mid.state.json");
    a.save_state("t").write(&path).unwrap();
    for _ in 0..n2 {
        a.step();
    }
    let mut b = scene::setup(&scn);
    b.load_state(SavedState::read(&path).unwrap()).unwrap();
    for _ in 0..n2 {
        b.step();
    }
    assert!(a.log.discharged > 0 && a.world.contact_count() > 50);
    assert_eq!(a.world.steps, b.world.steps);
    assert_eq!(a.world.particles.id, b.world.particles.id);
    for i in 0..a.world.particles.len() {
        assert_eq!(
            a.world.particles.pos[i], b.world.particles.pos[i],
            "slot {i}"
        );
        assert_eq!(a.world.particles.vel[i], b.world.particles.vel[i]);
        assert_eq!(a.world.particles.omega[i], b.world.particles.omega[i]);
        assert_eq!(a.world.particles.stratum[i], b.world.particles.stratum[i]);
    }
    assert_eq!(a.log.discharged, b.log.discharged);
    let (pa, pb) = (
        a.pressure.unwrap().summary(&a.world),
        b.pressure.unwrap().summary(&b.world),
    );
    for (x, y) in pa.iter().zip(&pb) {
        assert_eq!(x.mean_normal_pressure_pa, y.mean_normal_pressure_pa);
    }
}

/// Counts the steps it is called around; never quiet (it must see every step).
struct EveryStep(std::sync::Arc<std::sync::atomic::AtomicUsize>);

impl scene::Process for EveryStep {
    fn before_step(&mut self, _w: &mut siloflow::engine::World, _log: &mut scene::RunLog) {
        self.0.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    }
}

/// What [`run_steps`] returns: steps made, calls of the counting process, the longest run of
/// steps made at once, the saved state (JSON) and the log's events.
type Ran = (usize, usize, usize, String, Vec<(Real, String)>);

/// `n` steps of the scene with `extra`, on two threads (the team never serial): in runs of
/// up to 50 steps ([`Scene::steps_deferring_kick`], `jobs`) or one by one, with a process
/// that is never quiet and counts its calls listed first (`counter`).
fn run_steps(extra: &str, n: usize, jobs: bool, counter: bool) -> Ran {
    let (_, mut sc) = scene(extra);
    sc.world.parallel_min_particles = 0;
    sc.world.set_threads(2);
    let count = std::sync::Arc::new(std::sync::atomic::AtomicUsize::new(0));
    if counter {
        sc.procs.insert(0, Box::new(EveryStep(count.clone())));
    }
    let (mut steps, mut longest) = (0, 0);
    while steps < n {
        let made = if jobs {
            sc.steps_deferring_kick(50.min(n - steps) as u64) as usize
        } else {
            sc.step_deferring_kick();
            1
        };
        (steps, longest) = (steps + made, longest.max(made));
    }
    sc.world.complete_kick();
    let counted = count.load(std::sync::atomic::Ordering::Relaxed);
    let state = serde_json::to_string(&sc.save_state("t")).unwrap();
    (steps, counted, longest, state, sc.log.events.clone())
}

#[test]
fn a_process_that_is_not_quiet_sees_every_step_whatever_the_others_say() {
    // Runs of steps in one job where every process is quiet; a process that is not, listed
    // before quiet ones (the outflow's is, at any time), must still be called around every
    // step, and the settling and the gate must switch at the first step at t = 0 as in single
    // steps. Without the counting process the jobs do run (after t = 0), with the results of
    // single steps.
    let fill = "[particles.fill]\nmethod = \"lattice\"\nsettle_s = 0.002\n";
    let (steps, counted, _, state, events) = run_steps(fill, 1000, true, true);
    assert_eq!(counted, steps, "{counted} calls in {steps} steps");
    let (_, _, _, single, single_events) = run_steps(fill, 1000, false, true);
    assert!(state == single, "steps in jobs differ from single steps");
    assert_eq!(events, single_events);
    // The settling ends and the gate opens within a step of t = 0.
    let dt = 5.2711e-6;
    let settled = events
        .iter()
        .find(|(_, e)| e.contains("settled"))
        .expect("settled");
    let opened = events
        .iter()
        .find(|(_, e)| e.contains("gate"))
        .expect("gate opened");
    assert!(settled.0.abs() <= dt && opened.0.abs() <= dt, "{events:?}");
    jobs_give_single_steps(fill, 1000);
}

/// The scene with `extra` run for `n` steps in jobs and in single steps ([`run_steps`], no
/// counting process): some job makes more than 10 steps, and the states and events are the
/// same. Returns the state.
fn jobs_give_single_steps(extra: &str, n: usize) -> String {
    let (steps, _, longest, state, events) = run_steps(extra, n, true, false);
    let (_, _, _, single, single_events) = run_steps(extra, n, false, false);
    assert!(
        longest > 10,
        "the longest job made {longest} of {steps} steps"
    );
    assert!(
        state == single && events == single_events,
        "jobs differ from single steps"
    );
    state
}

#[test]
fn wall_pressure_binned_in_jobs_is_that_of_single_steps() {
    // Steps in one job log each step's wall forces for the caller to bin step by step: the
    // pressure accumulators (frame and window, saved with the state; the window ends within
    // the run) are those of single steps, bit for bit, in a constant mass-flow discharge whose
    // beans have fallen onto the walls (a 0.03-s settle, then 1.3 ms).
    let extra = "[particles.fill]\nmethod = \"lattice\"\nsettle_s = 0.03\n\
                 [discharge]\nmode = \"constant\"\n[pressure]\nsegments = 4\n\
                 average_from_s = 0.0\naverage_to_s = 0.001\n";
    let state = jobs_give_single_steps(extra, 7000);
    let state: serde_json::Value = serde_json::from_str(&state).unwrap();
    // The beans push on the walls in the window: some segment's sum is not zero.
    let pushed = |key: &str| {
        state["pressure"][key]
            .as_array()
            .is_some_and(|v| v.iter().any(|x| x.as_f64().is_some_and(|f| f > 0.0)))
    };
    assert!(
        pushed("win_n") && pushed("frame_n"),
        "no pressure binned: {}",
        state["pressure"]
    );
}

#[test]
fn a_state_whose_beans_overlap_the_walls_is_refused_by_check_and_run() {
    // A settled pile saved with a shelf far above the silo, loaded into a scene whose shelf
    // cuts through the pile.
    let shelf =
        |y: f64| format!("[[walls]]\nname = \"shelf\"\na_m = [0.0, {y}]\nb_m = [0.2, {y}]\n");
    let (_, mut sc) = scene(&format!(
        "[particles.fill]\nmethod = \"lattice\"\nsettle_s = 0.05\n{}",
        shelf(2.0)
    ));
    while sc.world.time < 0.0 {
        sc.step();
    }
    let path = std::env::temp_dir().join(format!("siloflow-shelf-{}.json", std::process::id()));
    sc.save_state("t").write(&path).unwrap();
    let from_state = |y: f64| {
        scene(&format!(
            "[particles.fill]\nmethod = \"state\"\nstate_file = \"{}\"\n{}",
            path.display(),
            shelf(y)
        ))
        .0
    };
    // The pile starts a scene of the same walls (a state fill with other processes).
    scene::check_start(&from_state(2.0)).expect("the pile fits its own walls");
    let scn = from_state(0.05);
    let e = scene::check_start(&scn).expect_err("the shelf cuts the pile");
    for part in [
        "particle",
        "wall \"shelf\"",
        "mm",
        "% of its radius",
        "save it again",
    ] {
        assert!(e.contains(part), "{part}: {e}");
    }
    let (tx, _rx) = crossbeam_channel::unbounded();
    let stop = std::sync::atomic::AtomicBool::new(false);
    let opts = scene::RunOptions {
        duration: Some(0.01),
        threads: 1,
        stop: &stop,
        progress: false,
        max_overlap_ratio: 0.5,
    };
    let run = scene::run(&scn, &opts, &scene::StartFrom::default(), &tx);
    assert_eq!(run.err(), Some(e));
    let _ = std::fs::remove_file(&path);
}
