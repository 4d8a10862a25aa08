//! The local pool: at most `--jobs` runs at once, each a child process of this binary.
//!
//! Points already done are skipped; points that failed before are reported and run again
//! only with `--retry-failed`. A progress line on stderr follows every finished point (done
//! and failed counts, its wall time, an ETA from the throughput so far). Ctrl-C or SIGTERM
//! stops the pool: no new run starts, each running one gets one SIGTERM (it stops after its
//! step and closes its files) and its point stays pending; a second Ctrl-C kills them.
//! A lock file keeps two pools off the same sweep folder.

use super::expand::Sweep;
use super::point::{self, PointState, RunOpts, Running};
use super::SweepArgs;
use std::collections::VecDeque;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

static SIGNALS: AtomicUsize = AtomicUsize::new(0);

/// Seconds as text: "42 s", "3 min 02 s", "1 h 05 min".
pub fn fmt_secs(s: f64) -> String {
    let s = s.max(0.0);
    if s < 60.0 {
        format!("{s:.1} s")
    } else if s < 3600.0 {
        format!("{} min {:02} s", (s / 60.0) as u64, (s % 60.0) as u64)
    } else {
        format!(
            "{} h {:02} min",
            (s / 3600.0) as u64,
            ((s % 3600.0) / 60.0) as u64
        )
    }
}

/// Keeps a second pool off the sweep's folder while this one runs (a file with its pid,
/// taken over when that process is gone).
pub struct Lock(PathBuf);

impl Lock {
    /// Takes the lock of the sweep's folder `dir` (made if missing).
    pub fn take(dir: &Path) -> Result<Lock, String> {
        std::fs::create_dir_all(dir)
            .map_err(|e| format!("cannot create {}: {e}; choose another --out", dir.display()))?;
        let path = dir.join("sweep.lock");
        if let Ok(text) = std::fs::read_to_string(&path) {
            if let Ok(pid) = text.trim().parse::<i32>() {
                // SAFETY: kill(2) with signal 0 only asks whether the process exists.
                let alive = pid > 0 && unsafe { libc::kill(pid, 0) } == 0;
                if alive && pid != std::process::id() as i32 {
                    return Err(format!(
                        "another `siloflow sweep` (pid {pid}) is running this sweep in {}; wait \
                         for it to end or stop it, or remove {} if that process is not a sweep",
                        dir.display(),
                        path.display()
                    ));
                }
            }
        }
        std::fs::write(&path, format!("{}\n", std::process::id()))
            .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        Ok(Lock(path))
    }
}

impl Drop for Lock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

/// Runs the sweep written in `dir` on this machine (the caller holds its [`Lock`]); returns
/// the exit code.
pub fn run(sweep: &Sweep, dir: &Path, args: &SweepArgs) -> i32 {
    let name = &sweep.spec.name;
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let jobs = args.jobs.unwrap_or(cores).max(1);
    let threads = args.threads.unwrap_or((cores / jobs).max(1)).max(1);
    let exe = match std::env::current_exe() {
        Ok(e) => e,
        Err(e) => {
            eprintln!("error: cannot find this program's path to start the runs: {e}");
            return 1;
        }
    };
    let opts = RunOpts {
        exe,
        threads,
        keep_recording: sweep.spec.keep_recording,
        cache_dir: dir.join("cache"),
    };
    let total = sweep.points.len();
    let (mut done, mut failed_before) = (0, Vec::new());
    let mut queue = VecDeque::new();
    for p in &sweep.points {
        match point::state(&dir.join(p.dir_name())) {
            PointState::Done => done += 1,
            PointState::Failed(why) if !args.retry_failed => failed_before.push((p.index, why)),
            _ => queue.push_back(p.index),
        }
    }
    eprintln!(
        "[sweep {name}] {total} point(s) in {}: {done} done before (skipped), {} failed before{}, \
         {} to run on {jobs} worker(s) x {threads} thread(s)",
        dir.display(),
        failed_before.len(),
        if failed_before.is_empty() || args.retry_failed {
            ""
        } else {
            " (not retried: pass --retry-failed)"
        },
        queue.len()
    );
    for (i, why) in &failed_before {
        eprintln!(
            "[sweep {name}] point-{i:04} failed before ({}): {why}",
            sweep.label(&sweep.points[*i])
        );
    }
    let _ = ctrlc::set_handler(|| {
        SIGNALS.fetch_add(1, Ordering::SeqCst);
    });
    let t0 = Instant::now();
    let mut running: Vec<(usize, Running)> = Vec::new();
    let mut failed_now: Vec<(usize, String)> = Vec::new();
    let (mut finished_now, mut signalled, mut interrupted) = (0usize, 0usize, 0usize);
    loop {
        let sigs = SIGNALS.load(Ordering::SeqCst);
        if sigs > signalled {
            if signalled == 0 {
                eprintln!(
                    "[sweep {name}] interrupted: stopping {} run(s) (SIGTERM); their points run \
                     again next time; interrupt again to kill them",
                    running.len()
                );
                running
                    .iter()
                    .for_each(|(_, r)| point::signal(r, libc::SIGTERM));
            } else {
                eprintln!("[sweep {name}] second interrupt: killing the runs");
                running
                    .iter()
                    .for_each(|(_, r)| point::signal(r, libc::SIGKILL));
            }
            signalled = sigs;
        }
        while signalled == 0 && running.len() < jobs {
            let Some(i) = queue.pop_front() else { break };
            let pd = dir.join(sweep.points[i].dir_name());
            match point::start(&pd, &opts) {
                Ok(r) => running.push((i, r)),
                Err(e) => {
                    eprintln!("[sweep {name}] point-{i:04} could not start: {e}");
                    failed_now.push((i, e));
                }
            }
        }
        if running.is_empty() && (queue.is_empty() || signalled > 0) {
            break;
        }
        let mut k = 0;
        while k < running.len() {
            let exit = match running[k].1.child.try_wait() {
                Ok(Some(st)) => st,
                Ok(None) => {
                    k += 1;
                    continue;
                }
                Err(e) => {
                    eprintln!("warning: waiting for a run: {e}");
                    k += 1;
                    continue;
                }
            };
            let (idx, r) = running.swap_remove(k);
            let out = point::finish(r, exit, signalled > 0, &opts);
            finished_now += 1;
            let what = match &out.state {
                PointState::Done => {
                    done += 1;
                    "done".to_string()
                }
                PointState::Failed(why) => {
                    failed_now.push((idx, why.clone()));
                    format!("FAILED ({why})")
                }
                PointState::Pending => {
                    interrupted += 1;
                    "interrupted".to_string()
                }
            };
            let remaining = queue.len() + running.len();
            let eta = if signalled > 0 {
                "stopping".to_string()
            } else if remaining == 0 {
                "ETA 0 s".to_string()
            } else {
                let per = t0.elapsed().as_secs_f64() / finished_now as f64;
                format!("ETA {}", fmt_secs(per * remaining as f64))
            };
            eprintln!(
                "[sweep {name}] {done}/{total} done, {} failed, {} running | point-{idx:04} {what} \
                 in {} ({}) | {eta}",
                failed_before.len() + failed_now.len(),
                running.len(),
                fmt_secs(out.wall_s),
                sweep.label(&sweep.points[idx])
            );
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let failed = failed_before.len() + failed_now.len();
    eprintln!(
        "[sweep {name}] {done}/{total} done, {failed} failed{} after {}; the table: siloflow \
         collect {}",
        if signalled > 0 {
            format!(", {} interrupted or not started", total - done - failed)
        } else {
            String::new()
        },
        fmt_secs(t0.elapsed().as_secs_f64()),
        dir.display()
    );
    for (i, why) in &failed_now {
        eprintln!(
            "[sweep {name}] failed: point-{i:04} ({}): {why}; see {}",
            sweep.label(&sweep.points[*i]),
            dir.join(sweep.points[*i].dir_name())
                .join("log.txt")
                .display()
        );
    }
    if signalled > 0 || interrupted > 0 {
        130
    } else if failed > 0 {
        1
    } else {
        0
    }
}
