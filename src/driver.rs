//! Running a scenario: a small driver with setup / before-step / after-step hooks, after
//! MercuryDPM's scene drivers.
//!
//! [`run`] builds the world from a [`Scenario`], installs the processes the scene needs
//! ([`Settle`], [`Gate`], [`Outflow`]), steps until the duration is reached, a stop is asked for
//! (Ctrl-C) or the guard trips, and sends a [`Message::Frame`] at the output frame rate to the
//! recorder through the given sender. It returns the [`Summary`].

use crate::arch::{ArchChange, ArchDetector, Outlet};
use crate::boundary::OpenBoundaries;
use crate::contact::{ContactLaw, Damping};
use crate::inflow::{Band, DischargeMode, Inflow, Outflow};
use crate::math::Vector;
use crate::math::{Real, DIM};
use crate::particles::MassModel;
use crate::placement::{worst_overlap, STATE_TOLERANCE};
use crate::pressure::SegmentSummary;
use crate::pressure::WallPressure;
use crate::scenario::Scenario;
use crate::scenario::{Fill, FillMethod};
use crate::snapshot::{Frame, Message, SceneInfo, WallGeom};
use crate::strata::Strata;
use crate::summary::{DischargePoint, Summary};
use crate::world::World;
use crate::world::WorldState;
use crossbeam_channel::Sender;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// What the processes may report and the driver collects.
#[derive(Debug, Default, Clone, serde::Serialize, serde::Deserialize)]
pub struct RunLog {
    /// Particles discharged (removed below the outlet) since t = 0.
    pub discharged: usize,
    /// Their mass (kg).
    pub discharged_mass: Real,
    /// Particles inserted by an inflow.
    pub inserted: usize,
    /// Their volume in the mass model's sense (m^3).
    pub inserted_volume: Real,
    /// Discharged particles that re-entered at the top (constant mass flow).
    pub reinserted: usize,
    /// Steps on which an insertion found no free spot and waited.
    pub insert_retries: u64,
    /// Particles that fell below the outlet while the gate was closed (they went through it).
    #[serde(default)]
    pub escaped: usize,
    /// Particles removed because they left through an open boundary (over the top of a
    /// silo, out of a scene without a wall on that side; see [`crate::boundary`]).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub lost: usize,
    /// Text events (time s, text); warnings start with [`WARNING`].
    pub events: Vec<(Real, String)>,
}

/// The start of a warning event's text (the recorder logs it at level WARN).
pub const WARNING: &str = "WARNING: ";

fn is_zero(n: &usize) -> bool {
    *n == 0
}

impl RunLog {
    /// Adds a warning event at time `t` (s).
    pub fn warn(&mut self, t: Real, text: String) {
        self.events.push((t, format!("{WARNING}{text}")));
    }
}

/// A scene's hook into the step loop (MercuryDPM's actionsBeforeTimeStep / AfterTimeStep).
///
/// The run loop steps with [`World::step_deferring_kick`] between the steps it records or
/// checks, so a process may find the velocities half a kick behind and the forces not yet
/// added up (positions, wall forces and the rest are final): one that reads or sets velocities
/// or forces calls [`World::complete_kick`] first.
pub trait Process: Send {
    /// Called before each step.
    fn before_step(&mut self, _world: &mut World, _log: &mut RunLog) {}
    /// Called after each step.
    fn after_step(&mut self, _world: &mut World, _log: &mut RunLog) {}
    /// `Some(y)`: the process does nothing before or after a step as long as every particle
    /// centre stays at or above `y` (m; minus infinity: whatever the particles do), so the run
    /// loop may make several steps between its calls ([`Scene::steps_deferring_kick`]);
    /// `None` (the default): it must be called around every step.
    fn quiet_below(&self, _world: &World) -> Option<Real> {
        None
    }
    /// The process's own state, for saved states (default: none).
    fn save(&self) -> serde_json::Value {
        serde_json::Value::Null
    }
    /// Restores what [`Process::save`] returned.
    fn load(&mut self, _v: &serde_json::Value) -> Result<(), String> {
        Ok(())
    }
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
    fn quiet_below(&self, _w: &World) -> Option<Real> {
        self.done.then_some(Real::NEG_INFINITY)
    }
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
    fn quiet_below(&self, w: &World) -> Option<Real> {
        (!w.walls.list[self.wall].active).then_some(Real::NEG_INFINITY)
    }
    fn before_step(&mut self, w: &mut World, log: &mut RunLog) {
        if w.walls.list[self.wall].active && w.time >= -0.5 * w.dt {
            w.walls.list[self.wall].active = false;
            log.events
                .push((w.time, "gate opened: discharge starts".into()));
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

/// A world with its processes and measurements, ready to step.
pub struct Scene {
    /// The world.
    pub world: World,
    /// The processes, in the order they run.
    pub procs: Vec<Box<dyn Process>>,
    /// Wall pressure accumulator, when the scenario measures pressure.
    pub pressure: Option<WallPressure>,
    /// Counters of the processes.
    pub log: RunLog,
    /// Arch detector over the outlet.
    pub arch: Option<ArchDetector>,
    /// Record the force network.
    pub force_network: bool,
    /// Overlap marking threshold (fraction of the smaller radius).
    pub overlap_mark_ratio: Option<Real>,
    /// Where beans may leave the scene, and what becomes of them.
    pub boundaries: OpenBoundaries,
}

/// Builds the scene of a scenario: the world (adjusted for settling), the processes it needs
/// (settling, gate, strata, inflow, outflow) and the pressure measurement.
pub fn setup(scn: &Scenario) -> Scene {
    let mut w = scn.build_world();
    let mut procs: Vec<Box<dyn Process>> = Vec::new();
    let silo = scn.silo.as_ref();
    if let Some(fill) = &scn.fill {
        match &fill.method {
            FillMethod::Lattice {
                settle_s,
                settle_damping,
            } => {
                w.time = -settle_s;
                if let Some(d) = settle_damping {
                    w.pp.damping = *d;
                    w.pw.damping = *d;
                }
                procs.push(Box::new(Settle {
                    pp: scn.pp,
                    pw: scn.pw,
                    done: false,
                }));
            }
            FillMethod::Inflow {
                rate_ml_s,
                inlet_width_m,
                inlet_speed_m_s,
            } => {
                let s = silo.expect("validated: a fill has a silo");
                let dmax = fill.classes.iter().map(|c| c.diameter).fold(0.0, Real::max);
                let c = 0.5 * s.width;
                let band = Band {
                    x0: c - 0.5 * inlet_width_m,
                    x1: c + 0.5 * inlet_width_m,
                    y0: s.height - 10.0 * dmax,
                    y1: s.height - 0.5 * dmax,
                };
                procs.push(Box::new(Inflow::new(
                    rate_ml_s * 1e-6,
                    fill.classes.clone(),
                    band,
                    Vector::new(0.0, -inlet_speed_m_s),
                    scn.density,
                    scn.mass_model,
                    scn.strata_fill_period_s,
                    fill.seed,
                )));
            }
            FillMethod::State { .. } => {}
        }
    }
    if let Some(s) = silo {
        if scn.discharge != DischargeMode::Closed {
            if let Some(g) = w.walls.find("gate") {
                procs.push(Box::new(Gate { wall: g }));
            }
        }
        if let Some(h) = scn.strata_layer_m {
            procs.push(Box::new(Strata::new(h)));
        }
        let dmax = scn.class_diameters().into_iter().fold(0.006, Real::max);
        procs.push(Box::new(Outflow::new(
            -scn.removal_depth,
            scn.discharge,
            Band {
                x0: 0.0,
                x1: s.width,
                y0: s.height - 3.0 * dmax,
                y1: s.height - 0.5 * dmax,
            },
            scn.density,
            scn.mass_model,
            scn.fill.as_ref().map_or(1, |f| f.seed),
        )));
    }
    // The force network view needs each pair's force; otherwise the step skips storing it.
    w.record_pair_forces = scn.force_network;
    let pressure = scn.pressure.as_ref().map(|pc| {
        w.record_wall_forces = true;
        let walls: Vec<usize> = (0..w.walls.len())
            .filter(|&i| w.walls.list[i].name != "gate")
            .collect();
        WallPressure::new(&w, walls, pc.segments, pc.thickness_m, pc.window)
    });
    let arch = match (scn.arch, silo) {
        (Some(settings), Some(s)) => {
            let (xl, xr) = s.outlet_lips();
            let (lw, rw) = (w.walls.find("left_hopper"), w.walls.find("right_hopper"));
            match (lw, rw) {
                (Some(lw), Some(rw)) => Some(ArchDetector::new(
                    Outlet {
                        left: Vector::new(xl, 0.0),
                        right: Vector::new(xr, 0.0),
                        left_wall: w.walls.list[lw].clone(),
                        right_wall: w.walls.list[rw].clone(),
                    },
                    settings,
                    0.0,
                )),
                _ => None,
            }
        }
        _ => None,
    };
    let boundaries = match (silo, w.walls.find("left_wall"), w.walls.find("right_wall")) {
        (Some(s), Some(l), Some(r)) => OpenBoundaries::silo(s.width, s.height, (l, r)),
        _ => OpenBoundaries::scene_box(&w),
    };
    Scene {
        world: w,
        procs,
        pressure,
        log: RunLog::default(),
        arch,
        force_network: scn.force_network,
        overlap_mark_ratio: scn.overlap_mark_ratio,
        boundaries,
    }
}

impl Scene {
    /// One step: processes before, the world's step, processes after, pressure binning.
    pub fn step(&mut self) {
        self.step_with(false);
    }

    /// [`Scene::step`] with the world's [`World::step_deferring_kick`]: for a step after which
    /// nothing reads the velocities or forces before the next one.
    pub fn step_deferring_kick(&mut self) {
        self.step_with(true);
    }

    /// Up to `k` steps of [`Scene::step_deferring_kick`], the same run bit for bit: where every
    /// process is quiet ([`Process::quiet_below`]), the world makes them in one go
    /// ([`World::run_deferring`], which stops where a process would act), with the processes
    /// called before the first and after the last, and the wall pressure binned after, step by
    /// step, from the wall forces the world logged ([`World::record_wall_forces`]). Returns the
    /// steps made (at least one where `k` > 0).
    pub fn steps_deferring_kick(&mut self, k: u64) -> u64 {
        // Quiet only if every process is (a `None` anywhere wins: not a NaN, which `max`
        // would drop for the next process's height).
        let below = self.procs.iter().try_fold(Real::NEG_INFINITY, |b, p| {
            p.quiet_below(&self.world).map(|y| b.max(y))
        });
        if k == 0 {
            return 0;
        }
        // (The pressure needs each step's wall forces: logged by the world in a job where it
        // records them.)
        let binned = self.pressure.is_none() || self.world.record_wall_forces;
        let Some(below) = below.filter(|_| k > 1 && binned) else {
            self.step_deferring_kick();
            return 1;
        };
        for p in self.procs.iter_mut() {
            p.before_step(&mut self.world, &mut self.log);
        }
        let t0 = self.world.time;
        let made = self.world.run_deferring(k, below);
        for p in self.procs.iter_mut() {
            p.after_step(&mut self.world, &mut self.log);
        }
        if let Some(pr) = self.pressure.as_mut() {
            // The steps made in one job, then one the world made alone (a single step, or
            // the rebuild's after a job), whose wall forces are the world's own.
            let logged = pr.accumulate_logged(&self.world, t0);
            if (made as usize) > logged {
                pr.accumulate(&self.world);
            }
        }
        made
    }

    /// Removes the beans that left through an open boundary ([`OpenBoundaries::sweep`]).
    pub fn sweep_boundaries(&mut self) -> usize {
        self.boundaries.sweep(&mut self.world, &mut self.log)
    }

    fn step_with(&mut self, defer_kick: bool) {
        for p in self.procs.iter_mut() {
            p.before_step(&mut self.world, &mut self.log);
        }
        if defer_kick {
            self.world.step_deferring_kick();
        } else {
            self.world.step();
        }
        for p in self.procs.iter_mut() {
            p.after_step(&mut self.world, &mut self.log);
        }
        if let Some(pr) = self.pressure.as_mut() {
            pr.accumulate(&self.world);
        }
    }

    /// The whole state, for `--save-state` and resuming.
    pub fn save_state(&self, scenario: &str) -> SavedState {
        SavedState {
            format: STATE_FORMAT.to_string(),
            scenario: scenario.to_string(),
            world: self.world.export(),
            log: self.log.clone(),
            processes: self.procs.iter().map(|p| p.save()).collect(),
            pressure: self.pressure.clone(),
        }
    }

    /// Starts this scene from the beans of a saved state (`[particles.fill] method = "state"`):
    /// their positions, velocities, spins and contact springs, the walls' states (an open gate
    /// stays open) and the time. The scenario's own contact laws, time step, processes,
    /// counters and pressure measurement start afresh: the state may come from another
    /// scenario, with other processes (a settled lattice fill, say).
    pub fn start_from_state(&mut self, s: SavedState, scn: &Scenario) -> Result<(), String> {
        if s.format != STATE_FORMAT {
            return Err(format!(
                "state format \"{}\" is not \"{STATE_FORMAT}\"",
                s.format
            ));
        }
        self.world.import(s.world)?;
        (self.world.pp, self.world.pw, self.world.dt) = (scn.pp, scn.pw, scn.dt);
        check_state_placement(&self.world)
    }

    /// Restores a state saved from a scene of the same scenario.
    pub fn load_state(&mut self, s: SavedState) -> Result<(), String> {
        if s.format != STATE_FORMAT {
            return Err(format!(
                "state format \"{}\" is not \"{STATE_FORMAT}\"",
                s.format
            ));
        }
        if s.processes.len() != self.procs.len() {
            return Err(format!(
                "the state has {} processes, this scenario {}: it was saved from another scenario ({})",
                s.processes.len(),
                self.procs.len(),
                s.scenario
            ));
        }
        self.world.import(s.world)?;
        check_state_placement(&self.world)?;
        for (p, v) in self.procs.iter_mut().zip(&s.processes) {
            p.load(v)?;
        }
        self.log = s.log;
        if let (Some(mine), Some(theirs)) = (self.pressure.as_mut(), s.pressure) {
            *mine = theirs;
        }
        Ok(())
    }
}

/// Refuses a loaded state with a bean overlapping a wall or another bean beyond
/// [`STATE_TOLERANCE`] of its radius: it was not saved from a run of these walls (see
/// [`crate::placement`]).
fn check_state_placement(w: &World) -> Result<(), String> {
    let p = &w.particles;
    let Some(o) = worst_overlap(&p.pos, &p.radius, &w.walls, STATE_TOLERANCE) else {
        return Ok(());
    };
    let name = |j: usize| format!("particle {}", p.id[j]);
    let x = p.pos[o.bean];
    Err(format!(
        "the state's {} at ({:.4}, {:.4}) m {}: a state holds the overlaps of its contacts under load (well below that), so this one was not saved from a run of this scenario's walls and beans: save it again from this scenario (`siloflow run --save-state`)",
        name(o.bean),
        x.x,
        x.y,
        o.describe(&w.walls, STATE_TOLERANCE, name)
    ))
}

/// Version tag of saved states.
pub const STATE_FORMAT: &str = "siloflow-state-2";

/// A saved run: world, process states, counters and pressure averages. JSON keeps every f64
/// exactly (shortest round-trip digits), so a resumed run continues bitwise.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct SavedState {
    /// [`STATE_FORMAT`].
    pub format: String,
    /// Scenario it came from.
    pub scenario: String,
    /// The world.
    pub world: WorldState,
    /// Counters.
    pub log: RunLog,
    /// Per process, its own state.
    pub processes: Vec<serde_json::Value>,
    /// Pressure accumulators.
    pub pressure: Option<WallPressure>,
}

impl SavedState {
    /// Writes the state as JSON.
    pub fn write(&self, path: &Path) -> Result<(), String> {
        let f = std::fs::File::create(path)
            .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        serde_json::to_writer(std::io::BufWriter::new(f), self)
            .map_err(|e| format!("cannot write {}: {e}", path.display()))
    }

    /// Reads a state written by [`SavedState::write`].
    pub fn read(path: &Path) -> Result<SavedState, String> {
        let f = std::fs::File::open(path)
            .map_err(|e| format!("cannot read the state {}: {e}", path.display()))?;
        serde_json::from_reader(std::io::BufReader::new(f))
            .map_err(|e| format!("{} is not a siloflow state: {e}", path.display()))
    }
}

fn frame(sc: &Scene, max_overlap_ratio: Real) -> Frame {
    let w = &sc.world;
    let log = &sc.log;
    let p = &w.particles;
    let (mut contacts, mut contact_force, mut overlap_marks) = (Vec::new(), Vec::new(), Vec::new());
    if sc.force_network || sc.overlap_mark_ratio.is_some() {
        let nl = &w.nl;
        for k in 0..nl.len() {
            let (i, j) = (nl.first[k] as usize, nl.second[k] as usize);
            let d = p.pos[i] - p.pos[j];
            let ov = p.radius[i] + p.radius[j] - d.norm();
            if ov <= 0.0 {
                continue;
            }
            let (a, b) = (
                [p.pos[i].x as f32, p.pos[i].y as f32],
                [p.pos[j].x as f32, p.pos[j].y as f32],
            );
            if sc.force_network {
                contacts.push([a, b]);
                let f = nl.force.get(k).map_or(0.0, |f| f.dot(&d.normalize()));
                contact_force.push(f as f32);
            }
            if let Some(th) = sc.overlap_mark_ratio {
                if ov / p.radius[i].min(p.radius[j]) > th {
                    overlap_marks.push([0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])]);
                }
            }
        }
    }
    let chain = sc.arch.as_ref().and_then(|a| a.chain());
    let (arch_points, arch_radii) = match chain {
        Some(c) => (
            c.points
                .iter()
                .map(|q| [q[0] as f32, q[1] as f32])
                .collect(),
            c.ids
                .iter()
                .map(|&id| w.nl.slot_of(id).map_or(0.003, |s| p.radius[s]) as f32)
                .collect(),
        ),
        None => (Vec::new(), Vec::new()),
    };
    Frame {
        arch_state: sc.arch.as_ref().map(|a| a.chain().is_some() as u8),
        arch_points,
        arch_radii,
        contacts,
        contact_force,
        overlap_marks,
        t: w.time,
        step: w.steps,
        ids: p.id.clone(),
        pos: p.pos.iter().map(|x| [x[0] as f32, x[1] as f32]).collect(),
        radius: p.radius.iter().map(|&r| r as f32).collect(),
        class: p.class.clone(),
        stratum: p.stratum.clone(),
        kinetic_energy: p.kinetic_energy(),
        count: p.len(),
        discharged: log.discharged,
        max_overlap_ratio,
        wall_active: w.walls.list.iter().map(|w| w.active).collect(),
    }
}

/// Where the settled fill of a scenario is cached in `dir`.
pub fn fill_cache_path(dir: &Path, scn: &Scenario) -> std::path::PathBuf {
    dir.join(format!("{}-{}.state.json", scn.name, fill_cache_key(scn)))
}

/// A key for the settled fill of a scenario: everything that shapes the fill, hashed (FNV-1a).
pub fn fill_cache_key(scn: &Scenario) -> String {
    let text = format!(
        "{:?}|{:?}|{:?}|{:?}|{:?}|{}|{:?}|{}|{:?}|{}|{:?}|{:?}",
        scn.silo,
        scn.fill,
        scn.pp,
        scn.pw,
        scn.mass_model,
        scn.density,
        scn.gravity,
        scn.dt,
        scn.integrator,
        scn.skin,
        scn.walls.iter().map(|w| (w.a, w.b)).collect::<Vec<_>>(),
        scn.pressure.is_some()
    );
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    // The state format is in the key: a new format (or engine) settles afresh. So is the
    // settling's own revision, "settle-2": the fills that engines a61b396 to c188b9c cached
    // for scenes without pressure switched to the production damping, opened the gate and
    // coloured the strata up to one job (at most 64 steps) after t = 0, a process that was not
    // quiet being masked by a later quiet one; those caches are not reused.
    for b in STATE_FORMAT.bytes().chain("|settle-2".bytes()) {
        h ^= b as u64;
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    format!("{}-{h:016x}", env!("CARGO_PKG_VERSION"))
}

/// Energy watch of the guard: with no particle added or removed and static walls, the total
/// mechanical energy (kinetic + gravitational + elastic) of a dissipative system cannot grow.
/// Growth beyond 5 % of the kinetic plus elastic energy on three checks in a row, or a jump by
/// more than half the previous kinetic plus elastic energy at once, stops the run.
#[derive(Debug, Default)]
pub struct EnergyGuard {
    last: Option<(Real, (usize, usize, usize, usize))>,
    last_kinetic_elastic: Option<Real>,
    strikes: u32,
}

impl EnergyGuard {
    /// Checks one frame whose elastic energy is `el` (J); returns the reason to stop, if any.
    pub fn check(&mut self, w: &World, log: &RunLog, el: Real) -> Option<String> {
        if w.walls.list.iter().any(|wl| wl.vel != Vector::zeros()) {
            return None;
        }
        let key = (
            w.particles.len(),
            log.inserted,
            log.reinserted,
            log.discharged,
        );
        let ke = w.particles.kinetic_energy();
        let e = ke + el + w.potential_energy();
        let mut out = None;
        if let (Some((e0, k0)), true) = (self.last, self.last_kinetic_elastic.is_some()) {
            let kel0 = self.last_kinetic_elastic.unwrap_or(0.0);
            if k0 == key && e - e0 > 0.5 * kel0 + 1e-9 {
                return Some(format!(
                    "step {}: the total energy jumped with no input, from {e0:.6e} J to {e:.6e} J (t = {:.6} s): the integrator is unstable at this dt",
                    w.steps, w.time
                ));
            }
        }
        self.last_kinetic_elastic = Some(ke + el);
        if let Some((e0, k0)) = self.last {
            if k0 == key && e > e0 + 0.05 * (ke + el) + 1e-12 {
                self.strikes += 1;
                if self.strikes >= 3 {
                    out = Some(format!(
                        "step {}: the total energy grew with no input, from {e0:.6e} J to {e:.6e} J over three frames (t = {:.6} s): the integrator is unstable at this dt",
                        w.steps, w.time
                    ));
                }
            } else {
                self.strikes = 0;
            }
        }
        self.last = Some((e, key));
        out
    }
}

/// Beans that went through a wall or the closed gate between two steps (tunnelling: the time
/// step is too large for the contacts), if any. Beans that leave through an open boundary are
/// not this: they are removed with a warning ([`crate::boundary`]).
pub fn escape_check(scene: &Scene) -> Option<String> {
    let w = &scene.world;
    if let Some(c) = w.crossing() {
        let wall = w.walls.list.get(c.wall).map_or("?", |wl| wl.name.as_str());
        let at =
            w.nl.slot_of(c.id)
                .filter(|&s| s < w.particles.len() && w.particles.id[s] == c.id)
                .or_else(|| w.particles.id.iter().position(|&id| id == c.id))
                .map(|s| {
                    let x = w.particles.pos[s];
                    format!(" (now at ({:.4}, {:.4}) m)", x.x, x.y)
                })
                .unwrap_or_default();
        return Some(format!(
            "step {}: particle {}{at} went through the wall \"{wall}\" between two steps, by t = {:.6} s: tunnelling, the time step is too large for the contacts (or the contact too soft for the impact): run `siloflow check` for the stable dt and lower `time.dt_s`",
            w.steps, c.id, w.time
        ));
    }
    if scene.log.escaped > 0 {
        return Some(format!(
            "step {}: {} particle(s) went through the closed gate (t = {:.6} s): tunnelling, the time step is too large for the contacts: run `siloflow check` for the stable dt and lower `time.dt_s`",
            scene.world.steps, scene.log.escaped, scene.world.time
        ));
    }
    None
}

/// The whole run guard: [`guard`], the [`EnergyGuard`] and [`escape_check`] together.
#[derive(Debug)]
pub struct Guard {
    /// Largest overlap / radius accepted.
    pub max_overlap_ratio: Real,
    energy: EnergyGuard,
}

impl Guard {
    /// A guard accepting overlaps up to `max_overlap_ratio` of a radius.
    pub fn new(max_overlap_ratio: Real) -> Self {
        Guard {
            max_overlap_ratio,
            energy: EnergyGuard::default(),
        }
    }

    /// Checks the scene; `scan` is its current largest overlap / radius and elastic energy (J)
    /// ([`World::overlap_and_elastic_energy`]).
    pub fn check(&mut self, scene: &Scene, scan: (Real, Real)) -> Option<String> {
        let (overlap, elastic) = scan;
        // A bean through a wall first: it is the cause of the overlaps and energy that follow.
        escape_check(scene)
            .or_else(|| guard(&scene.world, self.max_overlap_ratio, overlap))
            .or_else(|| self.energy.check(&scene.world, &scene.log, elastic))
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

/// Least-squares slope of (t, y) points (units of y per second), if there are two or more.
fn slope(pts: &[(Real, Real)]) -> Option<Real> {
    if pts.len() < 2 {
        return None;
    }
    let n = pts.len() as Real;
    let mt = pts.iter().map(|p| p.0).sum::<Real>() / n;
    let my = pts.iter().map(|p| p.1).sum::<Real>() / n;
    let sxx: Real = pts.iter().map(|p| (p.0 - mt).powi(2)).sum();
    let sxy: Real = pts.iter().map(|p| (p.0 - mt) * (p.1 - my)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

/// Mean flow rate over the steady part of a discharge curve: a least-squares slope over the
/// points where the discharged count lies between 10 % and 60 % of the particles at t = 0
/// (varied mass flow, before the hopper empties), or over the second half of the run
/// (constant mass flow). Returns (kg/s, particles/s, window start s, window end s).
pub fn steady_flow_rate(
    series: &[DischargePoint],
    n0: usize,
    constant: bool,
) -> Option<(Real, Real, Real, Real)> {
    let pts: Vec<&DischargePoint> = if constant {
        let t_end = series.last()?.t_s;
        series.iter().filter(|p| p.t_s >= 0.5 * t_end).collect()
    } else {
        let lo = 0.1 * n0 as Real;
        let hi = 0.6 * n0 as Real;
        series
            .iter()
            .filter(|p| (p.count as Real) >= lo && (p.count as Real) <= hi)
            .collect()
    };
    let m = slope(&pts.iter().map(|p| (p.t_s, p.mass_kg)).collect::<Vec<_>>())?;
    let c = slope(
        &pts.iter()
            .map(|p| (p.t_s, p.count as Real))
            .collect::<Vec<_>>(),
    )?;
    Some((m, c, pts.first()?.t_s, pts.last()?.t_s))
}

/// Saves the settled fill to the cache once the scene reaches t = 0.
fn save_cache(scene: &mut Scene, need: &mut Option<std::path::PathBuf>, scn: &Scenario) {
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

/// The checks of a run's start that need more than the scenario file: a state fill's file is
/// read and its beans' placement checked ([`crate::placement`]); the beans the file places
/// were checked when it was read.
pub fn check_start(scn: &Scenario) -> Result<(), String> {
    if let Some(Fill {
        method: FillMethod::State { path },
        ..
    }) = &scn.fill
    {
        setup(scn).start_from_state(SavedState::read(path)?, scn)?;
    }
    Ok(())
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
    let mut scene = setup(scn);
    let mut started_from = "scenario".to_string();
    let mut need_cache: Option<std::path::PathBuf> = None;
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
    scene.world.set_threads(opts.threads);
    let duration = opts.duration.unwrap_or(scn.duration);
    let settle = match &scn.fill {
        Some(Fill {
            method: FillMethod::Lattice { settle_s, .. },
            ..
        }) => *settle_s,
        _ => 0.0,
    };
    let n0 = scene.world.particles.len();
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
        walls: scene
            .world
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
        pressure_walls: scene
            .pressure
            .as_ref()
            .map(|p| {
                p.walls
                    .iter()
                    .map(|&w| scene.world.walls.list[w].name.clone())
                    .collect()
            })
            .unwrap_or_default(),
        pressure_segments: scene.pressure.as_ref().map_or(0, |p| p.segments),
        strata: scn.strata_layer_m.is_some() || scn.strata_fill_period_s.is_some(),
    }));
    let frame_every = ((1.0 / (scn.frame_rate * scn.dt)).round() as u64).max(1);
    let mut series = vec![DischargePoint {
        // A cached fill starts within a step of t = 0.
        t_s: if scene.world.time.abs() < scn.dt {
            0.0
        } else {
            scene.world.time.max(0.0)
        },
        count: scene.log.discharged,
        mass_kg: scene.log.discharged_mass,
    }];
    let mut frames = 0u64;
    let mut particle_steps: f64 = 0.0;
    let t_end = duration;
    let steps_left = ((t_end - scene.world.time) / scn.dt).round().max(0.0) as u64;
    let total_steps = scene.world.steps + steps_left;
    let steps0 = scene.world.steps;
    let mut stop: Option<Stop> = None;
    let start_time = Instant::now();
    let mut last_progress = Instant::now();
    let mut sent_events = scene.log.events.len();
    let mut empty = false;
    // One guard with one energy history, at every frame and every 200 steps between frames
    // (a blow-up can fly apart within a frame).
    let mut watch = Guard::new(opts.max_overlap_ratio);
    let guard_every = frame_every.min(200);
    let send_frame = |scene: &mut Scene, frames: &mut u64, watch: &mut Guard| -> Option<String> {
        if scene.world.time >= 0.0 {
            let (t, n) = (scene.world.time, scene.log.discharged);
            if let Some(a) = scene.arch.as_mut() {
                let text = match a.update(&scene.world.particles, t, n) {
                    ArchChange::Formed => {
                        let e = a.events.last().unwrap();
                        Some(format!(
                            "arch formed over the outlet: {} particles, span {:.4} m, {:.4} m high; flow stopped at t = {:.3} s",
                            e.n_particles, e.span_m, e.height_m, e.t_formed
                        ))
                    }
                    ArchChange::Broken => Some("arch broken: flow resumes".to_string()),
                    ArchChange::None => None,
                };
                if let Some(text) = text {
                    let _ = tx.send(Message::Event {
                        t,
                        text,
                        level: "WARN",
                    });
                }
            }
        }
        // One scan gives the frame its largest overlap and the guard its elastic energy.
        let scan = scene.world.overlap_and_elastic_energy();
        let f = frame(scene, scan.0);
        let g = watch.check(scene, scan);
        let t = f.t;
        let _ = tx.send(Message::Frame(f));
        if let Some(pr) = scene.pressure.as_mut() {
            let walls = pr.take_frame(&scene.world);
            let _ = tx.send(Message::Pressure { t, walls });
        }
        *frames += 1;
        g
    };
    if let Some(reason) = send_frame(&mut scene, &mut frames, &mut watch) {
        stop = Some(Stop::BlowUp(reason));
    }
    {
        while stop.is_none() && scene.world.steps < total_steps {
            if opts.stop.load(Ordering::Relaxed) {
                stop = Some(Stop::Interrupted);
                break;
            }
            save_cache(&mut scene, &mut need_cache, scn);
            let len = scene.world.particles.len() as f64;
            // The velocities after a step are read only where it is checked or recorded (or
            // is the last): elsewhere its last pass (forces added up, second half-kick) is left
            // to the next step's kick-drift, and the steps up to the next checked one may run
            // in one go.
            let now = scene.world.steps;
            let checked = [guard_every, frame_every]
                .iter()
                .map(|&e| (now / e + 1) * e)
                .fold(total_steps, u64::min);
            if checked <= now + 1 {
                scene.step();
                particle_steps += len;
            } else {
                let made = scene.steps_deferring_kick(checked - now - 1);
                particle_steps += len * made as f64;
            }
            let at_guard = scene.world.steps.is_multiple_of(guard_every);
            if at_guard || scene.world.steps.is_multiple_of(frame_every) {
                scene.sweep_boundaries();
            }
            while sent_events < scene.log.events.len() {
                let (t, text) = scene.log.events[sent_events].clone();
                let level = if text.starts_with(WARNING) {
                    "WARN"
                } else {
                    "INFO"
                };
                let _ = tx.send(Message::Event { t, text, level });
                sent_events += 1;
            }
            if at_guard && !scene.world.steps.is_multiple_of(frame_every) {
                let scan = scene.world.overlap_and_elastic_energy();
                if let Some(reason) = watch.check(&scene, scan) {
                    stop = Some(Stop::BlowUp(reason));
                    break;
                }
            }
            if scene.world.steps.is_multiple_of(frame_every) {
                if scene.world.time >= 0.0 {
                    series.push(DischargePoint {
                        t_s: scene.world.time,
                        count: scene.log.discharged,
                        mass_kg: scene.log.discharged_mass,
                    });
                }
                if let Some(reason) = send_frame(&mut scene, &mut frames, &mut watch) {
                    stop = Some(Stop::BlowUp(reason));
                }
            }
            if scene.world.particles.is_empty()
                && scene.log.discharged > 0
                && scn.discharge == DischargeMode::Varied
            {
                empty = true;
                break;
            }
            if opts.progress && last_progress.elapsed().as_secs_f64() > 2.0 {
                last_progress = Instant::now();
                let el = start_time.elapsed().as_secs_f64();
                let done = scene.world.steps - steps0;
                let rate = done as f64 / el;
                let eta = (total_steps - scene.world.steps) as f64 / rate;
                eprintln!(
                    "  t = {:8.4} s  steps {:>9}/{}  {:7.0} steps/s  {} particles  {} out  ETA {:.0} s",
                    scene.world.time,
                    scene.world.steps,
                    total_steps,
                    rate,
                    scene.world.particles.len(),
                    scene.log.discharged,
                    eta
                );
            }
        }
    }
    // (A stop by a signal can come after a step that left its last pass due.)
    scene.world.complete_kick();
    if stop.is_none() {
        save_cache(&mut scene, &mut need_cache, scn);
    }
    let wall_time = start_time.elapsed().as_secs_f64();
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
                t: scene.world.time,
                text: format!("run stopped: {r}"),
                level: "ERROR",
            });
            ("blown_up".to_string(), Some(r.clone()))
        }
    };
    if !scene.world.steps.is_multiple_of(frame_every) && stop.is_none() {
        let _ = send_frame(&mut scene, &mut frames, &mut watch);
    }
    let mut state_saved = None;
    if let Some(path) = &start.save_state {
        match scene.save_state(&scn.name).write(path) {
            Ok(()) => state_saved = Some(path.display().to_string()),
            Err(e) => eprintln!("error: {e}"),
        }
    }
    let w = &scene.world;
    let n_at_open = if settle > 0.0
        || matches!(
            scn.fill.as_ref().map(|f| &f.method),
            Some(FillMethod::Lattice { .. })
        ) {
        n0
    } else {
        w.particles.len() + scene.log.discharged
    };
    let flow = if scn.discharge == DischargeMode::Closed {
        None
    } else {
        steady_flow_rate(&series, n_at_open, scn.discharge == DischargeMode::Constant)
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
    Ok(Summary {
        scenario: scn.name.clone(),
        figure: scn.figure.clone(),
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
        discharged: scene.log.discharged,
        discharge_series: series,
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
        status,
        stop_reason: reason,
        started_from,
        state_saved,
        neighbour_builds: w.nl.builds,
        frames,
        recording: None,
    })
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
