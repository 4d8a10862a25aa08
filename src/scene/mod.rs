//! Running a scenario: a small driver with setup / before-step / after-step hooks, after
//! MercuryDPM's scene drivers.
//!
//! [`run`] builds the world from a [`Scenario`], installs the processes the scene needs
//! ([`Settle`], [`Gate`], [`Outflow`]), steps until the duration is reached, a stop is asked for
//! (Ctrl-C) or the guard trips, and sends a [`Message::Frame`] at the output frame rate to the
//! recorder through the given sender. It returns the [`Summary`].
//!
//! The scene layer: [`setup`] builds a [`Scene`] (the world with its processes and
//! measurements) from a scenario, [`run::run`] drives it. Its files: [`process`] (the hook
//! trait and the counters), the processes [`settle`], [`gate`], [`inflow`], [`outflow`],
//! [`strata`], the open [`boundary`], the lattice [`fill`], [`build`] (walls and beans of a
//! scenario) and [`placement`] (a start that cannot be right), [`saved`] states and the
//! settled-fill cache, the run [`guard`], the snapshots of a [`frame`], and [`run`].

pub mod boundary;
pub mod build;
pub mod fill;
pub mod frame;
pub mod gate;
pub mod guard;
pub mod inflow;
pub mod load;
pub mod outflow;
pub mod placement;
pub mod process;
pub mod run;
pub mod saved;
pub mod settle;
pub mod strata;

pub use guard::{escape_check, guard, EnergyGuard, Guard};
pub use process::{Process, RunLog, WARNING};
pub use run::{run, settled, RunOptions, StartFrom, Stop};
pub use saved::{check_start, fill_cache_key, fill_cache_path, SavedState, STATE_FORMAT};

use crate::config::silo::SIDE_WALLS;
use crate::config::DischargeMode;
use crate::config::{FillMethod, Scenario};
use crate::engine::World;
#[cfg(not(dim3))]
use crate::math::in_plane;
use crate::math::{along_up, Real};
use crate::measure::arch::ArchDetector;
use crate::measure::arch::Outlet;
use crate::measure::pressure::WallPressure;
use crate::scene::boundary::OpenBoundaries;
use crate::scene::inflow::{Band, Cross, Inflow};
use crate::scene::outflow::Outflow;
use crate::scene::strata::Strata;
#[cfg(dim3)]
use crate::{math::Vector, measure::arch::Hole};
use gate::Gate;
use saved::check_state_placement;
use settle::Settle;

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

/// The section of an inflow's band: a rectangle `depth` (m) deep along y, else a round
/// inlet in 3-D, the width across in 2-D.
fn inlet_cross(depth: Option<Real>) -> Cross {
    #[cfg(dim3)]
    return match depth {
        Some(d) => Cross::Rect {
            half_depth: 0.5 * d,
        },
        None => Cross::Round,
    };
    #[cfg(not(dim3))]
    {
        let _ = depth;
        Cross::Plane
    }
}

/// The whole horizontal section of the silo `s`, where discharged beans re-enter in constant
/// mass-flow mode: the cylinder's disc or the slot's rectangle in 3-D, the width in 2-D.
fn silo_cross(s: &crate::config::silo::Silo) -> Cross {
    #[cfg(dim3)]
    return inlet_cross(s.depth);
    #[cfg(not(dim3))]
    {
        let _ = s;
        Cross::Plane
    }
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
                inlet_depth_m,
                inlet_speed_m_s,
            } => {
                let s = silo.expect("validated: a fill has a silo");
                let dmax = fill.classes.iter().map(|c| c.diameter).fold(0.0, Real::max);
                let (x0, x1) = s.across();
                let c = 0.5 * (x0 + x1);
                let band = Band {
                    x0: c - 0.5 * inlet_width_m,
                    x1: c + 0.5 * inlet_width_m,
                    y0: s.height - 10.0 * dmax,
                    y1: s.height - 0.5 * dmax,
                    cross: inlet_cross(*inlet_depth_m),
                };
                procs.push(Box::new(Inflow::new(
                    rate_ml_s * 1e-6,
                    fill.classes.clone(),
                    band,
                    along_up(-inlet_speed_m_s),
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
        let (x0, x1) = s.across();
        procs.push(Box::new(Outflow::new(
            -scn.removal_depth,
            scn.discharge,
            // Over the whole section (in 3-D the cylinder's disc or the slot's rectangle).
            Band {
                x0,
                x1,
                y0: s.height - 3.0 * dmax,
                y1: s.height - 0.5 * dmax,
                cross: silo_cross(s),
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
    // In 3-D a round hole under the hopper, or the slot between the two hopper planes.
    #[cfg(dim3)]
    let arch = match (scn.arch, silo) {
        (Some(settings), Some(s)) => {
            let (hole, names): (_, &[&str]) = match s.depth {
                None => (
                    Hole::Round {
                        radius: s.outlet_radius(),
                    },
                    &["hopper"],
                ),
                Some(depth) => (
                    Hole::Slot {
                        half_x: s.outlet_radius(),
                        half_y: 0.5 * depth,
                    },
                    &["left_hopper", "right_hopper"],
                ),
            };
            let walls: Option<Vec<_>> = names
                .iter()
                .map(|n| {
                    w.walls
                        .find(scn.stand_in(n))
                        .map(|k| w.walls.list[k].clone())
                })
                .collect();
            walls.map(|walls| {
                ArchDetector::new(
                    Outlet {
                        centre: Vector::zeros(),
                        hole,
                        walls,
                    },
                    settings,
                    0.0,
                )
            })
        }
        _ => None,
    };
    #[cfg(not(dim3))]
    let arch = match (scn.arch, silo) {
        (Some(settings), Some(s)) => {
            let (xl, xr) = s.outlet_lips();
            let (lw, rw) = (w.walls.find("left_hopper"), w.walls.find("right_hopper"));
            match (lw, rw) {
                (Some(lw), Some(rw)) => Some(ArchDetector::new(
                    Outlet {
                        left: in_plane(xl, 0.0),
                        right: in_plane(xr, 0.0),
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
    // (Where a mesh replaces the side walls, beans through it are named as through it.)
    let (left, right) = (scn.stand_in(SIDE_WALLS.0), scn.stand_in(SIDE_WALLS.1));
    let boundaries = match (silo, w.walls.find(left), w.walls.find(right)) {
        (Some(s), Some(l), Some(r)) => {
            let (span, top) = footprint(s.span(), s.height, &w.walls.list[l]);
            OpenBoundaries::silo(span, top, (l, r))
        }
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
        check_mesh_reach(&self.world)?;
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

/// A state from another scenario may hold beans larger than this scenario's: a mesh wall,
/// whose grid looks for beans up to the scenario's largest (plus the skin), would miss them.
fn check_mesh_reach(w: &World) -> Result<(), String> {
    #[cfg(dim3)]
    for wall in &w.walls.list {
        if let crate::walls::Shape::Mesh(m) = &wall.shape {
            let largest = w.particles.radius.iter().copied().fold(0.0, Real::max);
            let fits = m.reach() - w.nl.skin;
            if largest > fits * (1.0 + 1e-12) {
                return Err(format!(
                    "the state holds a bean of radius {largest} m, larger than this scenario's beans (up to {fits} m), for which the mesh wall \"{}\" was made: give `[particles] classes` (or `[[bodies]]`) the state's largest size",
                    wall.name
                ));
            }
        }
    }
    let _ = w;
    Ok(())
}

/// The footprint (m) and height (m) within which a bean can only have left through the side
/// wall `wall`: the silo's, or, where a mesh stands in for the side walls, the round footprint
/// about the axis that holds all of the mesh, up to its top (a CAD silo need not be round).
fn footprint(span: Real, height: Real, wall: &crate::walls::Wall) -> (Real, Real) {
    if !wall.is_mesh() {
        return (span, height);
    }
    let (lo, hi) = wall.bounds();
    let far = |d: usize| lo[d].abs().max(hi[d].abs());
    let across = 2.0
        * (0..crate::math::DIM)
            .filter(|&d| d != crate::math::UP)
            .map(|d| far(d) * far(d))
            .sum::<Real>()
            .sqrt();
    (span.max(across), height.max(hi[crate::math::UP]))
}
