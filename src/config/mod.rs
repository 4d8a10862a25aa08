//! Scenario files (TOML) read into a validated [`Scenario`] in SI units: geometry, materials,
//! particles, time stepping, processes and output.
//!
//! Reading is strict: an unknown key, a wrong type, a key without its unit suffix, a negative
//! size or an outlet wider than the silo each give a [`ScenarioError`] that names the key, its
//! line and what to do ([`read`], section by section). Every physical key carries its unit in
//! its name (`width_m`, `dt_s`, `kn_n_per_m`, ...). What needs more than the file is done
//! after reading: `dt_s = "auto"` is resolved from the contacts ([`time_step`]), and the
//! scene layer checks the start's placement ([`crate::scene::load`]). [`check`] prints the
//! numbers a scenario implies.

pub mod check;
pub mod errors;
pub(crate) mod fields;
pub mod materials;
pub mod read;
#[cfg(dim3)]
mod read_mesh;
mod read_silo;
mod read_walls;
pub(crate) mod schema;
pub mod silo;
#[cfg(dim3)]
pub mod silo3d;
#[cfg(dim3)]
pub mod slot;
pub mod time_step;

pub use errors::ScenarioError;

use crate::contact::{ContactLaw, Damping};
use crate::engine::particles::{MassModel, ParticleInit};
use crate::integrate::Integrator;
use crate::math::{Real, Vector};
use crate::walls::Wall;
use silo::Silo;

/// Table 1's particle-particle column (stiffnesses N/m, friction), damping left to the file.
pub const TABLE1_PP: (Real, Real, Real) = (2.8322e4, 2.5740e4, 0.33);

/// Table 1's particle-wall column.
pub const TABLE1_PW: (Real, Real, Real) = (5.6645e4, 4.5314e4, 0.35);

/// How the silo gets its particles.
#[derive(Clone, Debug, PartialEq)]
pub enum FillMethod {
    /// A hexagonal lattice that settles with the gate closed before t = 0.
    Lattice {
        /// Settling time before t = 0 (s).
        settle_s: Real,
        /// Damping used while settling, if different from the production one.
        settle_damping: Option<Damping>,
    },
    /// Particles enter at the top at a volume rate from t = 0 (gate closed).
    Inflow {
        /// Volume rate (ml/s).
        rate_ml_s: Real,
        /// Width of the inlet, centred over the silo (m): in 3-D along x, or the round
        /// inlet's diameter.
        inlet_width_m: Real,
        /// In 3-D the rectangular inlet's extent along y (m), centred on the axis; `None`: a
        /// round inlet (3-D), the width across (2-D).
        inlet_depth_m: Option<Real>,
        /// Downward speed of entering particles (m/s).
        inlet_speed_m_s: Real,
    },
    /// Start from a saved state (`siloflow run --save-state`).
    State {
        /// The state file.
        path: std::path::PathBuf,
    },
}

/// How the initial particles are made.
#[derive(Clone, Debug, PartialEq)]
pub struct Fill {
    /// Size classes (diameter m, count).
    pub classes: Vec<SizeClass>,
    /// How they are placed.
    pub method: FillMethod,
    /// Seed of the size shuffle.
    pub seed: u64,
}

/// Wall pressure measurement (eq. 18 binned on segments, Fig. 2).
#[derive(Clone, Debug, PartialEq)]
pub struct PressureConfig {
    /// Segments per wall.
    pub segments: usize,
    /// Slice thickness turning N/m into Pa (m).
    pub thickness_m: Real,
    /// Summary averaging window (s).
    pub window: (Real, Real),
}

/// A validated scenario, in SI units.
#[derive(Clone, Debug)]
pub struct Scenario {
    /// Name (file stem by default).
    pub name: String,
    /// Free-text description.
    pub description: String,
    /// Figure of the paper reproduced, if any.
    pub figure: Option<String>,
    /// Time step (s).
    pub dt: Real,
    /// Duration after t = 0 (s).
    pub duration: Real,
    /// Integrator.
    pub integrator: Integrator,
    /// The silo, if the scene has one.
    pub silo: Option<Silo>,
    /// Removal depth below the outlet plane (m).
    pub removal_depth: Real,
    /// Upward surface velocity of the silo's side walls (m/s, eq. 17's v_w): the walls slide
    /// past the beans, so the wall friction is fully mobilised upwards on them (Janssen's
    /// assumption); 0 for still walls.
    pub wall_slide: Real,
    /// Particle density (kg/m^3).
    pub density: Real,
    /// Mass model of the 2-D particles.
    pub mass_model: MassModel,
    /// Lattice fill of the silo, if any.
    pub fill: Option<Fill>,
    /// The named material the laws start from (`[materials] name`; "" for none).
    pub material: &'static str,
    /// Particle-particle law.
    pub pp: ContactLaw,
    /// Particle-wall law.
    pub pw: ContactLaw,
    /// Extra walls (m).
    pub walls: Vec<Wall>,
    /// The silo's walls that mesh walls take the place of (`[[walls]] replaces`): each silo
    /// wall's name with the mesh's.
    pub replaced_walls: Vec<(String, String)>,
    /// Explicit particles.
    pub bodies: Vec<ParticleInit>,
    /// Gravity (m/s^2).
    pub gravity: Vector,
    /// Output frame rate (1/s of simulated time).
    pub frame_rate: Real,
    /// Verlet skin (m).
    pub skin: Real,
    /// What happens at the outlet.
    pub discharge: DischargeMode,
    /// Strata layer height at the discharge start (m), if coloured.
    pub strata_layer_m: Option<Real>,
    /// Alternate the strata of inflowing particles every this many seconds, if set.
    pub strata_fill_period_s: Option<Real>,
    /// Wall pressure measurement, if any.
    pub pressure: Option<PressureConfig>,
    /// Arch detection over the outlet (discharges; on by default).
    pub arch: Option<crate::measure::arch::ArchSettings>,
    /// Record the contact force network at every frame.
    pub force_network: bool,
    /// Mark contacts whose overlap exceeds this fraction of the smaller radius.
    pub overlap_mark_ratio: Option<Real>,
    /// `dt_s = "auto"`: (steps per shortest contact, fraction of the stable dt) it was made from.
    pub dt_auto: Option<(Real, Real)>,
}

/// One size class of a fill: diameter (m) and count.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SizeClass {
    /// Diameter (m).
    pub diameter: Real,
    /// Number of particles.
    pub count: usize,
}

/// Where a discharged particle goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DischargeMode {
    /// Varied mass-flow: removed (counted) below the outlet.
    Varied,
    /// Constant mass-flow: re-enters at the top and falls onto the free surface.
    Constant,
    /// The gate stays closed.
    Closed,
}

impl Scenario {
    /// Diameters of the size classes (the fill's, then one class for explicit bodies).
    pub fn class_diameters(&self) -> Vec<Real> {
        let mut d: Vec<Real> = self
            .fill
            .iter()
            .flat_map(|f| f.classes.iter().map(|c| c.diameter))
            .collect();
        if let Some(b) = self.bodies.first() {
            d.push(2.0 * b.radius);
        }
        d
    }
}

/// The `dimension` a scenario file's text names (2 when it names none or cannot be read), to
/// pick the engine that reads it.
pub fn dimension_of(src: &str) -> i64 {
    src.parse::<toml::Table>()
        .ok()
        .and_then(|t| t.get("dimension").and_then(|d| d.as_integer()))
        .unwrap_or(2)
}
