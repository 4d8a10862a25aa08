//! One point's run: a child process of this binary, `siloflow run POINT/scenario.toml --out
//! POINT/run.rrd --threads T --cache-dir CACHE`, and what its end means for the point.
//!
//! State on disk, per point folder:
//! - `summary.json`: the run's summary, moved there from `run.summary.json` when the run ended
//!   by itself. The point is *done* when it says `completed`, *failed* when it says otherwise
//!   (the blow-up guard stopped it).
//! - `status.json`: the last attempt (state, attempts so far, exit code, wall time, message).
//!   A run that exited with an error and no summary (refused as unstable, bad state file)
//!   leaves the point *failed* here. An interrupted run (SIGTERM, Ctrl-C, exit 130) leaves it
//!   *pending*: its summary is not kept, and the point runs again next time.
//! - `log.txt`: the runs' stdout and stderr, one block per attempt.
//! - `run.rrd`: the recording, deleted when the run ended unless the sweep keeps recordings
//!   (the summary still names it: it is the run's own).

use serde::{Deserialize, Serialize};
use std::fs::OpenOptions;
use std::io::Write as _;
use std::os::unix::process::{CommandExt as _, ExitStatusExt as _};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::Instant;

/// Where a point stands.
#[derive(Debug, Clone, PartialEq)]
pub enum PointState {
    /// Its summary says completed.
    Done,
    /// Its last run failed; why.
    Failed(String),
    /// Not run yet, or interrupted.
    Pending,
}

/// `status.json`: the point's last attempt.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Status {
    /// "running", "done", "failed" or "interrupted".
    pub state: String,
    /// Runs started for this point so far.
    pub attempts: u32,
    /// The run's exit code (none if a signal ended it).
    pub exit_code: Option<i32>,
    /// Wall time of the attempt (s).
    pub wall_time_s: Option<f64>,
    /// Why it failed or stopped.
    pub message: Option<String>,
}

impl Status {
    /// Reads a point's status (the default when there is none).
    pub fn read(pd: &Path) -> Status {
        std::fs::read_to_string(pd.join("status.json"))
            .ok()
            .and_then(|s| serde_json::from_str(&s).ok())
            .unwrap_or_default()
    }

    fn write(&self, pd: &Path) -> Result<(), String> {
        let js = serde_json::to_string_pretty(self).map_err(|e| e.to_string())?;
        super::layout::write_atomic(&pd.join("status.json"), &(js + "\n"))
    }
}

/// Reads a point's summary, if it has one.
pub fn summary(pd: &Path) -> Option<serde_json::Value> {
    let text = std::fs::read_to_string(pd.join("summary.json")).ok()?;
    serde_json::from_str(&text).ok()
}

/// Where the point in folder `pd` stands.
pub fn state(pd: &Path) -> PointState {
    if pd.join("summary.json").exists() {
        let Some(s) = summary(pd) else {
            return PointState::Failed("summary.json cannot be read".into());
        };
        let status = s.get("status").and_then(|v| v.as_str()).unwrap_or("?");
        if status == "completed" {
            return PointState::Done;
        }
        let why = s.get("stop_reason").and_then(|v| v.as_str()).unwrap_or("");
        return PointState::Failed(format!("the run ended {status}: {why}"));
    }
    let st = Status::read(pd);
    if st.state == "failed" {
        PointState::Failed(st.message.unwrap_or_else(|| "failed".into()))
    } else {
        PointState::Pending
    }
}

/// How a point's runs are made.
#[derive(Debug, Clone)]
pub struct RunOpts {
    /// The siloflow binary.
    pub exe: PathBuf,
    /// Threads per run.
    pub threads: usize,
    /// Keep `run.rrd`.
    pub keep_recording: bool,
    /// Settled fills cache.
    pub cache_dir: PathBuf,
}

/// A point whose run is under way.
#[derive(Debug)]
pub struct Running {
    /// The point's folder.
    pub dir: PathBuf,
    /// The run.
    pub child: Child,
    /// When it started.
    pub started: Instant,
    attempts: u32,
}

/// How a run ended, for the point.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// The point's state now.
    pub state: PointState,
    /// True when the run was interrupted (the point stays pending).
    pub interrupted: bool,
    /// Wall time of the run (s).
    pub wall_s: f64,
}

/// Starts the run of the point in `pd` (a previous result of it is cleared first).
pub fn start(pd: &Path, opts: &RunOpts) -> Result<Running, String> {
    let attempts = Status::read(pd).attempts + 1;
    for stale in ["summary.json", "run.summary.json", "run.rrd"] {
        let _ = std::fs::remove_file(pd.join(stale));
    }
    Status {
        state: "running".into(),
        attempts,
        ..Status::default()
    }
    .write(pd)?;
    let log_path = pd.join("log.txt");
    let mut log = OpenOptions::new()
        .create(true)
        .append(true)
        .open(&log_path)
        .map_err(|e| format!("cannot open {}: {e}", log_path.display()))?;
    let mut cmd = Command::new(&opts.exe);
    cmd.arg("run")
        .arg(pd.join("scenario.toml"))
        .arg("--out")
        .arg(pd.join("run.rrd"))
        .arg("--threads")
        .arg(opts.threads.to_string())
        .arg("--cache-dir")
        .arg(&opts.cache_dir);
    let _ = writeln!(log, "=== siloflow sweep: attempt {attempts}: {cmd:?}");
    let err_log = log
        .try_clone()
        .map_err(|e| format!("cannot open {}: {e}", log_path.display()))?;
    // Its own process group: a Ctrl-C at the terminal reaches the pool only, which then
    // sends each run one SIGTERM (a second signal would make the run exit at once). And a
    // SIGTERM when this process dies without stopping it (killed), so no run is left behind;
    // the kernel sends that once per thread of this process as each exits, so such a run may
    // exit at once, unclosed: its point was left "running" and runs again next time.
    cmd.stdin(Stdio::null())
        .stdout(log)
        .stderr(err_log)
        .process_group(0);
    // SAFETY: prctl(2) is async-signal-safe; the closure allocates nothing and only sets a
    // flag of the new process before it executes the binary.
    unsafe {
        cmd.pre_exec(|| {
            libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM);
            Ok(())
        });
    }
    let child = cmd
        .spawn()
        .map_err(|e| format!("cannot start {}: {e}", opts.exe.display()))?;
    Ok(Running {
        dir: pd.to_path_buf(),
        child,
        started: Instant::now(),
        attempts,
    })
}

/// Sends a signal to a run.
pub fn signal(r: &Running, sig: i32) {
    if let Ok(pid) = i32::try_from(r.child.id()) {
        // SAFETY: kill(2) on the pid of a child this process has not reaped yet.
        unsafe {
            libc::kill(pid, sig);
        }
    }
}

fn last_error(log: &Path) -> String {
    let text = std::fs::read_to_string(log).unwrap_or_default();
    let block = text.rsplit("=== siloflow sweep:").next().unwrap_or("");
    let lines: Vec<&str> = block.lines().filter(|l| !l.trim().is_empty()).collect();
    lines
        .iter()
        .rev()
        .find(|l| l.starts_with("error:"))
        .or(lines.last())
        .map_or(String::new(), |l| l.trim().to_string())
}

/// Records how the run ended. `stopped`: this process asked it to stop.
pub fn finish(r: Running, exit: ExitStatus, stopped: bool, opts: &RunOpts) -> Outcome {
    let pd = &r.dir;
    let wall_s = r.started.elapsed().as_secs_f64();
    let code = exit.code();
    let sig = exit.signal();
    let interrupted = stopped
        || code == Some(130)
        || matches!(sig, Some(s) if s == libc::SIGTERM || s == libc::SIGINT);
    let run_summary = pd.join("run.summary.json");
    let mut status = Status {
        attempts: r.attempts,
        exit_code: code,
        wall_time_s: Some(wall_s),
        ..Status::default()
    };
    let how = match (code, sig) {
        (Some(c), _) => format!("exit code {c}"),
        (None, Some(s)) => format!("signal {s}"),
        (None, None) => "unknown exit".into(),
    };
    let state = if interrupted {
        let _ = std::fs::remove_file(&run_summary);
        status.state = "interrupted".into();
        status.message = Some(format!("interrupted ({how}); it runs again next time"));
        PointState::Pending
    } else if run_summary.exists() {
        match std::fs::rename(&run_summary, pd.join("summary.json")) {
            Ok(()) => state(pd),
            Err(e) => PointState::Failed(format!("cannot keep the summary: {e}")),
        }
    } else {
        PointState::Failed(format!(
            "{how} without a summary: {}",
            last_error(&pd.join("log.txt"))
        ))
    };
    match &state {
        PointState::Done => status.state = "done".into(),
        PointState::Failed(m) => {
            status.state = "failed".into();
            status.message = Some(m.clone());
        }
        PointState::Pending => {}
    }
    if !opts.keep_recording {
        let _ = std::fs::remove_file(pd.join("run.rrd"));
    }
    if let Err(e) = status.write(pd) {
        eprintln!("warning: {e}");
    }
    if let Ok(mut log) = OpenOptions::new().append(true).open(pd.join("log.txt")) {
        let _ = writeln!(
            log,
            "=== siloflow sweep: {} after {wall_s:.1} s ({how})",
            status.state
        );
    }
    Outcome {
        state,
        interrupted,
        wall_s,
    }
}
