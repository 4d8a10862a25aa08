//! Reading `[silo]`: the 2-D silo (`width_m`, `outlet_width_m`) or the 3-D one (`diameter_m`,
//! `outlet_diameter_m`), each refusing the other dimension's keys; then, for both, the height,
//! the hopper angle and its convention, whether the hopper fits under the height, and the
//! removal depth below the outlet and the side walls' slide.

use super::errors::ScenarioError;
use super::fields::Ctx;
use super::schema::SiloSec;
use super::silo::{AngleFrom, Silo};
use crate::math::{Real, DIM};

/// The keys of the silo's width and outlet in this dimension, and the other dimension's.
#[cfg(not(dim3))]
const KEYS: ([&str; 2], [&str; 2]) = (
    ["width_m", "outlet_width_m"],
    ["diameter_m", "outlet_diameter_m"],
);
#[cfg(dim3)]
const KEYS: ([&str; 2], [&str; 2]) = (
    ["diameter_m", "outlet_diameter_m"],
    ["width_m", "outlet_width_m"],
);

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
    let (width, outlet) = sizes(cx, s)?;
    let height = cx.positive("silo.height_m", s.height_m)?;
    let [w_key, o_key] = KEYS.0;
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
    let silo = make(width, height, a, angle_from, outlet);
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

/// The silo's width (2-D) or diameter (3-D) and its outlet's (m), from this dimension's keys.
fn sizes(cx: &Ctx, s: &SiloSec) -> Result<(Real, Real), ScenarioError> {
    #[cfg(not(dim3))]
    let (mine, theirs) = (
        [s.width_m, s.outlet_width_m],
        [s.diameter_m, s.outlet_diameter_m],
    );
    #[cfg(dim3)]
    let (mine, theirs) = (
        [s.diameter_m, s.outlet_diameter_m],
        [s.width_m, s.outlet_width_m],
    );
    let (keys, other) = KEYS;
    let shape = if DIM == 2 {
        "a 2-D silo is a bin of width `width_m` over a hopper to an outlet of width `outlet_width_m` (m)"
    } else {
        "a 3-D silo is a cylinder of diameter `diameter_m` over a conical hopper to a round outlet of diameter `outlet_diameter_m` (m)"
    };
    if let Some(k) = (0..2).find(|&k| theirs[k].is_some()) {
        return Err(cx.err(
            &format!("silo.{}", other[k]),
            format!("is a key of {}-D silos: {shape}", 5 - DIM),
        ));
    }
    let read = |k: usize| match mine[k] {
        Some(v) => cx.positive(&format!("silo.{}", keys[k]), v),
        None => Err(cx.err("silo", format!("needs `{}` (m): {shape}", keys[k]))),
    };
    Ok((read(0)?, read(1)?))
}

/// The silo of these sizes (m) and hopper angle (degrees).
fn make(span: Real, height: Real, angle: Real, from: AngleFrom, outlet: Real) -> Silo {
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
        diameter: span,
        height,
        hopper_angle_deg: angle,
        angle_from: from,
        outlet_diameter: outlet,
    }
}
