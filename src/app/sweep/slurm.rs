//! Slurm: the sweep as one job array, a task per point, submitted with `sbatch --parsable`.
//!
//! `OUT/NAME/sweep.sbatch` asks for `--array=` the points still to run (all of them the first
//! time: `0-(N-1)`; `%J` caps the tasks running at once when `--jobs J` is given) and runs, in
//! each task, `siloflow sweep-task OUT/NAME/point-$(printf %04d $SLURM_ARRAY_TASK_ID)` from
//! the folder the sweep was submitted from. That runs the point exactly as the local pool does
//! (same files, same states); each task's own output goes to `OUT/NAME/slurm/JOB_TASK.out`.
//! With `--wait` the submitter polls `squeue` until no task is left, then prints each task's
//! state from `scontrol show job` (no accounting needed) beside the point's own state.
//! The binary and the sweep folder must be on a file system the compute nodes share.

use super::expand::Sweep;
use super::point::{self, PointState, RunOpts};
use super::{SweepArgs, TaskArgs};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

static SIGNALS: AtomicUsize = AtomicUsize::new(0);

/// A string as one single-quoted shell word.
fn sh(s: &str) -> String {
    format!("'{}'", s.replace('\'', r"'\''"))
}

/// Indices as a Slurm array spec: `0-3,7,9-10`.
pub fn array_spec(indices: &[usize]) -> String {
    let mut out: Vec<String> = Vec::new();
    let mut i = 0;
    while i < indices.len() {
        let mut j = i;
        while j + 1 < indices.len() && indices[j + 1] == indices[j] + 1 {
            j += 1;
        }
        out.push(if i == j {
            indices[i].to_string()
        } else {
            format!("{}-{}", indices[i], indices[j])
        });
        i = j + 1;
    }
    out.join(",")
}

fn absolute(p: &Path) -> Result<PathBuf, String> {
    std::path::absolute(p).map_err(|e| format!("cannot make {} absolute: {e}", p.display()))
}

/// The points a submission runs: the pending ones, and the failed ones with --retry-failed.
fn to_run(sweep: &Sweep, dir: &Path, retry_failed: bool) -> (Vec<usize>, Vec<(usize, String)>) {
    let (mut run, mut failed) = (Vec::new(), Vec::new());
    for p in &sweep.points {
        match point::state(&dir.join(p.dir_name())) {
            PointState::Done => {}
            PointState::Failed(why) if !retry_failed => failed.push((p.index, why)),
            _ => run.push(p.index),
        }
    }
    (run, failed)
}

fn script_for(
    sweep: &Sweep,
    dir: &Path,
    indices: &[usize],
    args: &SweepArgs,
) -> Result<String, String> {
    let dir = absolute(dir)?;
    let cwd = std::env::current_dir().map_err(|e| format!("cannot read the folder: {e}"))?;
    let exe = std::env::current_exe()
        .map_err(|e| format!("cannot find this program's path for the job script: {e}"))?;
    let d = dir.display().to_string();
    let mut s = format!(
        "#!/bin/bash\n# siloflow sweep \"{}\": {} point(s) of {}, one array task per point.\n\
         # Written by `siloflow sweep {} --slurm`; the points' results land in {d}/point-NNNN/.\n",
        sweep.spec.name,
        sweep.points.len(),
        sweep.spec.scenario.display(),
        sweep.spec.file.display()
    );
    let mut array = array_spec(indices);
    if let Some(j) = args.jobs {
        let _ = write!(array, "%{j}");
    }
    let _ = writeln!(s, "#SBATCH --job-name=siloflow-{}", sweep.spec.name);
    let _ = writeln!(s, "#SBATCH --array={array}");
    let _ = writeln!(s, "#SBATCH --ntasks=1");
    let _ = writeln!(s, "#SBATCH --cpus-per-task={}", args.cpus_per_task.max(1));
    let _ = writeln!(s, "#SBATCH --output={d}/slurm/%A_%a.out");
    let _ = writeln!(s, "#SBATCH --chdir={}", cwd.display());
    if let Some(p) = &args.partition {
        let _ = writeln!(s, "#SBATCH --partition={p}");
    }
    if let Some(t) = &args.time {
        let _ = writeln!(s, "#SBATCH --time={t}");
    }
    let _ = writeln!(
        s,
        "set -eu\nPOINT={}/point-$(printf %04d \"$SLURM_ARRAY_TASK_ID\")\n\
         exec {} sweep-task \"$POINT\" --threads \"${{SLURM_CPUS_PER_TASK:-1}}\" --cache-dir {}{}",
        sh(&d),
        sh(&exe.display().to_string()),
        sh(&format!("{d}/cache")),
        if sweep.spec.keep_recording {
            " --keep-recording"
        } else {
            ""
        }
    );
    Ok(s)
}

/// The job script `--dry-run --slurm` prints (every point not yet done).
pub fn script(sweep: &Sweep, dir: &Path, args: &SweepArgs) -> Result<String, String> {
    let (run, _) = to_run(sweep, dir, args.retry_failed);
    script_for(sweep, dir, &run, args)
}

/// Writes the job script, submits it and, with --wait, follows it; returns the exit code.
pub fn submit(sweep: &Sweep, dir: &Path, args: &SweepArgs) -> i32 {
    let name = &sweep.spec.name;
    let (run, failed) = to_run(sweep, dir, args.retry_failed);
    for (i, why) in &failed {
        eprintln!(
            "[sweep {name}] point-{i:04} failed before ({}): {why}; not submitted (pass \
             --retry-failed)",
            sweep.label(&sweep.points[*i])
        );
    }
    if run.is_empty() {
        eprintln!(
            "[sweep {name}] nothing to submit: {} of {} point(s) done; the table: siloflow \
             collect {}",
            sweep.points.len() - failed.len(),
            sweep.points.len(),
            dir.display()
        );
        return if failed.is_empty() { 0 } else { 1 };
    }
    let script_path = dir.join("sweep.sbatch");
    let written = std::fs::create_dir_all(dir.join("slurm"))
        .map_err(|e| format!("cannot create {}/slurm: {e}", dir.display()))
        .and_then(|_| script_for(sweep, dir, &run, args))
        .and_then(|s| {
            std::fs::write(&script_path, s)
                .map_err(|e| format!("cannot write {}: {e}", script_path.display()))
        });
    if let Err(e) = written {
        eprintln!("error: {e}");
        return 1;
    }
    let out = match Command::new("sbatch")
        .arg("--parsable")
        .arg(&script_path)
        .output()
    {
        Ok(o) => o,
        Err(e) => {
            eprintln!(
                "error: cannot run sbatch ({e}): --slurm needs Slurm's commands on the PATH; \
                 the job script is written at {}, submit it with `sbatch {}` where Slurm is",
                script_path.display(),
                script_path.display()
            );
            return 1;
        }
    };
    if !out.status.success() {
        eprintln!(
            "error: sbatch refused {}: {}; fix the options (--partition, --time, \
             --cpus-per-task) or the cluster's limits (an array index must be below its \
             MaxArraySize)",
            script_path.display(),
            String::from_utf8_lossy(&out.stderr).trim()
        );
        return 1;
    }
    let stdout = String::from_utf8_lossy(&out.stdout);
    // `JOBID` or `JOBID;CLUSTER`, on the last line (a site's sbatch may print notes before it).
    let job = stdout
        .lines()
        .rfind(|l| !l.trim().is_empty())
        .and_then(|l| l.trim().split(';').next())
        .unwrap_or("")
        .to_string();
    if job.is_empty() {
        eprintln!(
            "error: sbatch --parsable printed no job id for {}; look with `squeue -u $USER`",
            script_path.display()
        );
        return 1;
    }
    println!("{job}");
    eprintln!(
        "[sweep {name}] submitted job {job}: array {} ({} point(s)); follow it with `squeue -j \
         {job}`; the table: siloflow collect {}",
        array_spec(&run),
        run.len(),
        dir.display()
    );
    let _ = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(dir.join("slurm").join("jobs.txt"))
        .and_then(|mut f| {
            use std::io::Write as _;
            writeln!(f, "{job} {}", array_spec(&run))
        });
    if args.wait {
        wait(sweep, dir, &job, &run, args.poll_s)
    } else {
        0
    }
}

/// The tasks of `job` still in the queue, with their states (`squeue -r`).
fn queued(job: &str) -> Result<Vec<String>, String> {
    let o = Command::new("squeue")
        .args(["-h", "-r", "-j", job, "-o", "%i %T"])
        .output()
        .map_err(|e| format!("cannot run squeue: {e}"))?;
    let err = String::from_utf8_lossy(&o.stderr);
    if !o.status.success() {
        if err.contains("Invalid job id") {
            return Ok(Vec::new());
        }
        return Err(format!("squeue failed: {}", err.trim()));
    }
    Ok(String::from_utf8_lossy(&o.stdout)
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| l.split_whitespace().nth(1).unwrap_or("?").to_string())
        .collect())
}

/// Each task's state and exit code from `scontrol -o show job`, by array index.
fn task_states(job: &str) -> BTreeMap<usize, String> {
    let mut m = BTreeMap::new();
    let Ok(o) = Command::new("scontrol")
        .args(["-o", "show", "job", job])
        .output()
    else {
        return m;
    };
    for line in String::from_utf8_lossy(&o.stdout).lines() {
        let field = |k: &str| {
            line.split_whitespace()
                .find_map(|w| w.strip_prefix(k).map(str::to_string))
        };
        if let (Some(i), Some(st)) = (
            field("ArrayTaskId=").and_then(|s| s.parse().ok()),
            field("JobState="),
        ) {
            let code = field("ExitCode=").unwrap_or_default();
            m.insert(i, format!("{st} (exit {code})"));
        }
    }
    m
}

fn wait(sweep: &Sweep, dir: &Path, job: &str, run: &[usize], poll_s: f64) -> i32 {
    let name = &sweep.spec.name;
    let _ = ctrlc::set_handler(|| {
        SIGNALS.fetch_add(1, Ordering::SeqCst);
    });
    let t0 = Instant::now();
    let (mut last, mut errors) = (String::new(), 0);
    loop {
        if SIGNALS.load(Ordering::SeqCst) > 0 {
            eprintln!(
                "[sweep {name}] stopped waiting; job {job} keeps running (`scancel {job}` stops \
                 it)"
            );
            return 130;
        }
        let states = match queued(job) {
            Ok(s) => {
                errors = 0;
                s
            }
            Err(e) => {
                errors += 1;
                if errors >= 5 {
                    eprintln!("error: {e}; job {job} may still run: look with `squeue -j {job}`");
                    return 1;
                }
                eprintln!("warning: {e}; trying again");
                std::thread::sleep(Duration::from_secs_f64(poll_s.max(0.2)));
                continue;
            }
        };
        if states.is_empty() {
            break;
        }
        let mut counts: BTreeMap<&str, usize> = BTreeMap::new();
        for s in &states {
            *counts.entry(s.as_str()).or_default() += 1;
        }
        let done = run
            .iter()
            .filter(|&&i| point::state(&dir.join(sweep.points[i].dir_name())) == PointState::Done)
            .count();
        let line = format!(
            "job {job}: {} in the queue; points {done}/{} done",
            counts
                .iter()
                .map(|(k, v)| format!("{v} {}", k.to_lowercase()))
                .collect::<Vec<_>>()
                .join(", "),
            run.len()
        );
        if line != last {
            eprintln!(
                "[sweep {name}] {line} ({})",
                super::pool::fmt_secs(t0.elapsed().as_secs_f64())
            );
            last = line;
        }
        std::thread::sleep(Duration::from_secs_f64(poll_s.max(0.2)));
    }
    let slurm = task_states(job);
    let mut bad = 0;
    eprintln!(
        "[sweep {name}] job {job} ended after {}:",
        super::pool::fmt_secs(t0.elapsed().as_secs_f64())
    );
    for &i in run {
        let st = point::state(&dir.join(sweep.points[i].dir_name()));
        let ps = match &st {
            PointState::Done => "done".to_string(),
            PointState::Failed(why) => format!("failed: {why}"),
            PointState::Pending => "not done (interrupted or never ran)".to_string(),
        };
        if st != PointState::Done {
            bad += 1;
        }
        println!(
            "task {job}_{i}\t{}\tpoint-{i:04} {ps}",
            slurm
                .get(&i)
                .map_or("(no longer known to slurmctld)", String::as_str)
        );
    }
    if bad == 0 {
        eprintln!(
            "[sweep {name}] every point done; the table: siloflow collect {}",
            dir.display()
        );
        0
    } else {
        eprintln!("[sweep {name}] {bad} point(s) not done; see their log.txt and the task output in {}/slurm", dir.display());
        1
    }
}

/// `siloflow sweep-task POINT`: one point, run as the pool runs it; returns the exit code.
pub fn task(args: &TaskArgs) -> i32 {
    let pd = &args.point;
    if !pd.join("scenario.toml").is_file() {
        eprintln!(
            "error: {} has no scenario.toml; give a point folder written by `siloflow sweep` \
             (OUT/NAME/point-NNNN)",
            pd.display()
        );
        return 2;
    }
    if point::state(pd) == PointState::Done {
        eprintln!(
            "siloflow sweep-task: {} is done already; skipped",
            pd.display()
        );
        return 0;
    }
    let exe = match std::env::current_exe() {
        Ok(e) => e,
        Err(e) => {
            eprintln!("error: cannot find this program's path to start the run: {e}");
            return 1;
        }
    };
    let opts = RunOpts {
        exe,
        threads: args.threads.max(1),
        keep_recording: args.keep_recording,
        cache_dir: args
            .cache_dir
            .clone()
            .unwrap_or_else(|| pd.parent().unwrap_or(Path::new(".")).join("cache")),
    };
    let _ = ctrlc::set_handler(|| {
        SIGNALS.fetch_add(1, Ordering::SeqCst);
    });
    let mut r = match point::start(pd, &opts) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            return 1;
        }
    };
    eprintln!(
        "siloflow sweep-task: {} on {} thread(s)",
        pd.display(),
        opts.threads
    );
    // Slurm signals every process of the task, the run included; the run is told here only
    // when it did not hear it (then this process alone was signalled).
    let mut signalled_at: Option<Instant> = None;
    let mut forwarded = false;
    let exit = loop {
        match r.child.try_wait() {
            Ok(Some(st)) => break st,
            Ok(None) => {}
            Err(e) => {
                eprintln!("error: waiting for the run: {e}");
                return 1;
            }
        }
        if SIGNALS.load(Ordering::SeqCst) > 0 {
            let at = *signalled_at.get_or_insert_with(Instant::now);
            if !forwarded && at.elapsed() > Duration::from_secs(10) {
                point::signal(&r, libc::SIGTERM);
                forwarded = true;
            }
        }
        std::thread::sleep(Duration::from_millis(100));
    };
    let out = point::finish(r, exit, signalled_at.is_some(), &opts);
    let (what, code) = match &out.state {
        PointState::Done => ("done".to_string(), 0),
        PointState::Failed(why) => (format!("FAILED: {why}"), 1),
        PointState::Pending => ("interrupted; it runs again next time".to_string(), 130),
    };
    eprintln!(
        "siloflow sweep-task: {} {what} after {}",
        pd.display(),
        super::pool::fmt_secs(out.wall_s)
    );
    code
}
