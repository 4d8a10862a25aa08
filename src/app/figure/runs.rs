//! The simulations behind the figures, kept for reuse: a run of a scenario to a list of times
//! is a chain of `siloflow run --resume` segments, each ending in a saved state at one of the
//! times, with its summary and its wall-pressure series beside it, under
//! `recordings/cache/figures/NAME/`. A figure asks for states at some times; the ones on disk
//! are reused, and a missing one is run on from the latest state before it (or from the
//! start, where the settled lattice fill is itself cached in `recordings/cache/`).
//!
//! Before it simulates, the figure prints how long it will take: the beans times the steps
//! over a conservative rate ([`RATE`]), then, after each segment, over the rate that segment
//! measured.

use crate::config::{FillMethod, Scenario};
use crate::io::snapshot::Message;
use crate::scene::{self, fill_cache_path, RunOptions, StartFrom, STATE_FORMAT};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::Instant;

/// Where settled lattice fills are cached (as `siloflow run` does).
pub const FILL_CACHE: &str = "recordings/cache";
/// Where the figures' runs are kept.
pub const RUNS: &str = "recordings/cache/figures";
/// Particle-steps per second assumed before a segment has measured its own: a conservative
/// figure for 2 shared cores (7,500 beans run at 2-4e7 there; docs/performance.md).
pub const RATE: f64 = 2.0e7;

static STOP: AtomicBool = AtomicBool::new(false);

/// A scenario (its TOML text, as the figure made it) whose runs are kept under `RUNS/key`.
#[derive(Clone, Debug)]
pub struct Run {
    /// Folder name under [`RUNS`]: the scenario's name, with `-quick` for a quick variant.
    pub key: String,
    /// The scenario text (written beside the states as `scenario.toml`, under a line that
    /// names the engine's version and state format).
    pub text: String,
    /// The scenario read from it.
    pub scn: Scenario,
}

/// One point of a wall's normal pressure series (Pa per segment), as the run sends it at each
/// output frame (the mean since the previous frame).
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct PressurePoint {
    /// Time (s).
    pub t: f64,
    /// Wall name.
    pub wall: String,
    /// Normal pressure per segment from the wall's lower end (Pa).
    pub normal_pa: Vec<f32>,
}

impl Run {
    /// A run of the scenario text `text`, kept under `key`.
    pub fn new(key: &str, text: String) -> Result<Run, String> {
        let scn = Scenario::from_str(&text, key).map_err(|e| format!("{key}: {e}"))?;
        Ok(Run {
            key: key.to_string(),
            text,
            scn,
        })
    }

    /// The folder of its states.
    pub fn dir(&self) -> PathBuf {
        Path::new(RUNS).join(&self.key)
    }

    /// The saved state at time `t` (s).
    pub fn state_path(&self, t: f64) -> PathBuf {
        self.dir().join(format!("t{t:08.3}.state.json"))
    }

    fn summary_path(&self, t: f64) -> PathBuf {
        self.dir().join(format!("t{t:08.3}.summary.json"))
    }

    fn pressure_path(&self, t: f64) -> PathBuf {
        self.dir().join(format!("t{t:08.3}.pressure.json"))
    }

    /// The beans the scenario starts with or fills to (an upper bound for a discharge).
    fn beans(&self) -> f64 {
        let fill: usize = self
            .scn
            .fill
            .iter()
            .flat_map(|f| &f.classes)
            .map(|c| c.count)
            .sum();
        (fill + self.scn.bodies.len()) as f64
    }

    /// Particle-steps to run from the state at `from` (None: the start) to `to` (s), with the
    /// settling before t = 0 where the settled fill is not cached yet. A filling counts the
    /// beans in at each instant (its rate, capped at the total); a discharge counts all of
    /// them (an upper bound).
    fn cost(&self, from: Option<f64>, to: f64) -> f64 {
        let (n, a) = (self.beans(), from.unwrap_or(0.0));
        let Some(f) = &self.scn.fill else {
            return n * (to - a).max(0.0) / self.scn.dt;
        };
        let bean_s = match f.method {
            FillMethod::Lattice { settle_s, .. } => {
                let settle =
                    from.is_none() && !fill_cache_path(Path::new(FILL_CACHE), &self.scn).exists();
                n * ((to - a).max(0.0) + if settle { settle_s } else { 0.0 })
            }
            FillMethod::Inflow { rate_ml_s, .. } => {
                // Beans per second of the mix's mean volume; in at t: min(n, q t), integrated.
                let m = self.scn.mass_model;
                let v: f64 = f
                    .classes
                    .iter()
                    .map(|c| c.count as f64 * m.volume(0.5 * c.diameter))
                    .sum();
                let q = rate_ml_s * 1e-6 * n / v;
                let bean_seconds_by = |t: f64| {
                    let full = n / q;
                    if t <= full {
                        q * t * t / 2.0
                    } else {
                        n * full / 2.0 + n * (t - full)
                    }
                };
                bean_seconds_by(to) - bean_seconds_by(a)
            }
            FillMethod::State { .. } => n * (to - a).max(0.0),
        };
        bean_s / self.scn.dt
    }

    /// The segments still to run to have a state at each of `times`: (from, to), each from
    /// the latest kept (or planned) state before it.
    fn missing(&self, times: &[f64]) -> Vec<(Option<f64>, f64)> {
        self.forget_if_stale();
        let mut ts: Vec<f64> = times.to_vec();
        ts.sort_by(f64::total_cmp);
        ts.dedup();
        let mut have = self.kept_times();
        let mut out = Vec::new();
        for t in ts {
            if self.has(t) {
                continue;
            }
            let from = have
                .iter()
                .copied()
                .filter(|&k| k < t)
                .fold(None, |m: Option<f64>, k| Some(m.map_or(k, |m| m.max(k))));
            out.push((from, t));
            have.push(t);
        }
        out
    }

    /// The times of the states kept whole (state, summary and pressure series), in order.
    fn kept_times(&self) -> Vec<f64> {
        let mut ts: Vec<f64> = std::fs::read_dir(self.dir())
            .into_iter()
            .flatten()
            .flatten()
            .filter_map(|e| {
                let name = e.file_name().into_string().ok()?;
                name.strip_prefix('t')?
                    .strip_suffix(".state.json")?
                    .parse()
                    .ok()
            })
            .filter(|&t| self.has(t))
            .collect();
        ts.sort_by(f64::total_cmp);
        ts
    }

    /// Whether the state, summary and pressure series at `t` are all on disk.
    fn has(&self, t: f64) -> bool {
        self.state_path(t).is_file()
            && self.summary_path(t).is_file()
            && self.pressure_path(t).is_file()
    }

    /// What the kept `scenario.toml` holds: a line naming the engine's version and state
    /// format, then the scenario text.
    fn kept_text(&self) -> String {
        format!(
            "# Kept by siloflow {} ({STATE_FORMAT}) for `siloflow figure`.\n{}",
            env!("CARGO_PKG_VERSION"),
            self.text
        )
    }

    /// Removes the kept runs when they were made from another scenario text, by another
    /// version of the engine or in another state format.
    fn forget_if_stale(&self) {
        let file = self.dir().join("scenario.toml");
        if std::fs::read_to_string(&file).is_ok_and(|t| t != self.kept_text()) {
            eprintln!(
                "siloflow: {} changed: its kept runs are dropped",
                file.display()
            );
            let _ = std::fs::remove_dir_all(self.dir());
        }
    }

    /// The summary (JSON) of the segment that ended at `t`.
    pub fn summary(&self, t: f64) -> Result<serde_json::Value, String> {
        let p = self.summary_path(t);
        let text =
            std::fs::read_to_string(&p).map_err(|e| format!("cannot read {}: {e}", p.display()))?;
        serde_json::from_str(&text).map_err(|e| format!("{}: {e}", p.display()))
    }

    /// The pressure series from the start to `to` (s): the kept segments' series joined. A
    /// frame that ends a segment early or starts one (a mean over a few steps, or none) is
    /// left out: each point kept is a mean over at least half an output frame.
    pub fn pressure(&self, to: f64) -> Result<Vec<PressurePoint>, String> {
        let mut raw: Vec<PressurePoint> = Vec::new();
        for t in self.kept_times().into_iter().filter(|&t| t <= to + 1e-9) {
            let p = self.pressure_path(t);
            let text = std::fs::read_to_string(&p)
                .map_err(|e| format!("cannot read {}: {e}", p.display()))?;
            let seg: Vec<PressurePoint> =
                serde_json::from_str(&text).map_err(|e| format!("{}: {e}", p.display()))?;
            let after = raw.last().map_or(f64::NEG_INFINITY, |q| q.t);
            raw.extend(seg.into_iter().filter(|q| q.t > after));
        }
        let half_frame = 0.5 / self.scn.frame_rate;
        let mut last: std::collections::HashMap<String, f64> = Default::default();
        let mut out = Vec::new();
        for q in raw {
            let prev = last.insert(q.wall.clone(), q.t);
            if prev.is_none_or(|p| q.t - p >= half_frame) {
                out.push(q);
            }
        }
        Ok(out)
    }
}

/// Runs what is missing for every (run, times), printing the time it will take first; returns
/// the wall-clock seconds spent simulating (0 when all was on disk).
pub fn ensure(jobs: &[(&Run, Vec<f64>)], threads: usize) -> Result<f64, String> {
    let todo: Vec<(&Run, Option<f64>, f64)> = jobs
        .iter()
        .flat_map(|(r, ts)| r.missing(ts).into_iter().map(move |(a, b)| (*r, a, b)))
        .collect();
    if todo.is_empty() {
        return Ok(0.0);
    }
    let mut left: f64 = todo.iter().map(|(r, a, b)| r.cost(*a, *b)).sum();
    let varied = todo
        .iter()
        .any(|(r, _, _)| r.scn.discharge == crate::config::DischargeMode::Varied);
    eprintln!(
        "siloflow: {} run segment(s) to simulate, {:.2e} particle-steps: at most about {} at a \
         conservative {RATE:.0e} particle-steps/s{}",
        todo.len(),
        left,
        minutes(left / RATE),
        if varied {
            " (a varied discharge counts all its beans to the end, and stops when the silo is \
             empty: often much sooner)"
        } else {
            ""
        }
    );
    let start = Instant::now();
    for (i, (run, from, to)) in todo.iter().enumerate() {
        let cost = run.cost(*from, *to);
        let t0 = Instant::now();
        segment(run, *from, *to, threads)?;
        left -= cost;
        let rate = cost / t0.elapsed().as_secs_f64().max(1e-3);
        if i + 1 < todo.len() {
            eprintln!(
                "siloflow: {} to {} s done in {:.0} s; about {} left at the {rate:.1e} particle-steps/s measured",
                run.key,
                to,
                t0.elapsed().as_secs_f64(),
                minutes(left / rate)
            );
        }
    }
    Ok(start.elapsed().as_secs_f64())
}

fn minutes(s: f64) -> String {
    if s < 90.0 {
        format!("{s:.0} s")
    } else {
        format!("{:.0} min", s / 60.0)
    }
}

/// Runs one segment, `from` (a kept state's time, or None: the start) to `to` (s), and keeps
/// its state, summary and pressure series.
fn segment(run: &Run, from: Option<f64>, to: f64, threads: usize) -> Result<(), String> {
    let dir = run.dir();
    std::fs::create_dir_all(&dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    std::fs::write(dir.join("scenario.toml"), run.kept_text())
        .map_err(|e| format!("cannot write {}: {e}", dir.display()))?;
    eprintln!(
        "siloflow: {}: {} to t = {to} s",
        run.key,
        from.map_or("from the start".to_string(), |t| format!("from t = {t} s"))
    );
    let (tx, rx) = crossbeam_channel::bounded::<Message>(16);
    // The pressure frames are kept; the rest is drained so the run never waits.
    let collect = std::thread::spawn(move || {
        let mut series = Vec::new();
        for m in rx.iter() {
            if let Message::Pressure { t, walls } = m {
                series.extend(walls.into_iter().map(|w| PressurePoint {
                    t,
                    wall: w.wall,
                    normal_pa: w.normal_pa,
                }));
            }
        }
        series
    });
    // The state is written under a temporary name and renamed when whole, so a run stopped
    // while writing leaves no state that looks kept.
    let tmp = run.state_path(to).with_extension("tmp");
    let start = StartFrom {
        resume: from.map(|t| run.state_path(t)),
        cache_dir: Some(PathBuf::from(FILL_CACHE)),
        save_state: Some(tmp.clone()),
    };
    let opts = RunOptions {
        duration: Some(to),
        threads,
        stop: &STOP,
        progress: true,
        max_overlap_ratio: 0.5,
    };
    let summary = scene::run(&run.scn, &opts, &start, &tx);
    drop(tx);
    let series = collect
        .join()
        .map_err(|_| "the pressure collector panicked".to_string())?;
    let summary = summary?;
    if summary.status != "completed" {
        return Err(format!(
            "the run of {} to {to} s stopped: {}",
            run.key,
            summary.stop_reason.unwrap_or(summary.status)
        ));
    }
    std::fs::write(run.summary_path(to), json(&summary))
        .and_then(|_| std::fs::write(run.pressure_path(to), json(&series)))
        .and_then(|_| std::fs::rename(&tmp, run.state_path(to)))
        .map_err(|e| format!("cannot keep the run in {}: {e}", dir.display()))
}

/// Pretty JSON, as the run summaries are written.
fn json<T: serde::Serialize>(v: &T) -> String {
    serde_json::to_string_pretty(v).unwrap_or_default() + "\n"
}
