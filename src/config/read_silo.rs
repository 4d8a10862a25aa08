//! Reading `[silo]`: the 2-D silo (`width_m`, `outlet_width_m`), the 3-D round one
//! (`diameter_m`, `outlet_diameter_m`) or the 3-D slot (`shape = "slot"`: `width_m`, `depth_m`,
//! `outlet_width_m`), each refusing the others' keys; then, for all, the height,
//! the hopper angle and its convention, whether the hopper fits under the height, and the
//! removal depth below the outlet and the side walls' slide.

use super::errors::ScenarioError;
use super::fields::Ctx;
use super::schema::SiloSec;
use super::silo::{AngleFrom, Silo};
use crate::math::{Real, DIM};

/// The fastest side-wall slide read (m/s): beyond it a bean touching the wall is no longer in
/// quasi-static contact (the slide is meant to be slow against the beans' settling speeds).
const MAX_SLIDE_M_S: Real = 1.0;

/// `[silo]`: the silo, the removal depth below its outlet (m) and the side walls' upward slide
/// (m/s).
pub(super) fn silo(
    cx: &Ctx,
    s: Option<&SiloSec>,
) -> Result<(Option<Silo>, Real, Real), ScenarioError> {
    let Some(s) = s else {
        return Ok((None, 0.05, 0.0));
    };
    let (width, outlet, depth) = sizes(cx, s)?;
    let height = cx.positive("silo.height_m", s.height_m)?;
    let (w_key, o_key) = if DIM == 2 || depth.is_some() {
        ("width_m", "outlet_width_m")
    } else {
        ("diameter_m", "outlet_diameter_m")
    };
    if outlet >= width {
        let what = if DIM == 2 { "narrower" } else { "smaller" };
        return Err(cx.err(
            &format!("silo.{o_key}"),
            format!("the outlet ({outlet} m) must be {what} than the silo ({width} m): lower `{o_key}` or raise `{w_key}`"),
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
    let silo = make(width, height, a, angle_from, outlet, depth);
    if silo.hopper_height() >= height {
        return Err(cx.err(
            "silo.hopper_angle_deg",
            format!(
                "the hopper ({:.3} m high) does not fit under the silo's height ({height} m): lower the angle or raise `height_m`",
                silo.hopper_height()
            ),
        ));
    }
    let removal = match s.removal_depth_m {
        Some(d) => cx.positive("silo.removal_depth_m", d)?,
        None => 0.05,
    };
    let slide = s.wall_slide_m_s.unwrap_or(0.0);
    if !slide.is_finite() || slide.abs() > MAX_SLIDE_M_S {
        return Err(cx.err(
            "silo.wall_slide_m_s",
            format!("must be a slow slide, between -{MAX_SLIDE_M_S} and {MAX_SLIDE_M_S} m/s, got {slide}: a few mm/s mobilises the wall friction"),
        ));
    }
    Ok((Some(silo), removal, slide))
}

/// The silo's width (2-D, slot) or diameter (3-D) and its outlet's (m), and the slot's depth
/// (m; `None` for the other shapes), from the keys of its shape.
fn sizes(cx: &Ctx, s: &SiloSec) -> Result<(Real, Real, Option<Real>), ScenarioError> {
    const BIN: &str = "a 2-D silo is a bin of width `width_m` over a hopper to an outlet of width `outlet_width_m` (m)";
    const ROUND: &str = "a 3-D silo is a cylinder of diameter `diameter_m` over a conical hopper to a round outlet of diameter `outlet_diameter_m` (m), or with `shape = \"slot\"` a slot silo";
    const SLOT: &str = "a slot silo (`shape = \"slot\"`) is a bin of width `width_m` between a front and a back wall `depth_m` apart, over a hopper to a slot outlet of width `outlet_width_m` (m)";
    let slot = match (s.shape.as_deref(), DIM) {
        (None, _) | (Some("round"), 3) => false,
        (Some("slot"), 3) => true,
        (Some(o), 3) => {
            return Err(cx.err(
                "silo.shape",
                format!("\"{o}\": use \"round\" (the default) or \"slot\""),
            ))
        }
        (Some(_), _) => {
            return Err(cx.err(
                "silo.shape",
                format!("a 2-D silo has one shape, leave `shape` out: {BIN}"),
            ))
        }
    };
    let (w, ow, dp) = (
        ("width_m", s.width_m),
        ("outlet_width_m", s.outlet_width_m),
        ("depth_m", s.depth_m),
    );
    let (d, od) = (
        ("diameter_m", s.diameter_m),
        ("outlet_diameter_m", s.outlet_diameter_m),
    );
    // This shape's keys (width, outlet, depth) and the keys it refuses.
    let (mine, theirs, shape) = match (DIM, slot) {
        (2, _) => ([w, ow, ("", None)], [d, od, dp], BIN),
        (_, false) => ([d, od, ("", None)], [w, ow, dp], ROUND),
        _ => ([w, ow, dp], [d, od, ("", None)], SLOT),
    };
    if let Some((k, _)) = theirs.iter().find(|(k, v)| !k.is_empty() && v.is_some()) {
        return Err(cx.err(
            &format!("silo.{k}"),
            format!("is not a key of this silo: {shape}"),
        ));
    }
    let read = |(k, v): (&str, Option<Real>)| match v {
        Some(v) => cx.positive(&format!("silo.{k}"), v),
        None => Err(cx.err("silo", format!("needs `{k}` (m): {shape}"))),
    };
    let depth = if slot { Some(read(mine[2])?) } else { None };
    Ok((read(mine[0])?, read(mine[1])?, depth))
}

/// The silo of these sizes (m) and hopper angle (degrees): in 3-D a slot when it has a depth.
fn make(
    span: Real,
    height: Real,
    angle: Real,
    from: AngleFrom,
    outlet: Real,
    _depth: Option<Real>,
) -> Silo {
    #[cfg(not(dim3))]
    return Silo {
        width: span,
        height,
        hopper_angle_deg: angle,
        angle_from: from,
        outlet_width: outlet,
    };
    #[cfg(dim3)]
    Silo {
        span,
        height,
        hopper_angle_deg: angle,
        angle_from: from,
        outlet,
        depth: _depth,
    }
}
