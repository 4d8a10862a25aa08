//! The recording pipeline end to end, through the binary: a short run writes an `.rrd` that is
//! read back (entities, points) with the Python rerun-sdk and verified with `rerun rrd verify`;
//! an interrupted run (SIGTERM) and a run stopped by the blow-up guard keep a complete,
//! verifiable recording and a summary saying why they stopped; a run streamed with `--connect`
//! to a live `rerun` server delivers what the file holds.
//!
//! Needs `pip install rerun-sdk==0.36.3` (.ci/run installs it). Outside CI, a machine without
//! it skips the read-back with a message; under CI (env CI set) its absence fails the test.
#![cfg(feature = "rerun")]

extern crate siloflow2d as siloflow;

use std::path::{Path, PathBuf};
use std::process::Command;

const TINY: &str = r#"
name = "tiny"
[time]
dt_s = 5.2711e-6
duration_s = 0.05
[silo]
width_m = 0.1
height_m = 0.3
hopper_angle_deg = 45
outlet_width_m = 0.03
[particles]
density_kg_m3 = 1033
classes = [{ diameter_m = 0.006, count = 60 }, { diameter_m = 0.0075, count = 60 }]
[particles.fill]
method = "lattice"
settle_s = 0.05
settle_damping = { restitution = 0.1 }
[strata]
layer_height_m = 0.02
[pressure]
segments = 10
[view]
force_network = true
overlap_mark_ratio = 0.001
[materials.particle_particle]
damping = { restitution = 0.5 }
[materials.particle_wall]
damping = { restitution = 0.5 }
[output]
frame_rate_hz = 100
"#;

fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_siloflow")
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("siloflow-test-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn python_rerun() -> bool {
    let ok = Command::new("python3")
        .args(["-c", "import rerun.experimental"])
        .status()
        .map(|s| s.success())
        .unwrap_or(false);
    if !ok && std::env::var_os("CI").is_some() {
        panic!("CI needs the Python rerun-sdk: pip install rerun-sdk==0.36.3");
    }
    if !ok {
        eprintln!(
            "SKIPPED read-back: python3 -c 'import rerun' failed (pip install rerun-sdk==0.36.3)"
        );
    }
    ok
}

fn verify(rrd: &Path) {
    let out = Command::new("rerun")
        .args(["rrd", "verify"])
        .arg(rrd)
        .output();
    match out {
        Ok(o) => assert!(
            o.status.success(),
            "rerun rrd verify failed: {}",
            String::from_utf8_lossy(&o.stderr)
        ),
        Err(e) => {
            if std::env::var_os("CI").is_some() {
                panic!("CI needs the `rerun` binary of rerun-sdk: {e}");
            }
            eprintln!("SKIPPED verify: no `rerun` binary ({e})");
        }
    }
}

fn read_back(rrd: &Path) -> serde_json::Value {
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/read_rrd.py");
    let o = Command::new("python3")
        .arg(script)
        .arg(rrd)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "read_rrd.py failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_slice(&o.stdout).unwrap()
}

/// The default layout and the entities' row counts (`tests/read_views.py`).
fn read_views(rrd: &Path) -> serde_json::Value {
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/read_views.py");
    let out = Command::new("python3")
        .arg(script)
        .arg(rrd)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "read_views.py failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

fn summary(rrd: &Path) -> serde_json::Value {
    let s = std::fs::read_to_string(rrd.with_extension("summary.json")).unwrap();
    serde_json::from_str(&s).unwrap()
}

#[test]
fn short_run_round_trip() {
    let dir = scratch("roundtrip");
    let scn = dir.join("tiny.toml");
    std::fs::write(&scn, TINY).unwrap();
    let rrd = dir.join("tiny.rrd");
    let st = Command::new(bin())
        .arg("run")
        .arg(&scn)
        .arg("--out")
        .arg(&rrd)
        .args(["--threads", "2", "--no-cache"])
        .status()
        .unwrap();
    assert!(st.success());
    let s = summary(&rrd);
    for key in [
        "scenario",
        "dimension",
        "integrator",
        "dt",
        "steps",
        "sim_time_s",
        "wall_time_s",
        "particle_steps_per_s",
        "particles_initial",
        "particles_final",
        "discharged",
        "discharge_series",
    ] {
        assert!(s.get(key).is_some(), "summary lacks {key}");
    }
    assert_eq!(s["status"], "completed");
    assert_eq!(s["particles_initial"], 120);
    assert_eq!(s["dimension"], 2);
    let n_final = s["particles_final"].as_u64().unwrap();
    let discharged = s["discharged"].as_u64().unwrap();
    assert_eq!(
        n_final + discharged,
        120,
        "particles are conserved: in the silo + discharged"
    );
    if !python_rerun() {
        return;
    }
    verify(&rrd);
    let r = read_back(&rrd);
    let ents = r["entities"].as_object().unwrap();
    for e in [
        "/silo/particles",
        "/silo/walls",
        "/plots/kinetic_energy",
        "/plots/particles",
        "/plots/discharged",
        "/plots/max_overlap_ratio",
        "/plots/arch_state",
        "/silo/contacts",
        "/pressure/left_hopper/normal",
        "/pressure/right_wall/shear",
        "/events",
    ] {
        assert!(ents.contains_key(e), "recording lacks {e}: {r}");
    }
    // 0.1 s at 100 frames/s, plus the initial frame and possibly a final partial one.
    let frames = ents["/silo/particles"].as_u64().unwrap();
    assert!((11..=12).contains(&frames), "{r}");
    assert_eq!(s["frames"].as_u64().unwrap(), frames);
    assert_eq!(r["last_points"].as_u64().unwrap(), n_final, "{r}");
    assert!(r["timelines"]
        .as_array()
        .unwrap()
        .iter()
        .any(|t| t == "sim_time"));
    assert!(
        r["last_min_view_y"].as_f64().unwrap() < 0.0,
        "y must be logged negated: {r}"
    );
    assert_eq!(r["blueprints"], 1);
    // The summary has the per-segment pressures of every wall but the gate.
    let segs = s["wall_segments"].as_array().unwrap();
    assert_eq!(segs.len(), 4 * 10);
    assert!(s["bottom_wall_mean_normal_pressure_pa"].as_f64().unwrap() > 0.0);
}

#[test]
fn sigterm_keeps_a_complete_recording() {
    let dir = scratch("sigterm");
    let scn = dir.join("long.toml");
    // Three beans in a closed box for 1000 s: far longer than the 3 s before the signal.
    let long = r#"
[time]
dt_s = 5e-6
duration_s = 1000.0
[materials.particle_particle]
damping = { restitution = 0.5 }
[materials.particle_wall]
damping = { restitution = 0.5 }
[[walls]]
a_m = [0.0, 0.0]
b_m = [0.1, 0.0]
[[bodies]]
diameter_m = 0.006
position_m = [0.05, 0.05]
[[bodies]]
diameter_m = 0.006
position_m = [0.06, 0.07]
velocity_m_s = [-0.2, 0.0]
"#;
    std::fs::write(&scn, long).unwrap();
    let rrd = dir.join("long.rrd");
    let mut child = Command::new(bin())
        .arg("run")
        .arg(&scn)
        .arg("--out")
        .arg(&rrd)
        .arg("--no-cache")
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_secs(3));
    let k = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(k.success());
    let st = child.wait().unwrap();
    assert_eq!(st.code(), Some(130));
    let s = summary(&rrd);
    assert_eq!(s["status"], "interrupted");
    if python_rerun() {
        verify(&rrd);
        let r = read_back(&rrd);
        assert!(
            r["entities"]["/silo/particles"].as_u64().unwrap() > 1,
            "{r}"
        );
    }
}

#[test]
fn blow_up_stops_with_the_cause_and_keeps_the_recording() {
    let dir = scratch("blowup");
    let scn = dir.join("unstable.toml");
    // 40x the paper's dt with stiff undamped contacts: unstable, refused by check ...
    let src = TINY.replace("dt_s = 5.2711e-6", "dt_s = 2e-4");
    std::fs::write(&scn, &src).unwrap();
    let rrd = dir.join("unstable.rrd");
    let st = Command::new(bin())
        .arg("run")
        .arg(&scn)
        .arg("--out")
        .arg(&rrd)
        .arg("--no-cache")
        .status()
        .unwrap();
    assert_eq!(st.code(), Some(3), "an unstable scenario must be refused");
    // ... and stopped by the guard when forced.
    let st = Command::new(bin())
        .arg("run")
        .arg(&scn)
        .arg("--out")
        .arg(&rrd)
        .args(["--force", "--no-cache"])
        .status()
        .unwrap();
    assert_eq!(st.code(), Some(4));
    let s = summary(&rrd);
    assert_eq!(s["status"], "blown_up");
    let why = s["stop_reason"].as_str().unwrap();
    let named = [
        "overlap",
        "non-finite",
        "energy",
        "went through the wall",
        "closed gate",
    ];
    assert!(
        why.contains("step") && named.iter().any(|n| why.contains(n)),
        "{why}"
    );
    if python_rerun() {
        verify(&rrd);
    }
}

#[test]
fn check_reports_numbers_and_refuses_unstable() {
    let dir = scratch("check");
    let scn = dir.join("tiny.toml");
    std::fs::write(&scn, TINY).unwrap();
    let o = Command::new(bin()).arg("check").arg(&scn).output().unwrap();
    assert!(o.status.success());
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("STABLE") && text.contains("t_c/dt") && text.contains("mass"),
        "{text}"
    );
    std::fs::write(
        &scn,
        TINY.replace(
            "duration_s = 0.05",
            "duration_s = 0.05\nintegrator = \"paper_central_difference\"",
        ),
    )
    .unwrap();
    let o = Command::new(bin()).arg("check").arg(&scn).output().unwrap();
    assert_eq!(o.status.code(), Some(3));
    assert!(String::from_utf8_lossy(&o.stdout).contains("UNSTABLE"));
    std::fs::write(
        &scn,
        TINY.replace("outlet_width_m = 0.03", "outlet_width_m = 0.3"),
    )
    .unwrap();
    let o = Command::new(bin()).arg("check").arg(&scn).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("silo.outlet_width_m"));
}

#[test]
fn cached_fill_and_saved_state_continue_the_run_exactly() {
    let dir = scratch("cache");
    let scn = dir.join("tiny.toml");
    // 0.15 s of discharge: beans reach the removal line after about 0.1 s.
    std::fs::write(&scn, TINY.replace("duration_s = 0.05", "duration_s = 0.15")).unwrap();
    let cache = dir.join("cache");
    let run = |out: &str, extra: &[&str]| {
        let rrd = dir.join(out);
        let st = Command::new(bin())
            .arg("run")
            .arg(&scn)
            .arg("--out")
            .arg(&rrd)
            .arg("--cache-dir")
            .arg(&cache)
            .args(extra)
            .status()
            .unwrap();
        assert!(st.success());
        summary(&rrd)
    };
    let first = run("a.rrd", &[]);
    assert_eq!(first["started_from"], "scenario");
    assert_eq!(
        std::fs::read_dir(&cache).unwrap().count(),
        1,
        "the settled fill is cached"
    );
    let second = run("b.rrd", &[]);
    assert!(
        second["started_from"]
            .as_str()
            .unwrap()
            .starts_with("cached settled fill"),
        "{}",
        second["started_from"]
    );
    // The same discharge from the cached state, to the particle.
    assert!(first["discharged"].as_u64().unwrap() > 0);
    assert_eq!(first["discharged"], second["discharged"]);
    assert_eq!(first["discharge_series"], second["discharge_series"]);
    assert_eq!(first["wall_segments"], second["wall_segments"]);
    // Save mid-way, resume, and end where the uninterrupted run ended.
    let state = dir.join("mid.state.json");
    let st = state.to_str().unwrap();
    let _half = run("c.rrd", &["--duration", "0.07", "--save-state", st]);
    let resumed = run("d.rrd", &["--resume", st]);
    assert!(resumed["started_from"]
        .as_str()
        .unwrap()
        .starts_with("resumed"));
    assert_eq!(resumed["discharged"], first["discharged"]);
    assert_eq!(resumed["particles_final"], first["particles_final"]);
    assert_eq!(resumed["wall_segments"], first["wall_segments"]);
}

/// The live view: a run streamed with `--connect` to a real `rerun` process (a gRPC server
/// that saves what it receives, `rerun --port P --save FILE`) delivers every entity and row
/// the run's own `.rrd` holds.
#[test]
fn connect_streams_to_a_live_rerun_what_the_file_holds() {
    if !python_rerun() {
        return;
    }
    let dir = scratch("live");
    let scn = dir.join("tiny.toml");
    std::fs::write(&scn, TINY).unwrap();
    let (rrd, live) = (dir.join("tiny.rrd"), dir.join("live.rrd"));
    // A free port, released for the server.
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let mut server = Command::new("rerun")
        .args(["--port", &port.to_string(), "--save"])
        .arg(&live)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("rerun on the PATH (pip install rerun-sdk==0.36.3)");
    let t0 = std::time::Instant::now();
    while std::net::TcpStream::connect(("127.0.0.1", port)).is_err() {
        assert!(
            t0.elapsed().as_secs() < 30,
            "rerun did not listen on {port}"
        );
        std::thread::sleep(std::time::Duration::from_millis(100));
    }
    let st = Command::new(bin())
        .arg("run")
        .arg(&scn)
        .arg("--out")
        .arg(&rrd)
        .args(["--threads", "1", "--no-cache", "--connect"])
        .arg(format!("rerun+http://127.0.0.1:{port}/proxy"))
        .status()
        .unwrap();
    assert!(st.success());
    // The run has flushed its stream; give the server a moment, then stop it. `rerun` on the
    // PATH is a Python wrapper that waits for the viewer binary it starts: the binary gets
    // SIGTERM (Ctrl-C's SIGINT is ignored in every process that a shell starts in the
    // background, `.ci/run &`, and the server then never stopped), and the wrapper returns
    // once the binary has closed its file.
    std::thread::sleep(std::time::Duration::from_secs(1));
    let children = std::fs::read_to_string(format!("/proc/{0}/task/{0}/children", server.id()))
        .unwrap_or_default();
    let pids: Vec<i32> = children
        .split_whitespace()
        .filter_map(|p| p.parse().ok())
        .collect();
    for pid in if pids.is_empty() {
        vec![server.id() as i32]
    } else {
        pids
    } {
        // SAFETY: a plain signal to the server we started, or to the binary it started.
        unsafe { libc::kill(pid, libc::SIGTERM) };
    }
    let _ = server.wait();
    let (file, streamed) = (read_back(&rrd), read_back(&live));
    assert!(
        file["entities"]["/silo/particles"].as_u64().unwrap() >= 11,
        "{file}"
    );
    assert_eq!(
        streamed["entities"], file["entities"],
        "the live stream lacks rows the file has"
    );
    assert_eq!(streamed["last_points"], file["last_points"]);
}

/// The teaching scene's default layout: the force-network, outlet close-up and overlap views
/// exist, the close-up's visual bounds frame the outlet (3 widths either side, 0.75 below to 3.5
/// above), the time follows the newest data, and the recording carries what those views draw:
/// contact lines with the largest force, resting beans, the arch, and a marker where it formed.
#[test]
fn teaching_views_frame_the_outlet_and_mark_the_arch() {
    if !python_rerun() {
        return;
    }
    let dir = scratch("views");
    let rrd = dir.join("teach.rrd");
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/clog_teaching.toml");
    // The arch forms at 0.45 s and is confirmed after 1 s without discharge.
    let st = Command::new(bin())
        .args(["run", scene, "--threads", "1", "--duration", "1.6", "--out"])
        .arg(&rrd)
        .status()
        .unwrap();
    assert!(st.success());
    verify(&rrd);
    let v = read_views(&rrd);
    let views = v["views"].as_array().unwrap();
    let named = |p: &str| {
        views
            .iter()
            .find(|w| w["name"].as_str().is_some_and(|n| n.starts_with(p)))
            .unwrap_or_else(|| panic!("no view named {p}...: {views:?}"))
    };
    named("force network");
    named("overlaps");
    let close = named("outlet close-up");
    let (w, cx) = (0.026, 0.06); // outlet width and centre of the 0.12 m silo (m)
    let x = close["bounds"]["x_range"].as_array().unwrap();
    let y = close["bounds"]["y_range"].as_array().unwrap();
    let f = |a: &serde_json::Value| a.as_f64().unwrap();
    assert!((0.5 * (f(&x[0]) + f(&x[1])) - cx).abs() < 1e-6, "{x:?}");
    assert!((f(&x[1]) - f(&x[0]) - 6.0 * w).abs() < 1e-6, "{x:?}");
    assert!((f(&y[1]) - f(&y[0]) - 4.25 * w).abs() < 1e-6, "{y:?}");
    let s = summary(&rrd);
    let arch = &s["arch_events"][0];
    assert!(arch["t_formed"].as_f64().unwrap() < 1.0, "{s}");
    let n_arch = arch["n_particles"].as_u64().unwrap();
    assert!(n_arch >= 3, "{arch}");
    let e = &v["entities"];
    for ent in [
        "/silo/contacts",
        "/silo/outlet/resting",
        "/silo/arch/particles",
        "/plots/max_contact_force",
    ] {
        assert!(e[ent].as_u64().unwrap_or(0) > 0, "{ent} missing: {e}");
    }
    // One static style row and one marker at the formation.
    assert_eq!(e["/plots/discharged/arch_formed"].as_u64(), Some(2), "{e}");
    assert_eq!(e["/plots/discharged/arch_broken"].as_u64(), Some(1), "{e}");
    let tp = &v["panels"]["time_panel"];
    assert_eq!(tp["play_state"][0].as_u64(), Some(3), "time follows: {tp}"); // Following
    assert_eq!(tp["timeline"][0].as_str(), Some("sim_time"), "{tp}");
}

/// A 3-D silo's default layout: the 3-D view, the mid-plane slice view and the plots; the
/// recording holds the slice's beans, their spin marks and the walls' cuts.
#[test]
fn a_3d_silo_gets_its_mid_plane_slice() {
    if !python_rerun() {
        return;
    }
    let dir = scratch("slice");
    let rrd = dir.join("s3.rrd");
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/silo3d_small.toml");
    let st = Command::new(bin())
        .args([
            "run",
            scene,
            "--threads",
            "1",
            "--duration",
            "0.02",
            "--out",
        ])
        .arg(&rrd)
        .arg("--cache-dir")
        .arg(dir.join("cache"))
        .status()
        .unwrap();
    assert!(st.success());
    verify(&rrd);
    let v = read_views(&rrd);
    let classes: Vec<(&str, &str)> = v["views"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|w| Some((w["name"].as_str()?, w["class"].as_str()?)))
        .collect();
    assert!(classes.contains(&("silo", "3D")), "{classes:?}");
    assert!(
        classes
            .iter()
            .any(|(n, c)| n.starts_with("mid-plane slice") && *c == "2D"),
        "{classes:?}"
    );
    let e = &v["entities"];
    for ent in [
        "/slice/particles",
        "/slice/spin",
        "/slice/walls",
        "/silo/particles",
    ] {
        assert!(e[ent].as_u64().unwrap_or(0) > 0, "{ent} missing: {e}");
    }
}
