//! Every file in `scenarios/` runs as it is, read from the file itself, long enough to meet the
//! walls it will meet, and stops on no guard:
//! - a fill (inflow) until its first beans have fallen to the bottom, rebounded and risen back
//!   to the top of the silo (where beans that bounce out over the top leave through the open
//!   boundary, with a warning, and the run goes on);
//! - a discharge through its gate opening, until beans have gone through the outlet;
//! - a demo without a silo for its whole duration (their claims: `tests/demos.rs`), in 2-D or
//!   on the 3-D engine for the files that say `dimension = 3` (a 3-D silo discharges, as a 2-D
//!   one does, until beans have gone through its outlet).
//!
//! One test per file (named after it), on one thread each so that the harness's two test
//! threads keep the two cores busy; a further test checks that no file lacks its test.

extern crate siloflow2d as siloflow;

use siloflow::config::{FillMethod, Scenario};
use siloflow::io::summary::Summary;
use siloflow::math::Real;
use siloflow::scene::{self, RunOptions, StartFrom};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

/// Simulated time after the gate opens in a discharge (s): beans are through the outlet well
/// before (the first leave within ~0.05 s).
const DISCHARGE_WINDOW_S: Real = 0.25;

fn path(file: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(file)
}

/// What a scene meets, and for how long it must run to meet it (s after t = 0).
enum Kind {
    /// Beans poured in at the top: their fall to the outlet plane and back up.
    Fill,
    /// A silo whose gate opens at t = 0.
    Discharge,
    /// No silo: its whole duration.
    Demo,
}

fn kind(scn: &Scenario) -> Kind {
    let inflow = matches!(
        scn.fill.as_ref().map(|f| &f.method),
        Some(FillMethod::Inflow { .. })
    );
    match (&scn.silo, inflow) {
        (None, _) => Kind::Demo,
        (Some(_), true) => Kind::Fill,
        (Some(_), false) => Kind::Discharge,
    }
}

/// The fall of the first beans from the top of the inlet band (half the largest diameter below
/// the top of the silo, entering at the inlet speed) to the outlet plane (s); rising back to the
/// top takes as long for a bean that rebounds elastically.
fn fall_time(scn: &Scenario) -> Real {
    let silo = scn.silo.as_ref().expect("a fill has a silo");
    let fill = scn.fill.as_ref().expect("a fill");
    let dmax = fill.classes.iter().map(|c| c.diameter).fold(0.0, Real::max);
    let v0 = match fill.method {
        FillMethod::Inflow {
            inlet_speed_m_s, ..
        } => inlet_speed_m_s,
        _ => 0.0,
    };
    let (h, g) = (silo.height - 0.5 * dmax, -scn.gravity.y);
    ((v0 * v0 + 2.0 * g * h).sqrt() - v0) / g
}

/// Runs the scene for `duration` s after t = 0 on one thread, without a recording.
fn run(scn: &Scenario, duration: Real) -> Summary {
    let (tx, rx) = crossbeam_channel::unbounded();
    drop(rx);
    let stop = AtomicBool::new(false);
    let opts = RunOptions {
        duration: Some(duration),
        threads: 1,
        stop: &stop,
        progress: false,
        max_overlap_ratio: 0.5,
    };
    scene::run(scn, &opts, &StartFrom::default(), &tx).expect("the run starts")
}

fn runs_to_its_walls(file: &str) {
    let scn = Scenario::from_path(&path(file)).unwrap_or_else(|e| panic!("{file}: {e}"));
    let rep = siloflow::config::check::check(&scn);
    assert!(
        rep.is_stable(),
        "{file}: `siloflow run` refuses it as unstable:\n{rep}"
    );
    let (window, what) = match kind(&scn) {
        Kind::Fill => (
            3.0 * fall_time(&scn),
            "fill: fall, rebound, back at the top",
        ),
        Kind::Discharge => (
            DISCHARGE_WINDOW_S.min(scn.duration),
            "discharge through the opened gate",
        ),
        Kind::Demo => (scn.duration, "demo: its whole duration"),
    };
    // A fill's bottom pressure is read over the run's own window (a file may average later,
    // after its pour has settled).
    let mut scn = scn;
    if let (Kind::Fill, Some(p)) = (kind(&scn), scn.pressure.as_mut()) {
        p.window = (0.0, window);
    }
    let t0 = std::time::Instant::now();
    let s = run(&scn, window);
    eprintln!(
        "{file}: {what}, {window:.3} s simulated after t = 0 (+{:.2} s settling) in {:.1} s wall; {} lost over an open boundary",
        s.settle_time_s,
        t0.elapsed().as_secs_f64(),
        s.lost
    );
    assert_eq!(
        s.status,
        "completed",
        "{file}: stopped at t = {} s: {}",
        s.sim_time_s,
        s.stop_reason.clone().unwrap_or_default()
    );
    assert!(
        s.sim_time_s >= window - 2.0 * scn.dt,
        "{file}: ran {} s",
        s.sim_time_s
    );
    match kind(&scn) {
        Kind::Fill => {
            // The first beans reached the bottom: the hopper walls carried them.
            let p = s.bottom_wall_mean_normal_pressure_pa.unwrap_or(0.0);
            assert!(
                s.inserted > 0 && p > 0.0,
                "{file}: inserted {}, bottom pressure {p} Pa",
                s.inserted
            );
        }
        Kind::Discharge => {
            assert!(
                s.discharged > 0,
                "{file}: no bean went through the outlet in {window} s"
            );
        }
        Kind::Demo => {}
    }
}

/// One test per shipped file: `scene_tests! { test_name: "file.toml", ... }`, and the list of
/// files the tests cover.
macro_rules! scene_tests {
    ($($name:ident: $file:literal),* $(,)?) => {
        $(
            #[test]
            fn $name() {
                runs_to_its_walls($file);
            }
        )*
        const TESTED: &[&str] = &[$($file),*];
    };
}

scene_tests! {
    arching_a15_d004: "arching_a15_d004.toml",
    bench_reference: "bench_reference.toml",
    bounce: "bounce.toml",
    clog_teaching: "clog_teaching.toml",
    default: "default.toml",
    discharge_constant_a30: "discharge_constant_a30.toml",
    discharge_constant_a45: "discharge_constant_a45.toml",
    discharge_varied_a15: "discharge_varied_a15.toml",
    discharge_varied_a30: "discharge_varied_a30.toml",
    discharge_varied_a45: "discharge_varied_a45.toml",
    discharge_varied_a60: "discharge_varied_a60.toml",
    fill_q172_a15: "fill_q172_a15.toml",
    fill_q172_a45: "fill_q172_a45.toml",
    fill_q172_a60: "fill_q172_a60.toml",
    fill_q32_a15: "fill_q32_a15.toml",
    fill_q32_a45: "fill_q32_a45.toml",
    fill_q32_a60: "fill_q32_a60.toml",
    incline: "incline.toml",
    janssen_column: "janssen_column.toml",
    paper_literal_damping: "paper_literal_damping.toml",
    slot_silo_2d: "slot_silo_2d.toml",
    soybean_incline: "soybean_incline.toml",
    zigzag_a30: "zigzag_a30.toml",
}

/// Above this many beans a 3-D silo is a benchmark scene (`bench_reference3d.toml`): its test
/// runs it until its first beans have crossed the outlet plane, not for the whole window.
const BENCH_BEANS_3D: usize = 5_000;

/// The time (s) for a bean of the largest class resting on the gate to fall from rest until
/// its centre, r above the outlet plane, is below it: z = r - g t^2 / 2 = 0, so
/// t = sqrt(2 r / g); plus 20 % for the beans above it that press on it or hold it back.
fn first_crossing_time(scn: &siloflow3d::config::Scenario) -> Real {
    let r = scn
        .fill
        .as_ref()
        .map(|f| {
            f.classes
                .iter()
                .map(|c| 0.5 * c.diameter)
                .fold(0.0, Real::max)
        })
        .unwrap_or(0.0);
    1.2 * (2.0 * r / -scn.gravity.z).sqrt()
}

/// The beans of a saved state whose centres are below the outlet plane (z < 0), those marked
/// for removal left out.
fn below_outlet(state: &Path) -> usize {
    let text = std::fs::read_to_string(state).expect("the saved state");
    let v: serde_json::Value = serde_json::from_str(&text).expect("a state is JSON");
    let p = &v["world"]["particles"];
    let (pos, removed) = (
        p["pos"].as_array().expect("positions"),
        p["remove"].as_array().expect("removal marks"),
    );
    pos.iter()
        .zip(removed)
        .filter(|(x, r)| x[2].as_f64().expect("a number") < 0.0 && !r.as_bool().unwrap_or(false))
        .count()
}

/// A 3-D scene (`dimension = 3`) on the 3-D engine, on one thread: a silo through its gate
/// opening until beans have gone through the outlet (as a 2-D discharge; a benchmark scene
/// until its first beans have crossed the outlet plane), a demo for its whole duration.
fn runs_in_3d(file: &str) {
    use siloflow3d::config::Scenario as Scenario3;
    let scn = Scenario3::from_path(&path(file)).unwrap_or_else(|e| panic!("{file}: {e}"));
    let rep = siloflow3d::config::check::check(&scn);
    assert!(
        rep.is_stable(),
        "{file}: `siloflow run` refuses it as unstable:\n{rep}"
    );
    let inflow = matches!(
        scn.fill.as_ref().map(|f| &f.method),
        Some(siloflow3d::config::FillMethod::Inflow { .. })
    );
    let beans: usize = scn
        .fill
        .as_ref()
        .map(|f| f.classes.iter().map(|c| c.count).sum())
        .unwrap_or(0);
    // A 3-D fill: long enough for its first beans to fall from the top to the outlet plane
    // (free fall from rest over the silo's height and back: 3 x sqrt(2 h / g)).
    let window = match &scn.silo {
        Some(silo) if inflow => (3.0 * (2.0 * silo.height / 9.81).sqrt()).min(scn.duration),
        Some(_) if beans > BENCH_BEANS_3D => first_crossing_time(&scn),
        Some(_) => DISCHARGE_WINDOW_S.min(scn.duration),
        None => scn.duration,
    };
    // A fill's bottom pressure is read over the run's own window, as in 2-D (a file may
    // average later, after its pour has settled).
    let mut scn = scn;
    if let (true, Some(p)) = (inflow, scn.pressure.as_mut()) {
        p.window = (0.0, window);
    }
    let (tx, rx) = crossbeam_channel::unbounded();
    drop(rx);
    let stop = AtomicBool::new(false);
    let opts = siloflow3d::scene::RunOptions {
        duration: Some(window),
        threads: 1,
        stop: &stop,
        progress: false,
        max_overlap_ratio: 0.5,
    };
    let state = std::env::temp_dir().join(format!(
        "siloflow-shipped-{}-{}.state.json",
        std::process::id(),
        file
    ));
    let start = siloflow3d::scene::StartFrom {
        save_state: Some(state.clone()),
        ..Default::default()
    };
    let t0 = std::time::Instant::now();
    let s = siloflow3d::scene::run(&scn, &opts, &start, &tx).expect("the run starts");
    let below = below_outlet(&state);
    let _ = std::fs::remove_file(&state);
    eprintln!(
        "{file}: 3-D, {window:.3} s simulated after t = 0 (+{:.2} s settling) in {:.1} s wall; {} discharged, {below} below the outlet plane, {} lost over an open boundary",
        s.settle_time_s,
        t0.elapsed().as_secs_f64(),
        s.discharged,
        s.lost
    );
    assert_eq!(
        s.status,
        "completed",
        "{file}: stopped at t = {} s: {}",
        s.sim_time_s,
        s.stop_reason.clone().unwrap_or_default()
    );
    assert_eq!(s.dimension, 3);
    assert!(
        s.sim_time_s >= window - 2.0 * scn.dt,
        "{file}: ran {} s",
        s.sim_time_s
    );
    if scn.silo.is_some() && inflow {
        // The first beans reached the bottom: the hopper carried them.
        let p = s.bottom_wall_mean_normal_pressure_pa.unwrap_or(0.0);
        assert!(
            s.inserted > 0 && p > 0.0,
            "{file}: inserted {}, bottom pressure {p} Pa",
            s.inserted
        );
    } else if scn.silo.is_some() {
        assert!(
            s.discharged + below > 0,
            "{file}: no bean went through the outlet in {window} s"
        );
        // Long enough for the first beans to fall on to the removal depth (from rest at the
        // outlet plane, sqrt(2 depth / g)): some were removed and counted.
        let fall = (2.0 * scn.removal_depth / -scn.gravity.z).sqrt();
        if window > first_crossing_time(&scn) + fall {
            assert!(
                s.discharged > 0,
                "{file}: no bean fell to the removal depth in {window} s"
            );
        }
    }
}

/// One test per shipped 3-D file, and the list of them.
macro_rules! scene_tests_3d {
    ($($name:ident: $file:literal),* $(,)?) => {
        $(
            #[test]
            fn $name() {
                runs_in_3d($file);
            }
        )*
        /// The 3-D scenes (`dimension = 3`), on the 3-D engine.
        const TESTED_3D: &[&str] = &[$($file),*];
    };
}

scene_tests_3d! {
    bench_reference3d: "bench_reference3d.toml",
    bounce3d: "bounce3d.toml",
    janssen_column3d: "janssen_column3d.toml",
    silo3d_arching: "silo3d_arching.toml",
    silo3d_constant: "silo3d_constant.toml",
    silo3d_fill: "silo3d_fill.toml",
    silo3d_mesh: "silo3d_mesh.toml",
    silo3d_small: "silo3d_small.toml",
    slot_silo: "slot_silo.toml",
}

#[test]
fn every_shipped_scenario_has_its_run_test() {
    let mut files: Vec<String> = std::fs::read_dir(path(""))
        .expect("scenarios/")
        .map(|e| {
            e.expect("an entry")
                .file_name()
                .to_string_lossy()
                .into_owned()
        })
        .filter(|f| f.ends_with(".toml"))
        .collect();
    files.sort();
    let mut tested: Vec<String> = TESTED
        .iter()
        .chain(TESTED_3D)
        .map(|s| s.to_string())
        .collect();
    tested.sort();
    assert_eq!(files, tested, "add the new scenario to scene_tests! above");
}
