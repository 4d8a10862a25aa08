//! Sweeps end to end through the binary: the local pool and collect (CSV, Parquet, SVG), a
//! resume after an interrupt, a failed point retried only when asked, a point run as a Slurm
//! task runs it (with a stand-in `sbatch`; tests/slurm/run.sh runs a real Slurm), and a 3-D
//! sweep read and run on the 3-D engine.

extern crate siloflow2d as siloflow;

use arrow_array::{Array, BooleanArray, Float64Array, Int64Array, StringArray};
use arrow_schema::DataType;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant, SystemTime};

fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_siloflow")
}

/// A 40-bean silo; `extra` is appended.
fn tiny(duration: f64, extra: &str) -> String {
    format!(
        r#"name = "tiny"
[time]
dt_s = 5.2711e-6
duration_s = {duration}
[silo]
width_m = 0.1
height_m = 0.2
hopper_angle_deg = 45
outlet_width_m = 0.04
[particles]
density_kg_m3 = 1033
seed = 1
classes = [{{ diameter_m = 0.006, count = 20 }}, {{ diameter_m = 0.0075, count = 20 }}]
[particles.fill]
method = "lattice"
settle_s = 0.01
[materials.particle_particle]
damping = {{ restitution = 0.5 }}
[materials.particle_wall]
damping = {{ restitution = 0.5 }}
{extra}"#
    )
}

/// A fresh folder with the base scenario and the sweep file in it; returns the sweep file.
fn setup(name: &str, scenario: &str, sweep: &str) -> (PathBuf, PathBuf) {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("sweep_runs")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("base.toml"), scenario).unwrap();
    let file = dir.join("sweep.toml");
    std::fs::write(
        &file,
        format!("name = \"{name}\"\nscenario = \"base.toml\"\n{sweep}"),
    )
    .unwrap();
    (file, dir)
}

fn sweep(file: &Path, dir: &Path, extra: &[&str]) -> Output {
    Command::new(bin())
        .arg("sweep")
        .arg(file)
        .arg("--out")
        .arg(dir.join("out"))
        .args(extra)
        .output()
        .unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn mtime(p: &Path) -> SystemTime {
    std::fs::metadata(p).unwrap().modified().unwrap()
}

fn status(pd: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(pd.join("status.json")).unwrap()).unwrap()
}

/// A parquet column's cell as the CSV writes it.
fn cell(a: &dyn Array, r: usize) -> String {
    if a.is_null(r) {
        return String::new();
    }
    let any = a.as_any();
    match a.data_type() {
        DataType::Int64 => any
            .downcast_ref::<Int64Array>()
            .unwrap()
            .value(r)
            .to_string(),
        DataType::Float64 => any
            .downcast_ref::<Float64Array>()
            .unwrap()
            .value(r)
            .to_string(),
        DataType::Boolean => any
            .downcast_ref::<BooleanArray>()
            .unwrap()
            .value(r)
            .to_string(),
        DataType::Utf8 => any
            .downcast_ref::<StringArray>()
            .unwrap()
            .value(r)
            .to_string(),
        t => panic!("unexpected column type {t}"),
    }
}

#[test]
fn local_pool_runs_four_points_and_collects_csv_parquet_and_a_plot() {
    let (file, dir) = setup(
        "pool4",
        &tiny(0.1, ""),
        "[axes]\n\"silo.outlet_width_m\" = [0.04, 0.05]\n\"particles.seed\" = [1, 2]\n\
         [output]\nkeys = [\"status\", \"discharged\", \"sim_time_s\", \"arch_count\", \"clogged\", \
         \"mean_flow_rate_kg_s\"]\n",
    );
    let o = sweep(&file, &dir, &["--jobs", "2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(err.contains("on 2 worker(s) x 1 thread(s)"), "{err}");
    assert!(err.contains("4/4 done, 0 failed"), "{err}");
    assert!(err.contains("ETA"), "{err}");
    let sd = dir.join("out/pool4");
    for i in 0..4 {
        let pd = sd.join(format!("point-{i:04}"));
        for f in ["scenario.toml", "summary.json", "log.txt", "status.json"] {
            assert!(pd.join(f).is_file(), "{}/{f}", pd.display());
        }
        assert!(!pd.join("run.rrd").exists());
        assert_eq!(status(&pd)["state"], "done");
    }
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(sd.join("sweep.json")).unwrap()).unwrap();
    assert_eq!(
        manifest["points"][2]["values"],
        serde_json::json!([0.05, 1])
    );

    // The summary's keys are the ones the sweep file is checked against.
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(sd.join("point-0000/summary.json")).unwrap())
            .unwrap();
    let mut have: Vec<&str> = summary
        .as_object()
        .unwrap()
        .keys()
        .map(String::as_str)
        .collect();
    use siloflow::app::sweep::keys::{ARRAY_KEYS, LIST_KEYS, SCALAR_KEYS};
    let mut known: Vec<&str> = SCALAR_KEYS
        .iter()
        .copied()
        .chain(LIST_KEYS.iter().map(|(k, _)| *k))
        .chain(ARRAY_KEYS)
        .collect();
    have.sort_unstable();
    known.sort_unstable();
    assert_eq!(
        have, known,
        "src/app/sweep/keys.rs lists other keys than the summary has"
    );

    let (csv, pq, svg) = (sd.join("t.csv"), sd.join("t.parquet"), sd.join("p.svg"));
    let o = Command::new(bin())
        .arg("collect")
        .arg(&sd)
        .arg("--out")
        .arg(&csv)
        .arg("--out")
        .arg(&pq)
        .args(["--plot", "discharged", "--against", "silo.outlet_width_m"])
        .arg("--plot-out")
        .arg(&svg)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&csv).unwrap();
    let rows: Vec<Vec<&str>> = text.lines().map(|l| l.split(',').collect()).collect();
    assert_eq!(
        rows[0],
        [
            "point",
            "state",
            "silo.outlet_width_m",
            "particles.seed",
            "status",
            "discharged",
            "sim_time_s",
            "arch_count",
            "clogged",
            "mean_flow_rate_kg_s"
        ]
    );
    assert_eq!(rows.len(), 5);
    let axes: Vec<(&str, &str)> = rows[1..].iter().map(|r| (r[2], r[3])).collect();
    assert_eq!(
        axes,
        [("0.04", "1"), ("0.04", "2"), ("0.05", "1"), ("0.05", "2")]
    );
    for (i, r) in rows[1..].iter().enumerate() {
        assert_eq!(r.len(), rows[0].len());
        assert_eq!(
            (r[0], r[1], r[4]),
            (i.to_string().as_str(), "done", "completed")
        );
        assert!(
            r[5].parse::<u64>().unwrap() > 0,
            "nothing discharged: {r:?}"
        );
        assert_eq!(r[8], "false");
    }

    // The Parquet file holds the same table.
    let reader = ParquetRecordBatchReaderBuilder::try_new(std::fs::File::open(&pq).unwrap())
        .unwrap()
        .build()
        .unwrap();
    let batches: Vec<_> = reader.map(|b| b.unwrap()).collect();
    let b = &batches[0];
    assert_eq!(batches.iter().map(|b| b.num_rows()).sum::<usize>(), 4);
    let names: Vec<&str> = b
        .schema_ref()
        .fields()
        .iter()
        .map(|f| f.name().as_str())
        .collect();
    assert_eq!(names, rows[0]);
    assert_eq!(b.schema_ref().field(2).data_type(), &DataType::Float64);
    assert_eq!(b.schema_ref().field(3).data_type(), &DataType::Int64);
    assert_eq!(b.schema_ref().field(8).data_type(), &DataType::Boolean);
    for (c, col) in b.columns().iter().enumerate() {
        for (r, row) in rows[1..].iter().enumerate() {
            assert_eq!(cell(col.as_ref(), r), row[c], "column {} row {r}", names[c]);
        }
    }

    let svg = std::fs::read_to_string(&svg).unwrap();
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    assert_eq!(
        svg.matches("<circle").count(),
        4 + 2,
        "4 points and 2 legend marks"
    );
    assert!(svg.contains(">particles.seed</text>") && svg.contains(">2</text>"));
}

#[test]
fn an_interrupted_sweep_resumes_skipping_the_finished_points() {
    // Long enough points (the gate stays shut) that the interrupt lands in the second one.
    let (file, dir) = setup(
        "resume",
        &tiny(4.0, "[discharge]\nmode = \"closed\"\n"),
        "[axes]\n\"particles.seed\" = [1, 2, 3]\n",
    );
    let child = Command::new(bin())
        .arg("sweep")
        .arg(&file)
        .arg("--out")
        .arg(dir.join("out"))
        .args(["--jobs", "1", "--threads", "1"])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let sd = dir.join("out/resume");
    let first = sd.join("point-0000/summary.json");
    let t0 = Instant::now();
    while !first.exists() {
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "point 0 never ended"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    // SAFETY: kill(2) on our own child's pid.
    unsafe { libc::kill(child.id() as i32, libc::SIGINT) };
    let o = child.wait_with_output().unwrap();
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(130), "{err}");
    assert!(err.contains("interrupted"), "{err}");
    let first_time = mtime(&first);
    for i in 1..3 {
        let pd = sd.join(format!("point-{i:04}"));
        assert!(
            !pd.join("summary.json").exists(),
            "point {i} kept a summary"
        );
        if pd.join("status.json").exists() {
            assert_eq!(status(&pd)["state"], "interrupted", "point {i}");
        }
    }
    let o = sweep(&file, &dir, &["--jobs", "2"]);
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("1 done before (skipped)"), "{err}");
    assert!(err.contains("2 to run"), "{err}");
    assert_eq!(mtime(&first), first_time, "the finished point ran again");
    assert_eq!(status(&sd.join("point-0000"))["attempts"], 1);
    for i in 0..3 {
        assert_eq!(status(&sd.join(format!("point-{i:04}")))["state"], "done");
    }
    // Everything done: a third call runs nothing.
    let o = sweep(&file, &dir, &[]);
    assert!(stderr(&o).contains("3 done before (skipped)"));
    assert!(stderr(&o).contains("0 to run"));
}

#[test]
fn a_failed_point_is_reported_and_retried_only_with_retry_failed() {
    // dt = 1e-3 s is far above the stable step: `siloflow run` refuses the point (exit 3).
    let (file, dir) = setup(
        "failed",
        &tiny(0.02, ""),
        "[axes]\n\"time.dt_s\" = [5e-6, 1e-3]\n",
    );
    let o = sweep(&file, &dir, &[]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("point 1 (time.dt_s = 1e-3): the time step is unstable"));
    assert!(err.contains("point-0001 FAILED"), "{err}");
    assert!(
        err.contains("refusing to run an unstable scenario"),
        "{err}"
    );
    let sd = dir.join("out/failed");
    let (p0, p1) = (sd.join("point-0000"), sd.join("point-0001"));
    let done_time = mtime(&p0.join("summary.json"));
    assert_eq!(status(&p1)["state"], "failed");
    assert_eq!(status(&p1)["exit_code"], 3);
    assert_eq!(status(&p1)["attempts"], 1);

    let o = sweep(&file, &dir, &[]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("1 failed before (not retried: pass --retry-failed)"),
        "{err}"
    );
    assert!(err.contains("0 to run"), "{err}");
    assert_eq!(status(&p1)["attempts"], 1, "retried without --retry-failed");

    let o = sweep(&file, &dir, &["--retry-failed"]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("1 to run"), "{err}");
    assert_eq!(status(&p1)["attempts"], 2);
    assert_eq!(mtime(&p0.join("summary.json")), done_time);

    let o = Command::new(bin())
        .arg("collect")
        .arg(&sd)
        .args(["--out", "-"])
        .output()
        .unwrap();
    let csv = String::from_utf8_lossy(&o.stdout);
    let rows: Vec<&str> = csv.lines().collect();
    assert!(rows[1].starts_with("0,done,0.000005,completed,"), "{csv}");
    assert!(rows[2].starts_with("1,failed,0.001,,"), "{csv}");
}

#[test]
fn a_slurm_task_runs_its_point_and_the_job_script_asks_for_the_points_left() {
    let (file, dir) = setup(
        "task",
        &tiny(0.02, ""),
        "[axes]\n\"particles.seed\" = [1, 2, 3]\n",
    );
    let sd = dir.join("out/task");
    let o = sweep(
        &file,
        &dir,
        &["--slurm", "--dry-run", "--cpus-per-task", "2"],
    );
    let script = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!sd.exists(), "--dry-run wrote {}", sd.display());
    for want in [
        "#SBATCH --array=0-2\n",
        "#SBATCH --cpus-per-task=2\n",
        "/slurm/%A_%a.out\n",
        "/point-$(printf %04d \"$SLURM_ARRAY_TASK_ID\")",
        "sweep-task \"$POINT\" --threads \"${SLURM_CPUS_PER_TASK:-1}\"",
    ] {
        assert!(script.contains(want), "`{want}` not in:\n{script}");
    }

    // A stand-in sbatch: the submission writes the points and the script and prints the id.
    let fake = dir.join("fakebin");
    std::fs::create_dir_all(&fake).unwrap();
    let sbatch = fake.join("sbatch");
    std::fs::write(
        &sbatch,
        "#!/bin/sh\necho \"$@\" > \"$(dirname \"$0\")/args\"\necho '4242;cluster'\n",
    )
    .unwrap();
    use std::os::unix::fs::PermissionsExt as _;
    std::fs::set_permissions(&sbatch, std::fs::Permissions::from_mode(0o755)).unwrap();
    let path = format!("{}:{}", fake.display(), std::env::var("PATH").unwrap());
    let o = Command::new(bin())
        .arg("sweep")
        .arg(&file)
        .arg("--out")
        .arg(dir.join("out"))
        .args(["--slurm", "--jobs", "2"])
        .env("PATH", &path)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(String::from_utf8_lossy(&o.stdout).trim(), "4242");
    let args = std::fs::read_to_string(fake.join("args")).unwrap();
    assert!(args.starts_with("--parsable ") && args.trim_end().ends_with("sweep.sbatch"));
    let script = std::fs::read_to_string(sd.join("sweep.sbatch")).unwrap();
    assert!(script.contains("#SBATCH --array=0-2%2\n"), "{script}");
    assert!(sd.join("point-0002/scenario.toml").is_file());
    assert!(sd.join("slurm").is_dir());

    // What the array task with index 1 runs.
    let o = Command::new(bin())
        .arg("sweep-task")
        .arg(sd.join("point-0001"))
        .args(["--threads", "1"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(status(&sd.join("point-0001"))["state"], "done");
    assert!(sd.join("point-0001/summary.json").is_file());
    assert!(
        sd.join("cache").read_dir().unwrap().next().is_some(),
        "no cached fill"
    );
    // The task of a point done already does nothing; the script left asks for 0 and 2.
    let o = Command::new(bin())
        .arg("sweep-task")
        .arg(sd.join("point-0001"))
        .output()
        .unwrap();
    assert!(stderr(&o).contains("done already"));
    let o = sweep(&file, &dir, &["--slurm", "--dry-run"]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("#SBATCH --array=0,2\n"));
}

#[test]
fn a_3d_sweep_is_read_and_run_on_the_3d_engine() {
    // Two beans in free flight (no silo: a 3-D scene takes bodies).
    let base = r#"name = "pair3"
dimension = 3
[time]
dt_s = 1e-5
duration_s = 0.01
[materials.particle_particle]
damping = { restitution = 0.5 }
[materials.particle_wall]
damping = { restitution = 0.5 }
[[bodies]]
diameter_m = 0.006
position_m = [0.0, 0.0, 0.0]
[[bodies]]
diameter_m = 0.006
position_m = [0.01, 0.0, 0.0]
"#;
    let (file, dir) = setup(
        "three_d",
        base,
        "[axes]\n\"bodies.1.position_m\" = [[0.01, 0.0, 0.0], [0.02, 0.0, 0.0]]\n\
         [output]\nkeys = [\"dimension\", \"status\", \"particles_initial\"]\n",
    );
    let o = sweep(&file, &dir, &["--jobs", "2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("2/2 done, 0 failed"), "{}", stderr(&o));
    let o = Command::new(bin())
        .arg("collect")
        .arg(dir.join("out/three_d"))
        .args(["--out", "-"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = String::from_utf8_lossy(&o.stdout);
    let rows: Vec<&str> = csv.lines().collect();
    assert_eq!(rows.len(), 3, "{csv}");
    assert!(rows[1].ends_with(",3,completed,2"), "{csv}");
    assert!(rows[2].ends_with(",3,completed,2"), "{csv}");

    // The points are read by the 3-D engine before anything runs: overlapping beans refused.
    let (file, dir) = setup(
        "three_d_bad",
        base,
        "[axes]\n\"bodies.1.position_m\" = [[0.004, 0.0, 0.0]]\n",
    );
    let o = sweep(&file, &dir, &[]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("axes.bodies.1.position_m") && err.contains("point 0"),
        "{err}"
    );
    assert!(!dir.join("out/three_d_bad").exists());
}
