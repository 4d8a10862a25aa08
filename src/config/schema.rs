//! The scenario file's schema as serde reads it: every section and key, unknown keys refused.
//! [`super::read`] turns it into a validated [`super::Scenario`].

use crate::math::Real;
use serde::Deserialize;

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
pub(crate) struct File {
    pub(crate) name: Option<String>,
    pub(crate) description: Option<String>,
    /// Which figure of the paper the scenario reproduces ("Fig. 6"), if any.
    pub(crate) figure: Option<String>,
    pub(crate) dimension: Option<u32>,
    pub(crate) time: TimeSec,
    pub(crate) silo: Option<SiloSec>,
    pub(crate) particles: Option<ParticlesSec>,
    pub(crate) materials: Option<MaterialsSec>,
    #[serde(default)]
    pub(crate) walls: Vec<WallSec>,
    #[serde(default)]
    pub(crate) bodies: Vec<BodySec>,
    pub(crate) gravity_m_s2: Option<Vec<Real>>,
    pub(crate) output: Option<OutputSec>,
    pub(crate) neighbour: Option<NeighbourSec>,
    pub(crate) discharge: Option<DischargeSec>,
    pub(crate) strata: Option<StrataSec>,
    pub(crate) pressure: Option<PressureSec>,
    pub(crate) arch: Option<ArchSec>,
    pub(crate) view: Option<ViewSec>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(crate) struct ArchSec {
    pub(crate) detect: Option<bool>,
    pub(crate) window_s: Option<Real>,
    pub(crate) rest_speed_m_s: Option<Real>,
    pub(crate) stop_when_held_s: Option<Real>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(crate) struct ViewSec {
    pub(crate) force_network: Option<bool>,
    pub(crate) overlap_mark_ratio: Option<Real>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(crate) struct DischargeSec {
    pub(crate) mode: String,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(crate) struct StrataSec {
    pub(crate) layer_height_m: Option<Real>,
    pub(crate) fill_period_s: Option<Real>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(crate) struct PressureSec {
    pub(crate) segments: Option<i64>,
    pub(crate) thickness_m: Option<Real>,
    pub(crate) average_from_s: Option<Real>,
    pub(crate) average_to_s: Option<Real>,
}

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
pub(crate) struct TimeSec {
    pub(crate) dt_s: DtSec,
    pub(crate) duration_s: Real,
    pub(crate) integrator: Option<String>,
    /// With dt_s = "auto": time steps per shortest contact (accuracy target).
    pub(crate) auto_steps_per_contact: Option<Real>,
    /// With dt_s = "auto": at most this fraction of the stable dt.
    pub(crate) auto_stability_fraction: Option<Real>,
    pub(crate) auto_accuracy: Option<String>,
}

/// `dt_s`: seconds, or the word "auto"; anything else is reported with the key.
#[derive(Debug)]
pub(crate) enum DtSec {
    Value(Real),
    Word(String),
    Other(String),
}

impl Default for DtSec {
    fn default() -> Self {
        DtSec::Value(0.0)
    }
}

impl<'de> Deserialize<'de> for DtSec {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        Ok(match toml::Value::deserialize(d)? {
            toml::Value::Float(f) => DtSec::Value(f),
            toml::Value::Integer(i) => DtSec::Value(i as Real),
            toml::Value::String(s) => DtSec::Word(s),
            other => DtSec::Other(other.type_str().to_string()),
        })
    }
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(crate) struct SiloSec {
    /// `"round"` (default) or `"slot"`, 3-D.
    pub(crate) shape: Option<String>,
    /// Inner width (m), 2-D and the 3-D slot.
    pub(crate) width_m: Option<Real>,
    /// Depth between the slot's front and back walls (m), 3-D slot.
    pub(crate) depth_m: Option<Real>,
    /// Inner diameter of the cylinder (m), 3-D.
    pub(crate) diameter_m: Option<Real>,
    pub(crate) height_m: Real,
    pub(crate) hopper_angle_deg: Real,
    pub(crate) angle_from: Option<String>,
    /// Outlet width (m), 2-D and the 3-D slot.
    pub(crate) outlet_width_m: Option<Real>,
    /// Outlet diameter (m), 3-D.
    pub(crate) outlet_diameter_m: Option<Real>,
    /// Depth below the outlet plane at which discharged particles are removed (m).
    pub(crate) removal_depth_m: Option<Real>,
    /// Upward surface speed of the side walls past the beans (m/s); 0 by default.
    pub(crate) wall_slide_m_s: Option<Real>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(crate) struct ParticlesSec {
    pub(crate) density_kg_m3: Real,
    pub(crate) mass_model: Option<String>,
    pub(crate) thickness_m: Option<Real>,
    pub(crate) seed: Option<u64>,
    #[serde(default)]
    pub(crate) classes: Vec<ClassSec>,
    pub(crate) fill: Option<FillSec>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(crate) struct ClassSec {
    pub(crate) diameter_m: Real,
    pub(crate) count: i64,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(crate) struct FillSec {
    pub(crate) method: String,
    pub(crate) settle_s: Option<Real>,
    pub(crate) settle_damping: Option<DampingSec>,
    pub(crate) rate_ml_s: Option<Real>,
    pub(crate) inlet_width_m: Option<Real>,
    /// The round inlet's diameter (m), 3-D.
    pub(crate) inlet_diameter_m: Option<Real>,
    /// The rectangular inlet's extent along y (m), 3-D.
    pub(crate) inlet_depth_m: Option<Real>,
    pub(crate) inlet_speed_m_s: Option<Real>,
    pub(crate) state_file: Option<String>,
}

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
pub(crate) struct MaterialsSec {
    /// A named material ([`super::materials`]) giving every key's default.
    pub(crate) name: Option<String>,
    pub(crate) particle_particle: Option<MaterialSec>,
    pub(crate) particle_wall: Option<MaterialSec>,
}

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
pub(crate) struct MaterialSec {
    pub(crate) kn_n_per_m: Option<Real>,
    pub(crate) ks_n_per_m: Option<Real>,
    pub(crate) mu: Option<Real>,
    /// Rolling friction coefficient mu_r (-), 0 (no rolling resistance) by default.
    pub(crate) rolling_friction: Option<Real>,
    pub(crate) damping: Option<DampingSec>,
}

#[derive(Deserialize, Debug, Clone, Copy)]
#[serde(deny_unknown_fields)]
pub(crate) struct DampingSec {
    pub(crate) eta_n_s_per_m: Option<Real>,
    pub(crate) gamma_per_s: Option<Real>,
    pub(crate) restitution: Option<Real>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(crate) struct WallSec {
    pub(crate) name: Option<String>,
    /// A segment's ends (2-D).
    pub(crate) a_m: Option<Vec<Real>>,
    pub(crate) b_m: Option<Vec<Real>>,
    /// A rectangle's corner and perpendicular edges from it (3-D).
    pub(crate) corner_m: Option<Vec<Real>>,
    pub(crate) edge_a_m: Option<Vec<Real>>,
    pub(crate) edge_b_m: Option<Vec<Real>>,
    /// A triangle mesh's STL file, relative to the scenario's folder (3-D).
    pub(crate) stl: Option<String>,
    /// Metres per STL unit (1 by default; 0.001 for a file in millimetres).
    pub(crate) stl_unit_m: Option<Real>,
    /// Shift of the mesh after scaling (m).
    pub(crate) offset_m: Option<Vec<Real>>,
    /// The silo's walls a mesh takes the place of ("hopper", "wall", ...).
    pub(crate) replaces: Option<Vec<String>>,
    pub(crate) velocity_m_s: Option<Vec<Real>>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(crate) struct BodySec {
    pub(crate) diameter_m: Real,
    pub(crate) position_m: Vec<Real>,
    pub(crate) velocity_m_s: Option<Vec<Real>>,
    pub(crate) spin_rad_s: Option<Numbers>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(crate) struct OutputSec {
    pub(crate) frame_rate_hz: Option<Real>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(crate) struct NeighbourSec {
    pub(crate) skin_m: Option<Real>,
}

/// A number or a list of numbers (a spin: one about z in 2-D, three components in 3-D).
#[derive(Deserialize, Debug, Clone)]
#[serde(untagged)]
pub(crate) enum Numbers {
    /// A single number.
    One(Real),
    /// A list.
    Many(Vec<Real>),
}
