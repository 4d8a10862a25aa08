//! Reading a scenario file: the TOML parsed against the schema, then each section checked and
//! turned into SI values by a function of its own.

use super::errors::{key_at, ScenarioError};
use super::fields::Ctx;
use super::materials::{self, Material};
use super::read_silo::silo;
use super::read_walls::walls;
use super::schema::{
    ArchSec, BodySec, DischargeSec, File, FillSec, ParticlesSec, PressureSec, TimeSec, ViewSec,
};
use super::silo::Silo;
use super::{DischargeMode, Fill, FillMethod, PressureConfig, Scenario, SizeClass};
use crate::engine::particles::{MassModel, ParticleInit};
use crate::integrate::Integrator;
use crate::math::{along_up, ang_zero, Real, Vector, DIM};
use crate::measure::arch::ArchSettings;
use std::path::Path;

/// Reads and validates scenario text; `default_name` is used when it has no `name`. The time
/// step of `dt_s = "auto"` is left to [`super::time_step::resolve`].
///
/// `base` is the folder relative files are read from (a mesh wall's `stl`): the scenario
/// file's own.
pub fn read_str(src: &str, default_name: &str, base: &Path) -> Result<Scenario, ScenarioError> {
    let file = parse(src)?;
    let cx = Ctx { src };
    dimension(&cx, file.dimension)?;
    let (dt, duration, integrator, dt_auto) = time(&cx, &file.time)?;
    let mats = file.materials.unwrap_or_default();
    let material = material(&cx, mats.name.as_deref())?;
    let pp = cx.material(
        "materials.particle_particle",
        mats.particle_particle,
        &material.pp,
    )?;
    let pw = cx.material("materials.particle_wall", mats.particle_wall, &material.pw)?;
    let (silo, removal_depth, wall_slide) = silo(&cx, file.silo.as_ref())?;
    let (density, mass_model, fill) = particles(&cx, file.particles, silo.as_ref())?;
    let bodies = bodies(&cx, &file.bodies)?;
    if fill.is_none() && bodies.is_empty() {
        return Err(cx.err("bodies", "the scenario has no particles: add `[[bodies]]` or `[particles]` with classes and a fill"));
    }
    let gravity = match &file.gravity_m_s2 {
        Some(g) => cx.vector("gravity_m_s2", g)?,
        None => along_up(-9.81),
    };
    let frame_rate = match file.output.as_ref().and_then(|o| o.frame_rate_hz) {
        Some(f) => cx.positive("output.frame_rate_hz", f)?,
        None => 30.0,
    };
    let dmin = fill
        .iter()
        .flat_map(|f| f.classes.iter().map(|c| c.diameter))
        .chain(bodies.iter().map(|b| 2.0 * b.radius))
        .reduce(Real::min)
        .unwrap_or(0.006);
    let skin = match file.neighbour.as_ref().and_then(|n| n.skin_m) {
        Some(s) => cx.positive("neighbour.skin_m", s)?,
        None => 0.3 * dmin,
    };
    let rmax = fill
        .iter()
        .flat_map(|f| f.classes.iter().map(|c| 0.5 * c.diameter))
        .chain(bodies.iter().map(|b| b.radius))
        .fold(0.0, Real::max);
    let (walls, replaced_walls) = walls(&cx, &file.walls, base, rmax + skin, silo.as_ref())?;
    let side = super::silo::SIDE_WALLS;
    if let Some((_, mesh)) = replaced_walls
        .iter()
        .find(|(o, _)| wall_slide != 0.0 && (*o == side.0 || *o == side.1))
    {
        return Err(cx.err(
            "silo.wall_slide_m_s",
            format!("the side walls are replaced by the mesh \"{mesh}\", which does not slide: leave `wall_slide_m_s` out, or keep the silo's side walls"),
        ));
    }
    let inflow = matches!(
        fill.as_ref().map(|f| &f.method),
        Some(FillMethod::Inflow { .. })
    );
    let discharge = discharge(&cx, file.discharge.as_ref(), inflow, silo.is_some())?;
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
    let pressure = pressure(&cx, file.pressure.as_ref(), fill.as_ref(), mass_model)?;
    let arch = arch(&cx, file.arch.as_ref(), silo.is_some(), discharge)?;
    let (force_network, overlap_mark_ratio) = view(&cx, file.view.as_ref())?;
    Ok(Scenario {
        name: file.name.unwrap_or_else(|| default_name.to_string()),
        description: file.description.unwrap_or_default(),
        figure: file.figure,
        dt,
        duration,
        integrator,
        silo,
        removal_depth,
        wall_slide,
        density,
        mass_model,
        fill,
        material: material.name,
        pp,
        pw,
        walls,
        replaced_walls,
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
        dt_auto,
    })
}

/// The TOML against the schema; an unknown key is named with its line and the unit rule.
fn parse(src: &str) -> Result<File, ScenarioError> {
    toml::from_str(src).map_err(|e| {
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
    })
}

/// `[materials] name`: the named material whose values are the defaults of every contact key
/// ([`materials`]), or Table 1's defaults without a name.
fn material(cx: &Ctx, name: Option<&str>) -> Result<&'static Material, ScenarioError> {
    let Some(name) = name else {
        return Ok(&materials::UNNAMED);
    };
    materials::named(name).ok_or_else(|| {
        cx.err(
            "materials.name",
            format!(
                "unknown material \"{name}\": use one of {} (each gives both contact types' \
                 stiffnesses, friction, rolling friction and damping; a key in \
                 [materials.particle_particle] or [materials.particle_wall] overrides one), or \
                 leave `name` out and give the keys",
                materials::names()
            ),
        )
    })
}

/// `dimension`: 2 or 3, and the one this engine is built for (the `siloflow` binary picks the
/// engine from this key).
fn dimension(cx: &Ctx, d: Option<u32>) -> Result<(), ScenarioError> {
    let d = d.unwrap_or(2);
    if d != 2 && d != 3 {
        return Err(cx.err("dimension", format!("must be 2 or 3, got {d}")));
    }
    if d as usize != DIM {
        return Err(cx.err(
            "dimension",
            format!(
                "this is the {DIM}-D engine and the scenario is {d}-D: run it with the `siloflow` binary, which picks the engine from `dimension`"
            ),
        ));
    }
    Ok(())
}

/// `[time]`: the step (s, or "auto" with its two targets), the duration (s), the integrator.
#[allow(clippy::type_complexity)]
fn time(
    cx: &Ctx,
    t: &TimeSec,
) -> Result<(Real, Real, Integrator, Option<(Real, Real)>), ScenarioError> {
    use super::schema::DtSec;
    let steps = match (t.auto_accuracy.as_deref(), t.auto_steps_per_contact) {
        (None | Some("fine"), n) => n.unwrap_or(50.0),
        (Some("spread"), None) => super::time_step::SPREAD_STEPS_PER_CONTACT,
        (Some("spread"), Some(_)) => {
            return Err(cx.err(
                "time.auto_accuracy",
                "\"spread\" sets the steps per contact itself: drop auto_steps_per_contact, or the accuracy target",
            ))
        }
        (Some(w), _) => {
            return Err(cx.err(
                "time.auto_accuracy",
                format!("\"{w}\": use \"fine\" (50 steps per contact) or \"spread\" (errors inside the seed-to-seed spread)"),
            ))
        }
    };
    let auto = match &t.dt_s {
        DtSec::Word(w) if w == "auto" => Some((
            cx.positive("time.auto_steps_per_contact", steps)?,
            cx.positive(
                "time.auto_stability_fraction",
                t.auto_stability_fraction.unwrap_or(0.5),
            )?,
        )),
        DtSec::Word(w) => {
            return Err(cx.err(
                "time.dt_s",
                format!("\"{w}\": give a time step in seconds or \"auto\""),
            ))
        }
        DtSec::Other(ty) => {
            return Err(cx.err(
                "time.dt_s",
                format!("expected a time step in seconds or \"auto\", got a {ty}"),
            ))
        }
        DtSec::Value(_) => {
            if t.auto_steps_per_contact.is_some()
                || t.auto_stability_fraction.is_some()
                || t.auto_accuracy.is_some()
            {
                return Err(cx.err("time.dt_s", "auto_steps_per_contact / auto_stability_fraction / auto_accuracy only apply with dt_s = \"auto\""));
            }
            None
        }
    };
    if let Some((_, f)) = auto.filter(|a| a.1 > 1.0) {
        return Err(cx.err(
            "time.auto_stability_fraction",
            format!("must be at most 1, got {f}"),
        ));
    }
    let dt = match t.dt_s {
        DtSec::Value(v) => cx.positive("time.dt_s", v)?,
        // "auto": a placeholder until `time_step::resolve` knows the contacts.
        _ => Real::NAN,
    };
    let duration = cx.non_negative("time.duration_s", t.duration_s)?;
    let integrator = match &t.integrator {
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
    Ok((dt, duration, integrator, auto))
}

/// `[particles]`: density (kg/m^3), mass model, size classes and how they are placed.
fn particles(
    cx: &Ctx,
    p: Option<ParticlesSec>,
    silo: Option<&Silo>,
) -> Result<(Real, MassModel, Option<Fill>), ScenarioError> {
    let Some(p) = p else {
        return Ok((1033.0, MassModel::Sphere, None));
    };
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
        Some("disk") => {
            let t = p.thickness_m.ok_or_else(|| {
                cx.err(
                    "particles.mass_model",
                    "mass_model = \"disk\" needs `thickness_m` (m)",
                )
            })?;
            MassModel::Disk {
                thickness_m: cx.positive("particles.thickness_m", t)?,
            }
        }
        Some(o) => {
            return Err(cx.err(
                "particles.mass_model",
                format!("\"{o}\": use \"sphere\" or \"disk\""),
            ))
        }
    };
    let mut classes = Vec::new();
    for (i, c) in p.classes.iter().enumerate() {
        let d = cx.positive(&format!("particles.classes.{i}.diameter_m"), c.diameter_m)?;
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
    let Some(f) = p.fill else {
        if !classes.is_empty() {
            return Err(cx.err(
                "particles.classes",
                "size classes need a `[particles.fill]` section saying how to place them",
            ));
        }
        return Ok((density, mass_model, None));
    };
    let Some(s) = silo else {
        return Err(cx.err("particles.fill", "a fill needs a `[silo]` to fill"));
    };
    let method = fill_method(cx, f, &classes, s)?;
    let fill = Fill {
        classes,
        method,
        seed: p.seed.unwrap_or(1),
    };
    Ok((density, mass_model, Some(fill)))
}

/// The inflow's inlet, centred over the silo: its width (m) and, in 3-D, its extent along y
/// (m) for a rectangle (`inlet_width_m`, `inlet_depth_m`), or `None` for a round one
/// (`inlet_diameter_m`). Without keys it is the silo's top: a width in 2-D, a round inlet of
/// the round silo's diameter, the slot silo's width and depth. It must span two of the largest
/// beans each way and fit the silo.
fn inlet_of(
    cx: &Ctx,
    f: &FillSec,
    s: &Silo,
    dmax: Real,
) -> Result<(Real, Option<Real>), ScenarioError> {
    let key = |k: &str| format!("particles.fill.{k}");
    let read = |k: &str, v: Option<Real>| v.map(|v| cx.positive(&key(k), v)).transpose();
    let (w, dia, dep) = (
        read("inlet_width_m", f.inlet_width_m)?,
        read("inlet_diameter_m", f.inlet_diameter_m)?,
        read("inlet_depth_m", f.inlet_depth_m)?,
    );
    if DIM == 2 {
        if let Some(k) = [("inlet_diameter_m", dia), ("inlet_depth_m", dep)]
            .iter()
            .find_map(|(k, v)| v.map(|_| k))
        {
            return Err(cx.err(
                &key(k),
                "is a key of 3-D inlets: a 2-D inlet is a width across the top, `inlet_width_m`",
            ));
        }
        let inlet = w.unwrap_or(s.span());
        if inlet > s.span() || inlet < 2.0 * dmax {
            return Err(cx.err(
                &key("inlet_width_m"),
                format!(
                    "must be between two particle diameters ({:.4} m) and the silo width ({} m)",
                    2.0 * dmax,
                    s.span()
                ),
            ));
        }
        return Ok((inlet, None));
    }
    #[cfg(dim3)]
    {
        let small = |k: &str, v: Real| {
            Err(cx.err(
                &key(k),
                format!(
                    "{v} m: must span at least two of the largest particles ({:.4} m)",
                    2.0 * dmax
                ),
            ))
        };
        if dia.is_some() && (w.is_some() || dep.is_some()) {
            return Err(cx.err(
                &key("inlet_diameter_m"),
                "a round inlet has a diameter only: give `inlet_diameter_m`, or `inlet_width_m` and `inlet_depth_m` for a rectangle",
            ));
        }
        // The default inlet, and the rectangle's (half width, half depth) that fit the silo.
        let (width, depth) = match (dia, w, dep, s.depth) {
            (Some(d), ..) => (d, None),
            (None, None, None, None) => (s.span(), None),
            (None, w, d, Some(slot)) => (w.unwrap_or(s.span()), Some(d.unwrap_or(slot))),
            (None, Some(w), Some(d), None) => (w, Some(d)),
            (None, ..) => {
                return Err(cx.err(
                    &key("inlet_width_m"),
                    "a rectangular inlet needs both `inlet_width_m` (along x) and `inlet_depth_m` (along y); a round one `inlet_diameter_m`",
                ))
            }
        };
        let width_key = if depth.is_some() {
            "inlet_width_m"
        } else {
            "inlet_diameter_m"
        };
        if width < 2.0 * dmax {
            return small(width_key, width);
        }
        if let Some(d) = depth.filter(|&d| d < 2.0 * dmax) {
            return small("inlet_depth_m", d);
        }
        let fits = match (depth, s.depth) {
            (None, None) => width <= s.span(),
            (Some(d), None) => width.hypot(d) <= s.span(),
            (None, Some(slot)) => width <= s.span().min(slot),
            (Some(d), Some(slot)) => width <= s.span() && d <= slot,
        };
        if !fits {
            return Err(cx.err(
                &key(width_key),
                format!(
                    "the inlet ({width} m{}) does not fit the silo's top ({} m{}): make it smaller",
                    depth.map_or(String::new(), |d| format!(" x {d} m")),
                    s.span(),
                    s.depth.map_or(String::new(), |d| format!(" x {d} m")),
                ),
            ));
        }
        Ok((width, depth))
    }
    #[cfg(not(dim3))]
    unreachable!("2-D returned above")
}

/// `[particles.fill]`: a settling lattice, an inflow at a volume rate, or a saved state.
fn fill_method(
    cx: &Ctx,
    f: FillSec,
    classes: &[SizeClass],
    s: &Silo,
) -> Result<FillMethod, ScenarioError> {
    let sec = "particles.fill";
    match f.method.as_str() {
        "lattice" => {
            let unused = [
                ("rate_ml_s", f.rate_ml_s.is_some()),
                ("inlet_width_m", f.inlet_width_m.is_some()),
                ("inlet_speed_m_s", f.inlet_speed_m_s.is_some()),
                ("state_file", f.state_file.is_some()),
            ];
            cx.only(sec, &unused, "lattice")?;
            let settle_s = f.settle_s.ok_or_else(|| cx.err(sec, "method = \"lattice\" needs `settle_s` (s): how long the lattice settles before the gate opens"))?;
            let settle_damping = f
                .settle_damping
                .map(|d| cx.damping("particles.fill.settle_damping", Some(d)))
                .transpose()?;
            Ok(FillMethod::Lattice {
                settle_s: cx.non_negative("particles.fill.settle_s", settle_s)?,
                settle_damping,
            })
        }
        "inflow" => {
            let unused = [
                ("settle_s", f.settle_s.is_some()),
                ("settle_damping", f.settle_damping.is_some()),
                ("state_file", f.state_file.is_some()),
            ];
            cx.only(sec, &unused, "inflow")?;
            let rate = f
                .rate_ml_s
                .ok_or_else(|| cx.err(sec, "method = \"inflow\" needs `rate_ml_s` (ml/s)"))?;
            let dmax = classes.iter().map(|c| c.diameter).fold(0.0, Real::max);
            let (inlet, depth) = inlet_of(cx, &f, s, dmax)?;
            Ok(FillMethod::Inflow {
                rate_ml_s: cx.positive("particles.fill.rate_ml_s", rate)?,
                inlet_width_m: inlet,
                inlet_depth_m: depth,
                inlet_speed_m_s: cx.non_negative(
                    "particles.fill.inlet_speed_m_s",
                    f.inlet_speed_m_s.unwrap_or(0.0),
                )?,
            })
        }
        "state" => {
            let unused = [
                ("rate_ml_s", f.rate_ml_s.is_some()),
                ("settle_s", f.settle_s.is_some()),
            ];
            cx.only(sec, &unused, "state")?;
            let path = f.state_file.ok_or_else(|| cx.err(sec, "method = \"state\" needs `state_file` (a file written by `siloflow run --save-state`)"))?;
            Ok(FillMethod::State { path: path.into() })
        }
        o => Err(cx.err(
            "particles.fill.method",
            format!("\"{o}\": use \"lattice\", \"inflow\" or \"state\""),
        )),
    }
}

/// `[[bodies]]`: explicit beans, each with its diameter (m), position (m), velocity (m/s) and
/// spin (rad/s).
fn bodies(cx: &Ctx, bs: &[BodySec]) -> Result<Vec<ParticleInit>, ScenarioError> {
    let mut bodies = Vec::new();
    for (i, b) in bs.iter().enumerate() {
        let d = cx.positive(&format!("bodies.{i}.diameter_m"), b.diameter_m)?;
        let pos = cx.vector(&format!("bodies.{i}.position_m"), &b.position_m)?;
        let vel = match &b.velocity_m_s {
            Some(v) => cx.vector(&format!("bodies.{i}.velocity_m_s"), v)?,
            None => Vector::zeros(),
        };
        let omega = match &b.spin_rad_s {
            Some(s) => cx.spin(&format!("bodies.{i}.spin_rad_s"), s)?,
            None => ang_zero(),
        };
        bodies.push(ParticleInit {
            radius: 0.5 * d,
            pos,
            vel,
            omega,
            class: 0,
        });
    }
    Ok(bodies)
}

/// `[discharge] mode`: varied by default, closed for an inflow fill.
fn discharge(
    cx: &Ctx,
    d: Option<&DischargeSec>,
    inflow: bool,
    has_silo: bool,
) -> Result<DischargeMode, ScenarioError> {
    if d.is_some() && !has_silo {
        return Err(cx.err("discharge", "a discharge needs a `[silo]`"));
    }
    Ok(match d.map(|d| d.mode.as_str()) {
        None if inflow => DischargeMode::Closed,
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
    })
}

/// `[pressure]`: segments per wall, the thickness turning N/m into Pa (m), the summary window
/// (s).
fn pressure(
    cx: &Ctx,
    pr: Option<&PressureSec>,
    fill: Option<&Fill>,
    mass_model: MassModel,
) -> Result<Option<PressureConfig>, ScenarioError> {
    let Some(pr) = pr else {
        return Ok(None);
    };
    let segments = pr.segments.unwrap_or(10);
    if !(1..=1000).contains(&segments) {
        return Err(cx.err(
            "pressure.segments",
            format!("must be between 1 and 1000, got {segments}"),
        ));
    }
    let mean_d = fill
        .map(|f| {
            let n: usize = f.classes.iter().map(|c| c.count).sum();
            let sum: Real = f.classes.iter().map(|c| c.diameter * c.count as Real).sum();
            sum / n.max(1) as Real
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
    Ok(Some(PressureConfig {
        segments: segments as usize,
        thickness_m,
        window: (from, to),
    }))
}

/// `[arch]`: detection over the outlet, on by default wherever the outlet opens.
fn arch(
    cx: &Ctx,
    a: Option<&ArchSec>,
    has_silo: bool,
    discharge: DischargeMode,
) -> Result<Option<ArchSettings>, ScenarioError> {
    if !has_silo || discharge == DischargeMode::Closed {
        if a.is_some_and(|a| a.detect == Some(true)) {
            return Err(cx.err("arch.detect", "arch detection needs a silo whose outlet opens (discharge mode \"varied\" or \"constant\")"));
        }
        return Ok(None);
    }
    let d = ArchSettings::default();
    let Some(a) = a else {
        return Ok(Some(d));
    };
    if a.detect == Some(false) {
        return Ok(None);
    }
    Ok(Some(ArchSettings {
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
        stop_when_held_s: a
            .stop_when_held_s
            .map(|v| cx.positive("arch.stop_when_held_s", v))
            .transpose()?,
        ..d
    }))
}

/// `[view]`: the force network, and the overlap marks' threshold (fraction of a radius).
fn view(cx: &Ctx, v: Option<&ViewSec>) -> Result<(bool, Option<Real>), ScenarioError> {
    let force_network = v.and_then(|v| v.force_network).unwrap_or(false);
    let marks = v
        .and_then(|v| v.overlap_mark_ratio)
        .map(|r| cx.positive("view.overlap_mark_ratio", r))
        .transpose()?;
    Ok((force_network, marks))
}
