//! Running a scenario: a small driver with setup / before-step / after-step hooks, after
//! MercuryDPM's scene drivers.
//!
//! [`run`] builds the world from a [`Scenario`], installs the processes the scene needs
//! ([`Settle`], [`Gate`], [`Outflow`]), steps until the duration is reached, a stop is asked for
//! (Ctrl-C) or the guard trips, and sends a [`Message::Frame`] at the output frame rate to the
//! recorder through the given sender. It returns the [`Summary`].

use crate::contact::{ContactLaw, Damping};
use crate::math::{Real, DIM};
use crate::particles::MassModel;
use crate::scenario::Scenario;
use crate::snapshot::{Frame, Message, SceneInfo, WallGeom};
use crate::summary::{DischargePoint, Summary};
use crate::world::World;
use crossbeam_channel::Sender;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// What the processes may report and the driver collects.
#[derive(Debug, Default)]
pub struct RunLog {
    /// Particles discharged (removed below the outlet) since t = 0.
    pub discharged: usize,
    /// Their mass (kg).
    pub discharged_mass: Real,
    /// Text events (time s, text).
    pub events: Vec<(Real, String)>,
}

/// A scene's hook into the step loop.
pub trait Process: Send {
    /// Called before each step.
    fn before_step(&mut self, _world: &mut World, _log: &mut RunLog) {}
    /// Called after each step.
    fn after_step(&mut self, _world: &mut World, _log: &mut RunLog) {}
}

/// Settling: the fill relaxes under a (usually stronger) settling damping until t = 0, then the
/// production contact laws are restored.
pub struct Settle {
    /// Production particle-particle law.
    pub pp: ContactLaw,
    /// Production particle-wall law.
    pub pw: ContactLaw,
    done: bool,
}

impl Process for Settle {
    fn before_step(&mut self, w: &mut World, log: &mut RunLog) {
        if !self.done && w.time >= -0.5 * w.dt {
            w.pp = self.pp;
            w.pw = self.pw;
            self.done = true;
            log.events
                .push((w.time, "fill settled: production damping on".into()));
        }
    }
}

/// The gate across the outlet opens at t = 0.
pub struct Gate {
    /// Index of the gate wall.
    pub wall: usize,
}

impl Process for Gate {
    fn before_step(&mut self, w: &mut World, log: &mut RunLog) {
        if w.walls.list[self.wall].active && w.time >= -0.5 * w.dt {
            w.walls.list[self.wall].active = false;
            log.events
                .push((w.time, "gate opened: discharge starts".into()));
        }
    }
}

/// Varied mass-flow discharge: particles that fall below `y_remove` are counted and removed.
pub struct Outflow {
    /// Removal height (m).
    pub y_remove: Real,
}

impl Process for Outflow {
    fn after_step(&mut self, w: &mut World, log: &mut RunLog) {
        for i in 0..w.particles.len() {
            if w.particles.pos[i].y < self.y_remove && !w.particles.remove[i] {
                log.discharged += 1;
                log.discharged_mass += w.particles.mass[i];
                w.remove_particle(i);
            }
        }
    }
}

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

/// The processes a scenario needs, and the world adjusted for them (settling damping, start time).
pub fn setup(scn: &Scenario) -> (World, Vec<Box<dyn Process>>) {
    let mut w = scn.build_world();
    let mut procs: Vec<Box<dyn Process>> = Vec::new();
    if let Some(fill) = &scn.fill {
        w.time = -fill.settle_s;
        if let Some(d) = fill.settle_damping {
            w.pp.damping = d;
            w.pw.damping = d;
        }
        procs.push(Box::new(Settle {
            pp: scn.pp,
            pw: scn.pw,
            done: false,
        }));
    }
    if scn.silo.is_some() {
        if let Some(g) = w.walls.find("gate") {
            procs.push(Box::new(Gate { wall: g }));
        }
        procs.push(Box::new(Outflow {
            y_remove: -scn.removal_depth,
        }));
    }
    (w, procs)
}

fn frame(w: &World, log: &RunLog) -> Frame {
    let p = &w.particles;
    Frame {
        t: w.time,
        step: w.steps,
        ids: p.id.clone(),
        pos: p.pos.iter().map(|x| [x[0] as f32, x[1] as f32]).collect(),
        radius: p.radius.iter().map(|&r| r as f32).collect(),
        class: p.class.clone(),
        kinetic_energy: p.kinetic_energy(),
        count: p.len(),
        discharged: log.discharged,
        max_overlap_ratio: w.max_overlap_ratio(),
        wall_active: w.walls.list.iter().map(|w| w.active).collect(),
    }
}

/// The guard: a non-finite state or an overlap beyond `max_ratio` of a radius stops the run.
pub fn guard(w: &World, max_ratio: Real, overlap: Real) -> Option<String> {
    let p = &w.particles;
    for i in 0..p.len() {
        if !(p.pos[i].iter().all(|v| v.is_finite()) && p.vel[i].iter().all(|v| v.is_finite())) {
            return Some(format!(
                "step {}: particle {} has a non-finite position or velocity (t = {:.6} s); the time step is too large for the contact stiffness/damping: run `siloflow check` for the stable dt",
                w.steps, p.id[i], w.time
            ));
        }
    }
    if overlap > max_ratio {
        return Some(format!(
            "step {}: an overlap reached {:.2} of a particle radius (limit {:.2}) at t = {:.6} s: the contacts are too soft or the impact too fast for this dt",
            w.steps, overlap, max_ratio, w.time
        ));
    }
    None
}

/// Runs a scenario, sending messages to `tx`. Returns the summary (its `status` says how it ended).
pub fn run(scn: &Scenario, opts: &RunOptions, tx: &Sender<Message>) -> Summary {
    let (mut w, mut procs) = setup(scn);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.threads.max(1))
        .build()
        .expect("thread pool");
    w.parallel = opts.threads > 1;
    let duration = opts.duration.unwrap_or(scn.duration);
    let settle = -w.time;
    let n0 = w.particles.len();
    let _ = tx.send(Message::Scene(SceneInfo {
        scenario: scn.name.clone(),
        description: format!(
            "{}{}",
            scn.description,
            scn.figure
                .as_ref()
                .map(|f| format!(" ({f})"))
                .unwrap_or_default()
        ),
        walls: w
            .walls
            .list
            .iter()
            .map(|wl| WallGeom {
                name: wl.name.clone(),
                a: [wl.a[0] as f32, wl.a[1] as f32],
                b: [wl.b[0] as f32, wl.b[1] as f32],
            })
            .collect(),
        class_diameters: scn.class_diameters().iter().map(|&d| d as f32).collect(),
    }));
    let frame_every = ((1.0 / (scn.frame_rate * scn.dt)).round() as u64).max(1);
    let mut log = RunLog::default();
    let mut series = vec![DischargePoint {
        t_s: 0.0,
        count: 0,
        mass_kg: 0.0,
    }];
    let mut frames = 0u64;
    let mut particle_steps: f64 = 0.0;
    let total_steps = ((duration + settle) / scn.dt).round() as u64;
    let mut stop: Option<Stop> = None;
    let start = Instant::now();
    let mut last_progress = Instant::now();
    let mut sent_events = 0;
    let mut empty = false;
    let send_frame = |w: &World, log: &RunLog, frames: &mut u64| -> Option<String> {
        let f = frame(w, log);
        let g = guard(w, opts.max_overlap_ratio, f.max_overlap_ratio);
        let _ = tx.send(Message::Frame(f));
        *frames += 1;
        g
    };
    if let Some(reason) = send_frame(&w, &log, &mut frames) {
        stop = Some(Stop::BlowUp(reason));
    }
    pool.install(|| {
        while stop.is_none() && w.steps < total_steps {
            if opts.stop.load(Ordering::Relaxed) {
                stop = Some(Stop::Interrupted);
                break;
            }
            for p in procs.iter_mut() {
                p.before_step(&mut w, &mut log);
            }
            particle_steps += w.particles.len() as f64;
            w.step();
            for p in procs.iter_mut() {
                p.after_step(&mut w, &mut log);
            }
            while sent_events < log.events.len() {
                let (t, text) = log.events[sent_events].clone();
                let _ = tx.send(Message::Event { t, text, level: "INFO" });
                sent_events += 1;
            }
            if w.steps % frame_every == 0 {
                if w.time >= 0.0 {
                    series.push(DischargePoint {
                        t_s: w.time,
                        count: log.discharged,
                        mass_kg: log.discharged_mass,
                    });
                }
                if let Some(reason) = send_frame(&w, &log, &mut frames) {
                    stop = Some(Stop::BlowUp(reason));
                }
            }
            if w.particles.is_empty() && log.discharged > 0 {
                empty = true;
                break;
            }
            if opts.progress && last_progress.elapsed().as_secs_f64() > 2.0 {
                last_progress = Instant::now();
                let el = start.elapsed().as_secs_f64();
                let rate = w.steps as f64 / el;
                let eta = (total_steps - w.steps) as f64 / rate;
                eprintln!(
                    "  t = {:8.4} s  steps {:>9}/{}  {:7.0} steps/s  {} particles  {} out  ETA {:.0} s",
                    w.time,
                    w.steps,
                    total_steps,
                    rate,
                    w.particles.len(),
                    log.discharged,
                    eta
                );
            }
        }
    });
    let wall_time = start.elapsed().as_secs_f64();
    let (status, reason) = match &stop {
        None if empty => (
            "completed".to_string(),
            Some("the silo is empty".to_string()),
        ),
        None => ("completed".to_string(), None),
        Some(Stop::Interrupted) => (
            "interrupted".to_string(),
            Some("stopped by a signal (Ctrl-C or SIGTERM)".to_string()),
        ),
        Some(Stop::BlowUp(r)) => {
            let _ = tx.send(Message::Event {
                t: w.time,
                text: format!("run stopped: {r}"),
                level: "ERROR",
            });
            ("blown_up".to_string(), Some(r.clone()))
        }
    };
    if w.steps % frame_every != 0 && stop.is_none() {
        let _ = send_frame(&w, &log, &mut frames);
    }
    Summary {
        scenario: scn.name.clone(),
        dimension: DIM,
        integrator: scn.integrator.name().to_string(),
        dt: scn.dt,
        steps: w.steps,
        sim_time_s: w.time,
        settle_time_s: settle,
        wall_time_s: wall_time,
        particle_steps_per_s: particle_steps / wall_time.max(1e-9),
        threads: opts.threads.max(1),
        particles_initial: n0,
        particles_final: w.particles.len() - w.particles.remove.iter().filter(|&&r| r).count(),
        discharged: log.discharged,
        discharge_series: series,
        mass_model: match scn.mass_model {
            MassModel::Sphere => "sphere (m = 4/3 pi r^3 rho)".into(),
            MassModel::Disk { thickness_m } => format!("disk of thickness {thickness_m} m"),
        },
        damping: [damping_name(&scn.pp.damping), damping_name(&scn.pw.damping)],
        status,
        stop_reason: reason,
        frames,
        recording: None,
    }
}
