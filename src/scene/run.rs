//! Running a scene: the step loop with its frames, guard checks and progress, and the summary.

use super::frame::frame;
use super::saved::{fill_cache_path, SavedState};
use super::{setup, Scene};
use crate::config::DischargeMode;
use crate::config::{Fill, FillMethod, Scenario};
use crate::contact::Damping;
use crate::engine::particles::MassModel;
use crate::io::snapshot::{Message, SceneInfo, WallGeom};
use crate::io::summary::{DischargePoint, Summary};
use crate::math::{project, Real, DIM};
use crate::measure::arch::ArchChange;
use crate::measure::flow::steady_flow_rate;
use crate::measure::pressure::SegmentSummary;
use crate::scene::guard::Guard;
use crate::scene::process::WARNING;
use crossbeam_channel::Sender;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// How a run is driven from outside.
pub struct RunOptions<'a> {
    /// Override of the scenario's duration (s).
    pub duration: Option<Real>,
    /// Threads of the rayon pool.
    pub threads: usize,
    /// Set to stop the run cleanly (Ctrl-C, SIGTERM).
    pub stop: &'a AtomicBool,
    /// Print progress to stderr.
    pub progress: bool,
    /// Largest overlap / radius the guard accepts before it stops the run.
    pub max_overlap_ratio: Real,
}

/// Why a run stopped early.
#[derive(Debug, Clone, PartialEq)]
pub enum Stop {
    /// Asked to stop.
    Interrupted,
    /// The guard found a non-finite value or a runaway overlap.
    BlowUp(String),
}

fn damping_name(d: &Damping) -> String {
    match d {
        Damping::Eta(e) => format!("eta = {e} N s/m (absolute)"),
        Damping::Gamma(g) => format!("gamma = {g} 1/s (mass-scaled, eta = gamma m*)"),
        Damping::Restitution(e) => format!("restitution e = {e}"),
    }
}

/// Saves the settled fill to the cache once the scene reaches t = 0.
fn save_cache(scene: &mut Scene, need: &mut Option<PathBuf>, scn: &Scenario) {
    if need.is_none() || scene.world.time < -0.5 * scn.dt {
        return;
    }
    let path = need.take().unwrap();
    let saved = std::fs::create_dir_all(path.parent().unwrap_or(Path::new(".")))
        .map_err(|e| e.to_string())
        .and_then(|_| scene.save_state(&scn.name).write(&path));
    match saved {
        Ok(()) => scene.log.events.push((
            scene.world.time,
            format!("settled fill cached in {}", path.display()),
        )),
        Err(e) => eprintln!("warning: could not cache the settled fill: {e}"),
    }
}

/// Where a run starts from, besides the scenario itself.
#[derive(Clone, Debug, Default)]
pub struct StartFrom {
    /// Resume from this saved state.
    pub resume: Option<std::path::PathBuf>,
    /// Cache settled lattice fills here (and reuse them).
    pub cache_dir: Option<std::path::PathBuf>,
    /// Save the final state here.
    pub save_state: Option<std::path::PathBuf>,
}

/// Runs a scenario, sending messages to `tx`. Returns the summary (its `status` says how it
/// ended), or an error when a state to start from cannot be used.
pub fn run(
    scn: &Scenario,
    opts: &RunOptions,
    start: &StartFrom,
    tx: &Sender<Message>,
) -> Result<Summary, String> {
    let (mut scene, started_from, need_cache) = start_scene(scn, start)?;
    scene.world.set_threads(opts.threads);
    let _ = tx.send(Message::Scene(scene_info(&scene, scn)));
    let mut lp = Loop::new(&scene, scn, opts, tx, need_cache);
    let end = lp.steps(&mut scene);
    // (A stop by a signal can come after a step that left its last pass due.)
    scene.world.complete_kick();
    if !end.stopped() {
        save_cache(&mut scene, &mut lp.need_cache, scn);
    }
    let wall_time = lp.start_time.elapsed().as_secs_f64();
    let (status, reason) = lp.status(&scene, &end);
    if !scene.world.steps.is_multiple_of(lp.frame_every) && !end.stopped() {
        let _ = lp.send_frame(&mut scene);
    }
    let mut state_saved = None;
    if let Some(path) = &start.save_state {
        match scene.save_state(&scn.name).write(path) {
            Ok(()) => state_saved = Some(path.display().to_string()),
            Err(e) => eprintln!("error: {e}"),
        }
    }
    let mut summary = summarise(&scene, scn, &lp, wall_time);
    summary.threads = opts.threads.max(1);
    summary.status = status;
    summary.stop_reason = reason;
    summary.started_from = started_from;
    summary.state_saved = state_saved;
    Ok(summary)
}

/// The scene at its start: set up from the scenario, then from a state fill, a state to resume
/// or the settled-fill cache. Returns it with a line saying where it started from and the
/// cache file to write once it reaches t = 0, if any.
fn start_scene(
    scn: &Scenario,
    start: &StartFrom,
) -> Result<(Scene, String, Option<PathBuf>), String> {
    let mut scene = setup(scn);
    let mut started_from = "scenario".to_string();
    let mut need_cache = None;
    if let Some(Fill {
        method: FillMethod::State { path },
        ..
    }) = &scn.fill
    {
        scene.start_from_state(SavedState::read(path)?, scn)?;
        started_from = format!("state {}", path.display());
    }
    if let Some(path) = &start.resume {
        scene.load_state(SavedState::read(path)?)?;
        started_from = format!("resumed from {}", path.display());
    } else if let (
        Some(dir),
        Some(Fill {
            method: FillMethod::Lattice { .. },
            ..
        }),
    ) = (&start.cache_dir, &scn.fill)
    {
        let path = fill_cache_path(dir, scn);
        if path.exists() {
            match SavedState::read(&path).and_then(|s| scene.load_state(s)) {
                Ok(()) => started_from = format!("cached settled fill {}", path.display()),
                Err(e) => {
                    eprintln!("warning: ignoring the cached fill ({e}); settling again");
                    scene = setup(scn);
                    need_cache = Some(path);
                }
            }
        } else {
            need_cache = Some(path);
        }
    }
    Ok((scene, started_from, need_cache))
}

/// The scene's first message: its walls, classes and measured walls.
fn scene_info(scene: &Scene, scn: &Scenario) -> SceneInfo {
    let walls = &scene.world.walls.list;
    SceneInfo {
        scenario: scn.name.clone(),
        dimension: DIM,
        description: format!(
            "{}{}",
            scn.description,
            scn.figure
                .as_ref()
                .map(|f| format!(" ({f})"))
                .unwrap_or_default()
        ),
        walls: walls
            .iter()
            .map(|wl| WallGeom {
                name: wl.name.clone(),
                points: wl.outline().iter().map(project).collect(),
                triangles: wl
                    .triangles()
                    .iter()
                    .map(|t| t.each_ref().map(project))
                    .collect(),
            })
            .collect(),
        class_diameters: scn.class_diameters().iter().map(|&d| d as f32).collect(),
        pressure_walls: scene
            .pressure
            .as_ref()
            .map(|p| p.walls.iter().map(|&w| walls[w].name.clone()).collect())
            .unwrap_or_default(),
        pressure_segments: scene.pressure.as_ref().map_or(0, |p| p.segments),
        strata: scn.strata_layer_m.is_some() || scn.strata_fill_period_s.is_some(),
        arch: scene.arch.is_some(),
        outlet: super::frame::outlet_view(scene),
        force_network: scn.force_network,
        overlap_mark_ratio: scn.overlap_mark_ratio.map(|r| r as f32),
    }
}

/// How the step loop ended.
enum End {
    /// At the end time.
    Time,
    /// A varied discharge emptied the silo.
    Empty,
    /// An arch held for `[arch] stop_when_held_s`.
    Clogged,
    /// Stopped early.
    Stopped(Stop),
}

impl End {
    /// Whether the run was stopped early (by a signal or the guard).
    fn stopped(&self) -> bool {
        matches!(self, End::Stopped(_))
    }
}

/// The step loop's state: what it sends, checks and counts.
struct Loop<'a> {
    scn: &'a Scenario,
    opts: &'a RunOptions<'a>,
    tx: &'a Sender<Message>,
    need_cache: Option<PathBuf>,
    frame_every: u64,
    /// Steps between guard checks: at every frame and every 200 steps between frames (a
    /// blow-up can fly apart within a frame).
    guard_every: u64,
    total_steps: u64,
    steps0: u64,
    /// One guard with one energy history.
    watch: Guard,
    series: Vec<DischargePoint>,
    frames: u64,
    particle_steps: f64,
    sent_events: usize,
    n0: usize,
    start_time: Instant,
    last_progress: Instant,
}

impl<'a> Loop<'a> {
    fn new(
        scene: &Scene,
        scn: &'a Scenario,
        opts: &'a RunOptions<'a>,
        tx: &'a Sender<Message>,
        need_cache: Option<PathBuf>,
    ) -> Self {
        let frame_every = ((1.0 / (scn.frame_rate * scn.dt)).round() as u64).max(1);
        let t_end = opts.duration.unwrap_or(scn.duration);
        let steps_left = ((t_end - scene.world.time) / scn.dt).round().max(0.0) as u64;
        let series = vec![DischargePoint {
            // A cached fill starts within a step of t = 0.
            t_s: if scene.world.time.abs() < scn.dt {
                0.0
            } else {
                scene.world.time.max(0.0)
            },
            count: scene.log.discharged,
            mass_kg: scene.log.discharged_mass,
        }];
        Loop {
            scn,
            opts,
            tx,
            need_cache,
            frame_every,
            guard_every: frame_every.min(200),
            total_steps: scene.world.steps + steps_left,
            steps0: scene.world.steps,
            watch: Guard::new(opts.max_overlap_ratio),
            series,
            frames: 0,
            particle_steps: 0.0,
            sent_events: scene.log.events.len(),
            n0: scene.world.particles.len(),
            start_time: Instant::now(),
            last_progress: Instant::now(),
        }
    }

    /// Steps until the end time, a stop, or an emptied silo.
    fn steps(&mut self, scene: &mut Scene) -> End {
        if let Some(reason) = self.send_frame(scene) {
            return End::Stopped(Stop::BlowUp(reason));
        }
        let stop = |reason| End::Stopped(Stop::BlowUp(reason));
        while scene.world.steps < self.total_steps {
            if self.opts.stop.load(Ordering::Relaxed) {
                return End::Stopped(Stop::Interrupted);
            }
            save_cache(scene, &mut self.need_cache, self.scn);
            self.advance(scene);
            let steps = scene.world.steps;
            let at_guard = steps.is_multiple_of(self.guard_every);
            let at_frame = steps.is_multiple_of(self.frame_every);
            if at_guard || at_frame {
                scene.sweep_boundaries();
            }
            self.send_events(scene);
            if at_guard && !at_frame {
                let scan = scene.world.overlap_and_elastic_energy();
                if let Some(reason) = self.watch.check(scene, scan) {
                    return stop(reason);
                }
            }
            if at_frame {
                if scene.world.time >= 0.0 {
                    self.series.push(DischargePoint {
                        t_s: scene.world.time,
                        count: scene.log.discharged,
                        mass_kg: scene.log.discharged_mass,
                    });
                }
                if let Some(reason) = self.send_frame(scene) {
                    return stop(reason);
                }
            }
            if scene.world.particles.is_empty()
                && scene.log.discharged > 0
                && self.scn.discharge == DischargeMode::Varied
            {
                return End::Empty;
            }
            if at_frame
                && scene
                    .arch
                    .as_ref()
                    .is_some_and(|a| a.clogged_for_good(scene.world.time))
            {
                return End::Clogged;
            }
            self.progress(scene);
        }
        End::Time
    }

    /// One step, or the steps up to the next checked one in one go. The velocities after a step
    /// are read only where it is checked or recorded (or is the last): elsewhere its last pass
    /// (forces added up, second half-kick) is left to the next step's kick-drift.
    fn advance(&mut self, scene: &mut Scene) {
        let len = scene.world.particles.len() as f64;
        let now = scene.world.steps;
        let checked = [self.guard_every, self.frame_every]
            .iter()
            .map(|&e| (now / e + 1) * e)
            .fold(self.total_steps, u64::min);
        if checked <= now + 1 {
            scene.step();
            self.particle_steps += len;
        } else {
            let made = scene.steps_deferring_kick(checked - now - 1);
            self.particle_steps += len * made as f64;
        }
    }

    /// Sends the scene's new log events (a warning's text starts with [`WARNING`]).
    fn send_events(&mut self, scene: &Scene) {
        while self.sent_events < scene.log.events.len() {
            let (t, text) = scene.log.events[self.sent_events].clone();
            let level = if text.starts_with(WARNING) {
                "WARN"
            } else {
                "INFO"
            };
            let _ = self.tx.send(Message::Event { t, text, level });
            self.sent_events += 1;
        }
    }

    /// Sends a frame (and the arch's change, and the wall pressures) and runs the guard on it.
    /// Returns the guard's reason to stop, if any.
    fn send_frame(&mut self, scene: &mut Scene) -> Option<String> {
        if scene.world.time >= 0.0 {
            self.arch_event(scene);
        }
        // One scan gives the frame its largest overlap and the guard its elastic energy.
        let scan = scene.world.overlap_and_elastic_energy();
        let f = frame(scene, scan.0);
        let g = self.watch.check(scene, scan);
        let t = f.t;
        let _ = self.tx.send(Message::Frame(Box::new(f)));
        if let Some(pr) = scene.pressure.as_mut() {
            let walls = pr.take_frame(&scene.world);
            let _ = self.tx.send(Message::Pressure { t, walls });
        }
        self.frames += 1;
        g
    }

    /// Updates the arch detector and sends its formation or collapse as a warning event.
    fn arch_event(&mut self, scene: &mut Scene) {
        let (t, n) = (scene.world.time, scene.log.discharged);
        let Some(a) = scene.arch.as_mut() else {
            return;
        };
        let change = a.update(&scene.world.particles, t, n);
        if let Some(e) = a.events.last() {
            let (t, formed) = match change {
                ArchChange::Formed => (e.t_formed, true),
                ArchChange::Broken => (e.t_broken.unwrap_or(t), false),
                ArchChange::None => (t, false),
            };
            if change != ArchChange::None {
                let _ = self.tx.send(Message::Arch {
                    t,
                    formed,
                    discharged: n,
                });
            }
        }
        let text = match change {
            ArchChange::Formed => {
                let e = a.events.last().unwrap();
                format!(
                    "arch formed over the outlet: {} particles, span {:.4} m, {:.4} m high; flow stopped at t = {:.3} s",
                    e.n_particles, e.span_m, e.height_m, e.t_formed
                )
            }
            ArchChange::Broken => "arch broken: flow resumes".to_string(),
            ArchChange::None => return,
        };
        let _ = self.tx.send(Message::Event {
            t,
            text,
            level: "WARN",
        });
    }

    /// A progress line on stderr every 2 s of wall time, when asked.
    fn progress(&mut self, scene: &Scene) {
        if !self.opts.progress || self.last_progress.elapsed().as_secs_f64() <= 2.0 {
            return;
        }
        self.last_progress = Instant::now();
        let el = self.start_time.elapsed().as_secs_f64();
        let done = scene.world.steps - self.steps0;
        let rate = done as f64 / el;
        let eta = (self.total_steps - scene.world.steps) as f64 / rate;
        eprintln!(
            "  t = {:8.4} s  steps {:>9}/{}  {:7.0} steps/s  {} particles  {} out  ETA {:.0} s",
            scene.world.time,
            scene.world.steps,
            self.total_steps,
            rate,
            scene.world.particles.len(),
            scene.log.discharged,
            eta
        );
    }

    /// The run's status and reason; a blow-up is also sent as an error event.
    fn status(&self, scene: &Scene, end: &End) -> (String, Option<String>) {
        match end {
            End::Empty => (
                "completed".to_string(),
                Some("the silo is empty".to_string()),
            ),
            End::Clogged => (
                "completed".to_string(),
                Some(format!(
                    "clogged: an arch has held for [arch] stop_when_held_s = {} s",
                    self.scn
                        .arch
                        .and_then(|a| a.stop_when_held_s)
                        .unwrap_or(0.0)
                )),
            ),
            End::Time => ("completed".to_string(), None),
            End::Stopped(Stop::Interrupted) => (
                "interrupted".to_string(),
                Some("stopped by a signal (Ctrl-C or SIGTERM)".to_string()),
            ),
            End::Stopped(Stop::BlowUp(r)) => {
                let _ = self.tx.send(Message::Event {
                    t: scene.world.time,
                    text: format!("run stopped: {r}"),
                    level: "ERROR",
                });
                ("blown_up".to_string(), Some(r.clone()))
            }
        }
    }
}

/// The run's summary from the scene at its end: flow rate, wall pressures, arches and counts
/// (the caller fills in the status and where the run started from).
fn summarise(scene: &Scene, scn: &Scenario, lp: &Loop, wall_time: f64) -> Summary {
    let w = &scene.world;
    let settle = match &scn.fill {
        Some(Fill {
            method: FillMethod::Lattice { settle_s, .. },
            ..
        }) => *settle_s,
        _ => 0.0,
    };
    let lattice = matches!(
        scn.fill.as_ref().map(|f| &f.method),
        Some(FillMethod::Lattice { .. })
    );
    let n_at_open = if settle > 0.0 || lattice {
        lp.n0
    } else {
        w.particles.len() + scene.log.discharged
    };
    let flow = if scn.discharge == DischargeMode::Closed {
        None
    } else {
        steady_flow_rate(
            &lp.series,
            n_at_open,
            scn.discharge == DischargeMode::Constant,
        )
    };
    let segments = scene
        .pressure
        .as_ref()
        .map(|p| p.summary(w))
        .unwrap_or_default();
    let bottom: Vec<&SegmentSummary> = segments
        .iter()
        .filter(|s| s.wall.ends_with("hopper"))
        .collect();
    let bottom_mean = (!bottom.is_empty()).then(|| {
        bottom
            .iter()
            .map(|s| s.mean_normal_pressure_pa)
            .sum::<Real>()
            / bottom.len() as Real
    });
    Summary {
        scenario: scn.name.clone(),
        figure: scn.figure.clone(),
        dimension: DIM,
        integrator: scn.integrator.name().to_string(),
        dt: scn.dt,
        steps: w.steps,
        sim_time_s: w.time,
        settle_time_s: settle,
        wall_time_s: wall_time,
        particle_steps_per_s: lp.particle_steps / wall_time.max(1e-9),
        threads: 1,
        particles_initial: lp.n0,
        particles_final: w.particles.len() - w.particles.remove.iter().filter(|&&r| r).count(),
        discharged: scene.log.discharged,
        discharge_series: lp.series.clone(),
        discharge_mode: format!("{:?}", scn.discharge).to_lowercase(),
        mean_flow_rate_kg_s: flow.map(|f| f.0),
        mean_flow_rate_particles_s: flow.map(|f| f.1),
        flow_rate_window_s: flow.map(|f| [f.2, f.3]),
        inserted: scene.log.inserted,
        reinserted: scene.log.reinserted,
        lost: scene.log.lost,
        wall_segments: segments,
        arch_events: scene
            .arch
            .as_ref()
            .map(|a| a.events.clone())
            .unwrap_or_default(),
        bottom_wall_mean_normal_pressure_pa: bottom_mean,
        pressure_thickness_m: scn.pressure.as_ref().map(|p| p.thickness_m),
        pressure_window_s: scn
            .pressure
            .as_ref()
            .map(|p| [p.window.0, p.window.1.min(w.time)]),
        mass_model: match scn.mass_model {
            MassModel::Sphere => "sphere (m = 4/3 pi r^3 rho)".into(),
            MassModel::Disk { thickness_m } => format!("disk of thickness {thickness_m} m"),
        },
        damping: [damping_name(&scn.pp.damping), damping_name(&scn.pw.damping)],
        status: String::new(),
        stop_reason: None,
        started_from: String::new(),
        state_saved: None,
        neighbour_builds: w.nl.builds,
        frames: lp.frames,
        recording: None,
    }
}

/// The scene of a scenario at t = 0: from the settled-fill cache in `cache_dir` when there is
/// one, else settled here (and cached). Used by the benchmarks.
pub fn settled(scn: &Scenario, cache_dir: Option<&Path>) -> Scene {
    let mut sc = setup(scn);
    let path = cache_dir.map(|d| fill_cache_path(d, scn));
    if let Some(p) = path.as_ref().filter(|p| p.exists()) {
        if SavedState::read(p).and_then(|s| sc.load_state(s)).is_ok() {
            return sc;
        }
        sc = setup(scn);
    }
    while sc.world.time < -0.5 * scn.dt {
        sc.step();
    }
    if let Some(p) = path {
        let _ = std::fs::create_dir_all(p.parent().unwrap_or(Path::new(".")));
        let _ = sc.save_state(&scn.name).write(&p);
    }
    sc
}
