//! The run summary written beside the recording as `NAME.summary.json`.

use serde::Serialize;

/// One point of the discharge curve.
#[derive(Clone, Debug, Serialize)]
pub struct DischargePoint {
    /// Time (s).
    pub t_s: f64,
    /// Particles discharged by then.
    pub count: usize,
    /// Mass discharged by then (kg).
    pub mass_kg: f64,
}

/// What a run did, in numbers.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    /// Scenario name.
    pub scenario: String,
    /// Figure of the paper it reproduces.
    pub figure: Option<String>,
    /// Spatial dimension.
    pub dimension: usize,
    /// Integrator name.
    pub integrator: String,
    /// Time step (s).
    pub dt: f64,
    /// Steps taken (settling included).
    pub steps: u64,
    /// Simulated time at the end (s); the discharge starts at 0.
    pub sim_time_s: f64,
    /// Settling time before t = 0 (s).
    pub settle_time_s: f64,
    /// Wall-clock time of the stepping (s).
    pub wall_time_s: f64,
    /// Particle-steps per wall-clock second.
    pub particle_steps_per_s: f64,
    /// Threads used.
    pub threads: usize,
    /// Particles at the start.
    pub particles_initial: usize,
    /// Particles at the end.
    pub particles_final: usize,
    /// Particles discharged.
    pub discharged: usize,
    /// Discharge curve (time, count, mass), at the output frame rate.
    pub discharge_series: Vec<DischargePoint>,
    /// "varied", "constant" or "closed".
    pub discharge_mode: String,
    /// Mean discharge rate over the steady part (kg/s), see `scene::steady_flow_rate`.
    pub mean_flow_rate_kg_s: Option<f64>,
    /// The same in particles per second.
    pub mean_flow_rate_particles_s: Option<f64>,
    /// Time window of that fit (s).
    pub flow_rate_window_s: Option<[f64; 2]>,
    /// Particles inserted by an inflow.
    pub inserted: usize,
    /// Particles that re-entered at the top (constant mass flow).
    pub reinserted: usize,
    /// Beans removed because they left through an open boundary: over the top of the silo, or
    /// out of a scene without a wall on that side (each with a warning event).
    pub lost: usize,
    /// Per wall segment: mean normal and shear pressure over the window.
    pub wall_segments: Vec<crate::measure::pressure::SegmentSummary>,
    /// Arches detected over the outlet.
    pub arch_events: Vec<crate::measure::arch::ArchEvent>,
    /// Mean normal pressure along the bottom (hopper) walls, C to D of Fig. 2 (Pa).
    pub bottom_wall_mean_normal_pressure_pa: Option<f64>,
    /// Thickness turning N/m into Pa (m).
    pub pressure_thickness_m: Option<f64>,
    /// Averaging window of the pressures (s).
    pub pressure_window_s: Option<[f64; 2]>,
    /// Mass model of the 2-D particles.
    pub mass_model: String,
    /// Damping readings (particle-particle, particle-wall).
    pub damping: [String; 2],
    /// "completed", "interrupted" or "blown_up".
    pub status: String,
    /// Why the run stopped early, if it did.
    pub stop_reason: Option<String>,
    /// What the run started from: the scenario, a cached settled fill or a saved state.
    pub started_from: String,
    /// Where the final state was saved, if asked.
    pub state_saved: Option<String>,
    /// Neighbour-list rebuilds during the run (including any restored from a state).
    pub neighbour_builds: u64,
    /// Output frames written.
    pub frames: u64,
    /// The recording, if one was written.
    pub recording: Option<String>,
}
