//! Scenario files (TOML): geometry, materials, particles, time stepping, output.
//!
//! Parsing is strict: an unknown key, a wrong type, a key without its unit suffix, a negative
//! size, an outlet wider than the silo or particles that cannot fit each give a
//! [`ScenarioError`] that names the key, its line, and what to do. Every physical key carries
//! its unit in its name (`width_m`, `dt_s`, `kn_n_per_m`, ...). A validated file becomes a
//! [`Scenario`] in SI units, from which [`Scenario::build_world`] makes the world.

use crate::contact::{ContactLaw, Damping};
use crate::fill::{lattice_fill, SizeClass};
use crate::integrator::Integrator;
use crate::math::{Real, Vector};
use crate::particles::{MassModel, ParticleInit, Particles};
use crate::placement::{worst_overlap, Other, PLACED_TOLERANCE};
use crate::silo::{AngleFrom, Silo};
use crate::walls::{Wall, Walls};
use crate::world::World;
use serde::Deserialize;
use std::fmt;
use std::path::Path;

/// A scenario that could not be read, with where and how to fix it.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioError {
    /// Dotted key, e.g. `silo.outlet_width_m`.
    pub key: String,
    /// 1-based line in the file, when known.
    pub line: Option<usize>,
    /// What is wrong and what to do.
    pub message: String,
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some(l) => write!(
                f,
                "scenario error at `{}` (line {}): {}",
                self.key, l, self.message
            ),
            None => write!(f, "scenario error at `{}`: {}", self.key, self.message),
        }
    }
}

impl std::error::Error for ScenarioError {}

// ---------------------------------------------------------------- file schema (serde) ----

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
struct File {
    name: Option<String>,
    description: Option<String>,
    /// Which figure of the paper the scenario reproduces ("Fig. 6"), if any.
    figure: Option<String>,
    dimension: Option<u32>,
    time: TimeSec,
    silo: Option<SiloSec>,
    particles: Option<ParticlesSec>,
    materials: Option<MaterialsSec>,
    #[serde(default)]
    walls: Vec<WallSec>,
    #[serde(default)]
    bodies: Vec<BodySec>,
    gravity_m_s2: Option<Vec<Real>>,
    output: Option<OutputSec>,
    neighbour: Option<NeighbourSec>,
    discharge: Option<DischargeSec>,
    strata: Option<StrataSec>,
    pressure: Option<PressureSec>,
    arch: Option<ArchSec>,
    view: Option<ViewSec>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct ArchSec {
    detect: Option<bool>,
    window_s: Option<Real>,
    rest_speed_m_s: Option<Real>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct ViewSec {
    force_network: Option<bool>,
    overlap_mark_ratio: Option<Real>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct DischargeSec {
    mode: String,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct StrataSec {
    layer_height_m: Option<Real>,
    fill_period_s: Option<Real>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct PressureSec {
    segments: Option<i64>,
    thickness_m: Option<Real>,
    average_from_s: Option<Real>,
    average_to_s: Option<Real>,
}

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
struct TimeSec {
    dt_s: DtSec,
    duration_s: Real,
    integrator: Option<String>,
    /// With dt_s = "auto": time steps per shortest contact (accuracy target).
    auto_steps_per_contact: Option<Real>,
    /// With dt_s = "auto": at most this fraction of the stable dt.
    auto_stability_fraction: Option<Real>,
}

/// `dt_s`: seconds, or the word "auto"; anything else is reported with the key.
#[derive(Debug)]
enum DtSec {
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
struct SiloSec {
    width_m: Real,
    height_m: Real,
    hopper_angle_deg: Real,
    angle_from: Option<String>,
    outlet_width_m: Real,
    /// Depth below the outlet plane at which discharged particles are removed (m).
    removal_depth_m: Option<Real>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct ParticlesSec {
    density_kg_m3: Real,
    mass_model: Option<String>,
    thickness_m: Option<Real>,
    seed: Option<u64>,
    #[serde(default)]
    classes: Vec<ClassSec>,
    fill: Option<FillSec>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct ClassSec {
    diameter_m: Real,
    count: i64,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct FillSec {
    method: String,
    settle_s: Option<Real>,
    settle_damping: Option<DampingSec>,
    rate_ml_s: Option<Real>,
    inlet_width_m: Option<Real>,
    inlet_speed_m_s: Option<Real>,
    state_file: Option<String>,
}

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
struct MaterialsSec {
    particle_particle: Option<MaterialSec>,
    particle_wall: Option<MaterialSec>,
}

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
struct MaterialSec {
    kn_n_per_m: Option<Real>,
    ks_n_per_m: Option<Real>,
    mu: Option<Real>,
    damping: Option<DampingSec>,
}

#[derive(Deserialize, Debug, Clone, Copy)]
#[serde(deny_unknown_fields)]
struct DampingSec {
    eta_n_s_per_m: Option<Real>,
    gamma_per_s: Option<Real>,
    restitution: Option<Real>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct WallSec {
    name: Option<String>,
    a_m: Vec<Real>,
    b_m: Vec<Real>,
    velocity_m_s: Option<Vec<Real>>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct BodySec {
    diameter_m: Real,
    position_m: Vec<Real>,
    velocity_m_s: Option<Vec<Real>>,
    spin_rad_s: Option<Real>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct OutputSec {
    frame_rate_hz: Option<Real>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct NeighbourSec {
    skin_m: Option<Real>,
}

// ---------------------------------------------------------------- validated scenario ----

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
        /// Width of the inlet, centred over the silo (m).
        inlet_width_m: Real,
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
    /// Particle density (kg/m^3).
    pub density: Real,
    /// Mass model of the 2-D particles.
    pub mass_model: MassModel,
    /// Lattice fill of the silo, if any.
    pub fill: Option<Fill>,
    /// Particle-particle law.
    pub pp: ContactLaw,
    /// Particle-wall law.
    pub pw: ContactLaw,
    /// Extra walls (m).
    pub walls: Vec<Wall>,
    /// Explicit particles.
    pub bodies: Vec<ParticleInit>,
    /// Gravity (m/s^2).
    pub gravity: Vector,
    /// Output frame rate (1/s of simulated time).
    pub frame_rate: Real,
    /// Verlet skin (m).
    pub skin: Real,
    /// What happens at the outlet.
    pub discharge: crate::inflow::DischargeMode,
    /// Strata layer height at the discharge start (m), if coloured.
    pub strata_layer_m: Option<Real>,
    /// Alternate the strata of inflowing particles every this many seconds, if set.
    pub strata_fill_period_s: Option<Real>,
    /// Wall pressure measurement, if any.
    pub pressure: Option<PressureConfig>,
    /// Arch detection over the outlet (discharges; on by default).
    pub arch: Option<crate::arch::ArchSettings>,
    /// Record the contact force network at every frame.
    pub force_network: bool,
    /// Mark contacts whose overlap exceeds this fraction of the smaller radius.
    pub overlap_mark_ratio: Option<Real>,
    /// `dt_s = "auto"`: (steps per shortest contact, fraction of the stable dt) it was made from.
    pub dt_auto: Option<(Real, Real)>,
}

fn line_of(src: &str, path: &[&str]) -> Option<usize> {
    let doc = toml_edit::ImDocument::parse(src).ok()?;
    let mut item = doc.as_item();
    let mut span = None;
    for seg in path {
        let next = if let Ok(i) = seg.parse::<usize>() {
            item.get(i)
        } else {
            if let Some(t) = item.as_table_like() {
                if let Some((k, _)) = t.get_key_value(seg) {
                    span = k.span().or(span);
                }
            }
            item.get(*seg)
        };
        match next {
            Some(n) => {
                item = n;
                span = item.span().or(span);
            }
            None => break,
        }
    }
    let off = span?.start;
    Some(src[..off.min(src.len())].matches('\n').count() + 1)
}

struct Ctx<'a> {
    src: &'a str,
}

impl Ctx<'_> {
    fn err(&self, key: &str, msg: impl Into<String>) -> ScenarioError {
        let path: Vec<&str> = key.split('.').collect();
        ScenarioError {
            key: key.to_string(),
            line: line_of(self.src, &path),
            message: msg.into(),
        }
    }

    fn positive(&self, key: &str, v: Real) -> Result<Real, ScenarioError> {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(self.err(key, format!("must be a positive number, got {v}")))
        }
    }

    fn non_negative(&self, key: &str, v: Real) -> Result<Real, ScenarioError> {
        if v.is_finite() && v >= 0.0 {
            Ok(v)
        } else {
            Err(self.err(key, format!("must be zero or positive, got {v}")))
        }
    }

    fn vec2(&self, key: &str, v: &[Real]) -> Result<Vector, ScenarioError> {
        if v.len() != 2 || v.iter().any(|x| !x.is_finite()) {
            return Err(self.err(
                key,
                format!("must be two finite numbers [x, y] in a 2-D scenario, got {v:?}"),
            ));
        }
        Ok(Vector::new(v[0], v[1]))
    }

    fn damping(&self, key: &str, d: Option<DampingSec>) -> Result<Damping, ScenarioError> {
        let Some(d) = d else {
            return Err(self.err(
                key,
                "is required: give exactly one of `eta_n_s_per_m` (absolute, N s/m), `gamma_per_s` \
                 (mass-scaled, eta = gamma m*) or `restitution` (0 < e <= 1); Table 1's \"N/m\" needs \
                 a reading, see README \"Damping\"",
            ));
        };
        let n = d.eta_n_s_per_m.is_some() as u8
            + d.gamma_per_s.is_some() as u8
            + d.restitution.is_some() as u8;
        if n != 1 {
            return Err(self.err(
                key,
                "give exactly one of `eta_n_s_per_m`, `gamma_per_s` or `restitution`",
            ));
        }
        if let Some(e) = d.eta_n_s_per_m {
            return Ok(Damping::Eta(
                self.non_negative(&format!("{key}.eta_n_s_per_m"), e)?,
            ));
        }
        if let Some(g) = d.gamma_per_s {
            return Ok(Damping::Gamma(
                self.non_negative(&format!("{key}.gamma_per_s"), g)?,
            ));
        }
        let e = d.restitution.unwrap();
        if !(e > 0.0 && e <= 1.0) {
            return Err(self.err(
                &format!("{key}.restitution"),
                format!("must be in (0, 1], got {e}"),
            ));
        }
        Ok(Damping::Restitution(e))
    }

    fn material(
        &self,
        key: &str,
        m: Option<MaterialSec>,
        table: (Real, Real, Real),
    ) -> Result<ContactLaw, ScenarioError> {
        let m = m.unwrap_or_default();
        let kn = self.positive(
            &format!("{key}.kn_n_per_m"),
            m.kn_n_per_m.unwrap_or(table.0),
        )?;
        let ks = self.non_negative(
            &format!("{key}.ks_n_per_m"),
            m.ks_n_per_m.unwrap_or(table.1),
        )?;
        let mu = self.non_negative(&format!("{key}.mu"), m.mu.unwrap_or(table.2))?;
        let damping = self.damping(&format!("{key}.damping"), m.damping)?;
        Ok(ContactLaw {
            kn,
            ks,
            mu,
            damping,
        })
    }
}

impl Ctx<'_> {
    /// Refuses a start whose placed beans (the lattice fill, then the bodies) overlap a wall or
    /// each other beyond [`PLACED_TOLERANCE`] (see [`crate::placement`]).
    fn placement(&self, scn: &Scenario) -> Result<(), ScenarioError> {
        let p = scn.initial_particles();
        let walls = scn.all_walls();
        let lattice = p.len() - scn.bodies.len();
        let Some(o) = worst_overlap(&p.pos, &p.radius, &walls, PLACED_TOLERANCE) else {
            return Ok(());
        };
        let name = |j: usize| {
            if j >= lattice {
                format!("bodies.{}", j - lattice)
            } else {
                format!(
                    "lattice bean {j} at ({:.4}, {:.4}) m",
                    p.pos[j].x, p.pos[j].y
                )
            }
        };
        let what = o.describe(&walls, PLACED_TOLERANCE, name);
        if o.bean >= lattice {
            let i = o.bean - lattice;
            return Err(self.err(
                &format!("bodies.{i}.position_m"),
                format!("body {i} {what}: {}", o.advice()),
            ));
        }
        let fix = match o.other {
            Other::Wall(_) => "an extra `[[walls]]` segment crosses the lattice fill: move it out of the silo, or give these beans as `[[bodies]]`",
            Other::Bean(_) => "a body lies in the lattice fill (it fills the silo bottom-up): move the body above the fill or out of the silo",
        };
        Err(self.err("particles.fill", format!("{} {what}: {fix}", name(o.bean))))
    }
}

impl Scenario {
    /// Reads and validates a scenario file.
    pub fn from_path(path: &Path) -> Result<Scenario, ScenarioError> {
        let src = std::fs::read_to_string(path).map_err(|e| ScenarioError {
            key: path.display().to_string(),
            line: None,
            message: format!("cannot read the file: {e}"),
        })?;
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        Scenario::from_str(&src, &stem)
    }

    /// Parses and validates scenario text; `default_name` is used when it has no `name`.
    pub fn from_str(src: &str, default_name: &str) -> Result<Scenario, ScenarioError> {
        let file: File = toml::from_str(src).map_err(|e| {
            let line = e
                .span()
                .map(|s| src[..s.start.min(src.len())].matches('\n').count() + 1);
            let mut msg = e.message().to_string();
            if msg.contains("unknown field") {
                msg.push_str(
                    "; every physical key carries its unit (e.g. `width_m`, `dt_s`, `kn_n_per_m`): \
                     see README \"Scenario files\" for the keys of each section",
                );
            }
            ScenarioError {
                key: key_at(src, e.span()),
                line,
                message: msg,
            }
        })?;
        let cx = Ctx { src };
        if let Some(d) = file.dimension {
            if d != 2 {
                return Err(cx.err(
                    "dimension",
                    format!(
                        "only 2-D scenes run today (got {d}); 3-D is planned from the same engine"
                    ),
                ));
            }
        }
        let auto = match &file.time.dt_s {
            DtSec::Word(w) if w == "auto" => Some((
                cx.positive(
                    "time.auto_steps_per_contact",
                    file.time.auto_steps_per_contact.unwrap_or(50.0),
                )?,
                cx.positive(
                    "time.auto_stability_fraction",
                    file.time.auto_stability_fraction.unwrap_or(0.5),
                )?,
            )),
            DtSec::Word(w) => {
                return Err(cx.err(
                    "time.dt_s",
                    format!("\"{w}\": give a time step in seconds or \"auto\""),
                ))
            }
            DtSec::Other(t) => {
                return Err(cx.err(
                    "time.dt_s",
                    format!("expected a time step in seconds or \"auto\", got a {t}"),
                ))
            }
            DtSec::Value(_) => {
                if file.time.auto_steps_per_contact.is_some()
                    || file.time.auto_stability_fraction.is_some()
                {
                    return Err(cx.err("time.dt_s", "auto_steps_per_contact / auto_stability_fraction only apply with dt_s = \"auto\""));
                }
                None
            }
        };
        if let Some((_, f)) = auto {
            if f > 1.0 {
                return Err(cx.err(
                    "time.auto_stability_fraction",
                    format!("must be at most 1, got {f}"),
                ));
            }
        }
        let dt = match file.time.dt_s {
            DtSec::Value(v) => cx.positive("time.dt_s", v)?,
            _ => 1e-6, // "auto": replaced below once the contacts are known
        };
        let duration = cx.non_negative("time.duration_s", file.time.duration_s)?;
        let integrator = match &file.time.integrator {
            None => Integrator::VelocityVerlet,
            Some(s) => Integrator::from_name(s).ok_or_else(|| {
                cx.err(
                    "time.integrator",
                    format!(
                        "unknown integrator \"{s}\"; use one of {}",
                        Integrator::NAMES
                    ),
                )
            })?,
        };
        let mats = file.materials.unwrap_or_default();
        let pp = cx.material(
            "materials.particle_particle",
            mats.particle_particle,
            TABLE1_PP,
        )?;
        let pw = cx.material("materials.particle_wall", mats.particle_wall, TABLE1_PW)?;

        let silo = match &file.silo {
            None => None,
            Some(s) => {
                let width = cx.positive("silo.width_m", s.width_m)?;
                let height = cx.positive("silo.height_m", s.height_m)?;
                let outlet = cx.positive("silo.outlet_width_m", s.outlet_width_m)?;
                if outlet >= width {
                    return Err(cx.err(
                        "silo.outlet_width_m",
                        format!(
                            "the outlet ({outlet} m) must be narrower than the silo ({width} m)"
                        ),
                    ));
                }
                let angle_from = match s.angle_from.as_deref() {
                    None | Some("horizontal") => AngleFrom::Horizontal,
                    Some("vertical") => AngleFrom::Vertical,
                    Some(o) => {
                        return Err(cx.err(
                            "silo.angle_from",
                            format!("\"{o}\": use \"horizontal\" or \"vertical\""),
                        ))
                    }
                };
                let a = s.hopper_angle_deg;
                if !(0.0..90.0).contains(&a) {
                    return Err(cx.err(
                        "silo.hopper_angle_deg",
                        format!("must be at least 0 (a flat bottom) and below 90 degrees, got {a}"),
                    ));
                }
                let silo = Silo {
                    width,
                    height,
                    hopper_angle_deg: a,
                    angle_from,
                    outlet_width: outlet,
                };
                if silo.hopper_height() >= height {
                    return Err(cx.err(
                        "silo.hopper_angle_deg",
                        format!(
                            "the hopper ({:.3} m high) does not fit under the silo's height ({height} m): lower the angle or raise `height_m`",
                            silo.hopper_height()
                        ),
                    ));
                }
                Some(silo)
            }
        };
        let removal_depth = match file.silo.as_ref().and_then(|s| s.removal_depth_m) {
            Some(d) => cx.positive("silo.removal_depth_m", d)?,
            None => 0.05,
        };

        let (density, mass_model, fill) = match file.particles {
            None => (1033.0, MassModel::Sphere, None),
            Some(p) => {
                let density = cx.positive("particles.density_kg_m3", p.density_kg_m3)?;
                let mass_model = match p.mass_model.as_deref() {
                    None | Some("sphere") => {
                        if p.thickness_m.is_some() {
                            return Err(cx.err(
                                "particles.thickness_m",
                                "only used with mass_model = \"disk\"",
                            ));
                        }
                        MassModel::Sphere
                    }
                    Some("disk") => MassModel::Disk {
                        thickness_m: cx.positive(
                            "particles.thickness_m",
                            p.thickness_m.ok_or_else(|| {
                                cx.err(
                                    "particles.mass_model",
                                    "mass_model = \"disk\" needs `thickness_m` (m)",
                                )
                            })?,
                        )?,
                    },
                    Some(o) => {
                        return Err(cx.err(
                            "particles.mass_model",
                            format!("\"{o}\": use \"sphere\" or \"disk\""),
                        ))
                    }
                };
                let mut classes = Vec::new();
                for (i, c) in p.classes.iter().enumerate() {
                    let d =
                        cx.positive(&format!("particles.classes.{i}.diameter_m"), c.diameter_m)?;
                    if c.count < 0 {
                        return Err(cx.err(
                            &format!("particles.classes.{i}.count"),
                            format!("must be zero or more, got {}", c.count),
                        ));
                    }
                    classes.push(SizeClass {
                        diameter: d,
                        count: c.count as usize,
                    });
                }
                let fill = match p.fill {
                    None => {
                        if !classes.is_empty() {
                            return Err(cx.err("particles.classes", "size classes need a `[particles.fill]` section saying how to place them"));
                        }
                        None
                    }
                    Some(f) => {
                        let Some(s) = &silo else {
                            return Err(cx.err("particles.fill", "a fill needs a `[silo]` to fill"));
                        };
                        let seed = p.seed.unwrap_or(1);
                        let only =
                            |keys: &[(&str, bool)], method: &str| -> Result<(), ScenarioError> {
                                for (k, present) in keys {
                                    if *present {
                                        return Err(cx.err(
                                            &format!("particles.fill.{k}"),
                                            format!("is not used by method = \"{method}\""),
                                        ));
                                    }
                                }
                                Ok(())
                            };
                        let method = match f.method.as_str() {
                            "lattice" => {
                                only(
                                    &[
                                        ("rate_ml_s", f.rate_ml_s.is_some()),
                                        ("inlet_width_m", f.inlet_width_m.is_some()),
                                        ("inlet_speed_m_s", f.inlet_speed_m_s.is_some()),
                                        ("state_file", f.state_file.is_some()),
                                    ],
                                    "lattice",
                                )?;
                                let settle_s = cx.non_negative(
                                    "particles.fill.settle_s",
                                    f.settle_s.ok_or_else(|| cx.err("particles.fill", "method = \"lattice\" needs `settle_s` (s): how long the lattice settles before the gate opens"))?,
                                )?;
                                let settle_damping = match f.settle_damping {
                                    None => None,
                                    Some(d) => {
                                        Some(cx.damping("particles.fill.settle_damping", Some(d))?)
                                    }
                                };
                                if let Err(m) = lattice_fill(s, &classes, seed) {
                                    return Err(cx.err(
                                        "particles.classes",
                                        format!("{m}: fewer particles, or a taller silo"),
                                    ));
                                }
                                FillMethod::Lattice {
                                    settle_s,
                                    settle_damping,
                                }
                            }
                            "inflow" => {
                                only(
                                    &[
                                        ("settle_s", f.settle_s.is_some()),
                                        ("settle_damping", f.settle_damping.is_some()),
                                        ("state_file", f.state_file.is_some()),
                                    ],
                                    "inflow",
                                )?;
                                let rate = cx.positive(
                                    "particles.fill.rate_ml_s",
                                    f.rate_ml_s.ok_or_else(|| {
                                        cx.err(
                                            "particles.fill",
                                            "method = \"inflow\" needs `rate_ml_s` (ml/s)",
                                        )
                                    })?,
                                )?;
                                let inlet = match f.inlet_width_m {
                                    Some(w) => cx.positive("particles.fill.inlet_width_m", w)?,
                                    None => s.width,
                                };
                                let dmax = classes.iter().map(|c| c.diameter).fold(0.0, Real::max);
                                if inlet > s.width || inlet < 2.0 * dmax {
                                    return Err(cx.err("particles.fill.inlet_width_m", format!("must be between two particle diameters ({:.4} m) and the silo width ({} m)", 2.0 * dmax, s.width)));
                                }
                                let speed = cx.non_negative(
                                    "particles.fill.inlet_speed_m_s",
                                    f.inlet_speed_m_s.unwrap_or(0.0),
                                )?;
                                FillMethod::Inflow {
                                    rate_ml_s: rate,
                                    inlet_width_m: inlet,
                                    inlet_speed_m_s: speed,
                                }
                            }
                            "state" => {
                                only(
                                    &[
                                        ("rate_ml_s", f.rate_ml_s.is_some()),
                                        ("settle_s", f.settle_s.is_some()),
                                    ],
                                    "state",
                                )?;
                                let path = f.state_file.ok_or_else(|| cx.err("particles.fill", "method = \"state\" needs `state_file` (a file written by `siloflow run --save-state`)"))?;
                                FillMethod::State { path: path.into() }
                            }
                            o => {
                                return Err(cx.err(
                                    "particles.fill.method",
                                    format!("\"{o}\": use \"lattice\", \"inflow\" or \"state\""),
                                ))
                            }
                        };
                        Some(Fill {
                            classes,
                            method,
                            seed,
                        })
                    }
                };
                (density, mass_model, fill)
            }
        };

        let mut walls = Vec::new();
        for (i, w) in file.walls.iter().enumerate() {
            let a = cx.vec2(&format!("walls.{i}.a_m"), &w.a_m)?;
            let b = cx.vec2(&format!("walls.{i}.b_m"), &w.b_m)?;
            if (b - a).norm() <= 0.0 {
                return Err(cx.err(&format!("walls.{i}.b_m"), "the wall's two ends coincide"));
            }
            let mut wall = Wall::new(w.name.clone().unwrap_or_else(|| format!("wall_{i}")), a, b);
            if let Some(v) = &w.velocity_m_s {
                wall.vel = cx.vec2(&format!("walls.{i}.velocity_m_s"), v)?;
            }
            walls.push(wall);
        }
        let mut bodies = Vec::new();
        for (i, b) in file.bodies.iter().enumerate() {
            let d = cx.positive(&format!("bodies.{i}.diameter_m"), b.diameter_m)?;
            let pos = cx.vec2(&format!("bodies.{i}.position_m"), &b.position_m)?;
            let vel = match &b.velocity_m_s {
                Some(v) => cx.vec2(&format!("bodies.{i}.velocity_m_s"), v)?,
                None => Vector::zeros(),
            };
            bodies.push(ParticleInit {
                radius: 0.5 * d,
                pos,
                vel,
                omega: b.spin_rad_s.unwrap_or(0.0),
                class: 0,
            });
        }
        let gravity = match &file.gravity_m_s2 {
            Some(g) => cx.vec2("gravity_m_s2", g)?,
            None => Vector::new(0.0, -9.81),
        };
        let frame_rate = match file.output.as_ref().and_then(|o| o.frame_rate_hz) {
            Some(f) => cx.positive("output.frame_rate_hz", f)?,
            None => 30.0,
        };
        let dmin = fill
            .as_ref()
            .and_then(|f| f.classes.iter().map(|c| c.diameter).reduce(Real::min))
            .into_iter()
            .chain(bodies.iter().map(|b| 2.0 * b.radius))
            .reduce(Real::min)
            .unwrap_or(0.006);
        let skin = match file.neighbour.as_ref().and_then(|n| n.skin_m) {
            Some(s) => cx.positive("neighbour.skin_m", s)?,
            None => 0.3 * dmin,
        };
        use crate::inflow::DischargeMode;
        let inflow_fill = matches!(
            fill.as_ref().map(|f| &f.method),
            Some(FillMethod::Inflow { .. })
        );
        let discharge = match file.discharge.as_ref().map(|d| d.mode.as_str()) {
            None if inflow_fill => DischargeMode::Closed,
            None => DischargeMode::Varied,
            Some("varied") => DischargeMode::Varied,
            Some("constant") => DischargeMode::Constant,
            Some("closed") => DischargeMode::Closed,
            Some(o) => {
                return Err(cx.err(
                    "discharge.mode",
                    format!("\"{o}\": use \"varied\", \"constant\" or \"closed\""),
                ))
            }
        };
        if file.discharge.is_some() && silo.is_none() {
            return Err(cx.err("discharge", "a discharge needs a `[silo]`"));
        }
        let (strata_layer_m, strata_fill_period_s) = match &file.strata {
            None => (None, None),
            Some(st) => (
                st.layer_height_m
                    .map(|h| cx.positive("strata.layer_height_m", h))
                    .transpose()?,
                st.fill_period_s
                    .map(|h| cx.positive("strata.fill_period_s", h))
                    .transpose()?,
            ),
        };
        let pressure = match &file.pressure {
            None => None,
            Some(pr) => {
                let segments = pr.segments.unwrap_or(10);
                if !(1..=1000).contains(&segments) {
                    return Err(cx.err(
                        "pressure.segments",
                        format!("must be between 1 and 1000, got {segments}"),
                    ));
                }
                let mean_d = fill
                    .as_ref()
                    .map(|f| {
                        let n: usize = f.classes.iter().map(|c| c.count).sum();
                        f.classes
                            .iter()
                            .map(|c| c.diameter * c.count as Real)
                            .sum::<Real>()
                            / n.max(1) as Real
                    })
                    .filter(|d| *d > 0.0)
                    .unwrap_or(0.006);
                let thickness_m = match pr.thickness_m {
                    Some(t) => cx.positive("pressure.thickness_m", t)?,
                    None => match mass_model {
                        MassModel::Disk { thickness_m } => thickness_m,
                        MassModel::Sphere => mean_d,
                    },
                };
                // May be negative: the settling of a lattice fill runs before t = 0.
                let from = pr.average_from_s.unwrap_or(0.0);
                if !from.is_finite() {
                    return Err(cx.err(
                        "pressure.average_from_s",
                        format!("must be a finite time (s), got {from}"),
                    ));
                }
                let to = pr.average_to_s.unwrap_or(Real::MAX);
                if to <= from {
                    return Err(cx.err(
                        "pressure.average_to_s",
                        format!("must be later than average_from_s ({from} s)"),
                    ));
                }
                Some(PressureConfig {
                    segments: segments as usize,
                    thickness_m,
                    window: (from, to),
                })
            }
        };
        let arch = match (&file.arch, &silo, discharge) {
            (_, None, _) | (_, _, DischargeMode::Closed) => {
                if file.arch.as_ref().is_some_and(|a| a.detect == Some(true)) {
                    return Err(cx.err("arch.detect", "arch detection needs a silo whose outlet opens (discharge mode \"varied\" or \"constant\")"));
                }
                None
            }
            (None, Some(_), _) => Some(crate::arch::ArchSettings::default()),
            (Some(a), Some(_), _) => {
                if a.detect == Some(false) {
                    None
                } else {
                    let d = crate::arch::ArchSettings::default();
                    Some(crate::arch::ArchSettings {
                        window_s: a
                            .window_s
                            .map(|v| cx.positive("arch.window_s", v))
                            .transpose()?
                            .unwrap_or(d.window_s),
                        rest_speed_m_s: a
                            .rest_speed_m_s
                            .map(|v| cx.positive("arch.rest_speed_m_s", v))
                            .transpose()?
                            .unwrap_or(d.rest_speed_m_s),
                        ..d
                    })
                }
            }
        };
        let force_network = file
            .view
            .as_ref()
            .and_then(|v| v.force_network)
            .unwrap_or(false);
        let overlap_mark_ratio = file
            .view
            .as_ref()
            .and_then(|v| v.overlap_mark_ratio)
            .map(|r| cx.positive("view.overlap_mark_ratio", r))
            .transpose()?;
        if fill.is_none() && bodies.is_empty() {
            return Err(cx.err("bodies", "the scenario has no particles: add `[[bodies]]` or `[particles]` with classes and a fill"));
        }
        let mut scn = Scenario {
            name: file.name.unwrap_or_else(|| default_name.to_string()),
            description: file.description.unwrap_or_default(),
            figure: file.figure,
            dt,
            duration,
            integrator,
            silo,
            removal_depth,
            density,
            mass_model,
            fill,
            pp,
            pw,
            walls,
            bodies,
            gravity,
            frame_rate,
            skin,
            discharge,
            strata_layer_m,
            strata_fill_period_s,
            pressure,
            arch,
            force_network,
            overlap_mark_ratio,
            dt_auto: auto,
        };
        if let Some((steps, fraction)) = auto {
            let rep = crate::check::check(&scn);
            let Some(stable) = rep.stable_dt else {
                return Err(cx.err(
                    "time.dt_s",
                    format!("\"auto\" needs a scheme that is stable at some dt; {} is not on these contacts", integrator.name()),
                ));
            };
            scn.dt = (rep.min_contact_time / steps).min(fraction * stable);
        }
        cx.placement(&scn)?;
        Ok(scn)
    }

    /// All walls of the scene: the silo's (gate last among them) and then the extra ones.
    pub fn all_walls(&self) -> Walls {
        let mut w = Walls::default();
        if let Some(s) = &self.silo {
            for wall in s.walls() {
                w.push(wall);
            }
        }
        for wall in &self.walls {
            w.push(wall.clone());
        }
        w
    }

    /// Initial particles: the lattice fill (if any), then the explicit bodies.
    pub fn initial_particles(&self) -> Particles {
        let mut p = Particles::default();
        if let (
            Some(
                fill @ Fill {
                    method: FillMethod::Lattice { .. },
                    ..
                },
            ),
            Some(silo),
        ) = (&self.fill, &self.silo)
        {
            for init in lattice_fill(silo, &fill.classes, fill.seed).expect("validated") {
                p.push(&init, self.density, self.mass_model);
            }
        }
        let nclass = self.fill.as_ref().map_or(0, |f| f.classes.len()) as u16;
        for b in &self.bodies {
            let mut b = b.clone();
            b.class = nclass;
            p.push(&b, self.density, self.mass_model);
        }
        p
    }

    /// The world at the start of the run (before settling).
    pub fn build_world(&self) -> World {
        World::new(
            self.initial_particles(),
            self.all_walls(),
            self.pp,
            self.pw,
            self.gravity,
            self.dt,
            self.integrator,
            self.skin,
        )
    }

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

/// The dotted key nearest a byte span, for serde errors that carry only a span.
fn key_at(src: &str, span: Option<std::ops::Range<usize>>) -> String {
    let Some(span) = span else {
        return "(file)".into();
    };
    let before = &src[..span.start.min(src.len())];
    let section = before
        .lines()
        .rev()
        .find_map(|l| {
            let t = l.trim();
            t.strip_prefix("[[")
                .and_then(|r| r.strip_suffix("]]"))
                .or_else(|| t.strip_prefix('[').and_then(|r| r.strip_suffix(']')))
                .map(|s| s.trim().to_string())
        })
        .unwrap_or_default();
    let at = span.start.min(src.len());
    let line_start = src[..at].rfind('\n').map_or(0, |i| i + 1);
    let line = src[line_start..].lines().next().unwrap_or("");
    let key = line.split('=').next().unwrap_or("").trim();
    match (section.is_empty(), key.is_empty() || key.starts_with('[')) {
        (true, _) => key.to_string(),
        (false, true) => section,
        (false, false) => format!("{section}.{key}"),
    }
}
