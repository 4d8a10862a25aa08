//! A scene's hooks into the step loop (MercuryDPM's actionsBeforeTimeStep / AfterTimeStep) and
//! the counters its processes keep.

use crate::engine::World;
use crate::math::Real;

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
    /// silo, out of a scene without a wall on that side; see [`crate::scene::boundary`]).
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
