//! The paper's figures: which scenario, which times and which quantities each one shows.
//!
//! Particle panels (Fig. 3, 6, 7, 8) are states of the studies' scenarios at the paper's times
//! (its captions: Fig. 3 at 30, 70 and 110 s of filling, Fig. 7 at 10, 19 and 22 s, Fig. 8 at
//! 42, 47 and 52 s of discharge; Fig. 6 gives no time, so we show 3 s). Plots (Fig. 4, 5 of
//! the filling to 110 s; 9, 10, 11 of the discharges) are the runs' wall pressures. `--quick` runs each scenario with a third of its beans
//! (2,500), settles a lattice fill for 0.5 s instead of 1 s, and takes the paper's times
//! divided by 40 (the insertion-time strata of a filling too), so a figure takes a minute or
//! two on 2 cores instead of an hour; every title says so.

use super::runs::Run;
use crate::app::sweep::expand::place;
use toml_edit::{DocumentMut, Value};

/// The studies' scenario files the figures use, embedded so `figure` runs anywhere.
const SCENARIOS: [(&str, &str); 14] = [
    (
        "fill_q32_a45",
        include_str!("../../../scenarios/fill_q32_a45.toml"),
    ),
    (
        "fill_q172_a45",
        include_str!("../../../scenarios/fill_q172_a45.toml"),
    ),
    (
        "fill_q32_a15",
        include_str!("../../../scenarios/fill_q32_a15.toml"),
    ),
    (
        "fill_q32_a60",
        include_str!("../../../scenarios/fill_q32_a60.toml"),
    ),
    (
        "fill_q172_a15",
        include_str!("../../../scenarios/fill_q172_a15.toml"),
    ),
    (
        "fill_q172_a60",
        include_str!("../../../scenarios/fill_q172_a60.toml"),
    ),
    (
        "discharge_varied_a15",
        include_str!("../../../scenarios/discharge_varied_a15.toml"),
    ),
    (
        "discharge_varied_a30",
        include_str!("../../../scenarios/discharge_varied_a30.toml"),
    ),
    (
        "discharge_varied_a45",
        include_str!("../../../scenarios/discharge_varied_a45.toml"),
    ),
    (
        "discharge_varied_a60",
        include_str!("../../../scenarios/discharge_varied_a60.toml"),
    ),
    (
        "arching_a15_d004",
        include_str!("../../../scenarios/arching_a15_d004.toml"),
    ),
    (
        "zigzag_a30",
        include_str!("../../../scenarios/zigzag_a30.toml"),
    ),
    (
        "discharge_constant_a30",
        include_str!("../../../scenarios/discharge_constant_a30.toml"),
    ),
    (
        "discharge_constant_a45",
        include_str!("../../../scenarios/discharge_constant_a45.toml"),
    ),
];

/// The figures `siloflow figure N` makes, with what each shows.
pub const KNOWN: [(u32, &str); 9] = [
    (
        3,
        "filling patterns at 32 and 172 ml/s, 45-degree hopper, at 30, 70 and 110 s",
    ),
    (
        4,
        "normal pressure against time on hopper segments while filling, 32 and 172 ml/s, 45 degrees",
    ),
    (
        5,
        "mean normal pressure along the hopper wall while filling: 15/45/60 degrees at 32 and 172 ml/s",
    ),
    (6, "varied discharge at 15, 30, 45 and 60 degrees (strata)"),
    (
        7,
        "arching over the 0.04 m outlet, 15 degrees, at 10, 19 and 22 s",
    ),
    (8, "zig-zag flow, 30 degrees, at 42, 47 and 52 s"),
    (
        9,
        "normal pressure against time on hopper segments, varied discharge, 30 degrees",
    ),
    (
        10,
        "normal pressure against time on hopper segments, constant discharge, 30 degrees",
    ),
    (
        11,
        "mean normal pressure along the hopper wall: 30/45/60 degrees; varied against constant",
    ),
];

/// How many of a scenario's beans a quick run keeps, its settling time and its time scale.
const QUICK_BEANS: f64 = 1.0 / 3.0;
const QUICK_SETTLE_S: f64 = 0.5;
/// Quick runs take the paper's times divided by this.
pub const QUICK_TIME_DIVISOR: f64 = 40.0;

/// The embedded scenario file of this name, if it is one of the studies the figures use (or
/// the default scene).
pub fn embedded_scenario(name: &str) -> Option<&'static str> {
    if name == "default" {
        return Some(crate::app::cli::DEFAULT_SCENARIO);
    }
    SCENARIOS.iter().find(|(n, _)| *n == name).map(|(_, s)| *s)
}

/// The run of a study scenario, its quick variant if `quick` (see the module's notes).
pub fn run_of(name: &str, quick: bool) -> Result<Run, String> {
    let src = embedded_scenario(name).ok_or_else(|| format!("no embedded scenario {name}"))?;
    if !quick {
        return Run::new(name, src.to_string());
    }
    let mut doc: DocumentMut = src.parse().map_err(|e| format!("{name}: {e}"))?;
    let full = Run::new(name, src.to_string())?;
    let mut set = |key: &str, v: Value| {
        let path: Vec<String> = key.split('.').map(str::to_string).collect();
        place(doc.as_table_mut(), &path, &v, "siloflow figure --quick")
    };
    if let Some(fill) = &full.scn.fill {
        for (i, c) in fill.classes.iter().enumerate() {
            let n = (c.count as f64 * QUICK_BEANS).round() as i64;
            set(&format!("particles.classes.{i}.count"), Value::from(n))?;
        }
        if matches!(fill.method, crate::config::FillMethod::Lattice { .. }) {
            set("particles.fill.settle_s", Value::from(QUICK_SETTLE_S))?;
        }
    }
    if let Some(p) = full.scn.strata_fill_period_s {
        set("strata.fill_period_s", Value::from(p / QUICK_TIME_DIVISOR))?;
    }
    let text = format!(
        "# The quick variant `siloflow figure --quick` runs: a third of the beans, a shorter \
         settling and (a filling) strata {QUICK_TIME_DIVISOR} times shorter.\n{doc}"
    );
    Run::new(&format!("{name}-quick"), text)
}

/// One panel of a particle figure: a scenario at a time.
#[derive(Clone, Debug)]
pub struct PanelSpec {
    /// Study scenario.
    pub scenario: &'static str,
    /// The panel's label, e.g. "(a) Q = 32 ml/s".
    pub label: String,
    /// The paper's time (s), where its caption gives one.
    pub paper_t: Option<f64>,
    /// The time shown (s).
    pub t: f64,
}

/// A particle figure: its panels in a grid, the image size and its title.
#[derive(Clone, Debug)]
pub struct PanelFigure {
    /// Figure number.
    pub n: u32,
    /// Title.
    pub title: String,
    /// Panels, row by row.
    pub panels: Vec<PanelSpec>,
    /// Rows and columns.
    pub grid: (usize, usize),
    /// Image size (px).
    pub size: (u32, u32),
}

/// The particle figure `n` (3, 6, 7 or 8), full or quick.
pub fn panel_figure(n: u32, quick: bool) -> Option<PanelFigure> {
    let at = |paper: f64| {
        if quick {
            paper / QUICK_TIME_DIVISOR
        } else {
            paper
        }
    };
    let letters = ["a", "b", "c", "d", "e", "f"];
    let series = |scenario: &'static str, what: &str, times: &[f64], first: usize| {
        times
            .iter()
            .enumerate()
            .map(|(i, &p)| PanelSpec {
                scenario,
                label: format!("({}) {what}", letters[first + i])
                    .trim_end()
                    .to_string(),
                paper_t: Some(p),
                t: at(p),
            })
            .collect::<Vec<_>>()
    };
    let (what, panels, grid, size) = match n {
        3 => {
            let mut p = series("fill_q32_a45", "Q = 32 ml/s", &[30.0, 70.0, 110.0], 0);
            p.extend(series(
                "fill_q172_a45",
                "Q = 172 ml/s",
                &[30.0, 70.0, 110.0],
                3,
            ));
            (
                "filling, 45° hopper, 0.08 m outlet, strata by insertion time",
                p,
                (2, 3),
                (1050, 1900),
            )
        }
        6 => {
            let t = if quick { 1.0 } else { 3.0 };
            let p = [15, 30, 45, 60]
                .iter()
                .zip([
                    "discharge_varied_a15",
                    "discharge_varied_a30",
                    "discharge_varied_a45",
                    "discharge_varied_a60",
                ])
                .enumerate()
                .map(|(i, (a, s))| PanelSpec {
                    scenario: s,
                    label: format!("({}) α = {a}°", letters[i]),
                    paper_t: None,
                    t,
                })
                .collect();
            (
                "varied discharge, 0.06 m outlet, strata (the paper gives no time)",
                p,
                (1, 4),
                (1400, 1000),
            )
        }
        7 => (
            "arching, 15° hopper, 0.04 m outlet",
            series("arching_a15_d004", "", &[10.0, 19.0, 22.0], 0),
            (1, 3),
            (1050, 1000),
        ),
        8 => (
            "zig-zag flow, 30° hopper, 0.06 m outlet",
            series("zigzag_a30", "", &[42.0, 47.0, 52.0], 0),
            (1, 3),
            (1050, 1000),
        ),
        _ => return None,
    };
    let mode = match (quick, n) {
        (false, _) => String::new(),
        (true, 6) => " [quick: 2,500 beans]".to_string(),
        (true, _) => format!(" [quick: 2,500 beans, paper's t / {QUICK_TIME_DIVISOR:.0}]"),
    };
    Some(PanelFigure {
        n,
        title: format!("Fig. {n}: {what}{mode}"),
        panels,
        grid,
        size,
    })
}

/// A panel's caption: its label, the time shown and the paper's time where they differ, and
/// a note where the run ended before the time asked (a varied discharge that emptied the silo).
pub fn panel_caption(p: &PanelSpec, shown_t: f64) -> String {
    let paper = match p.paper_t {
        Some(pt) if (pt - p.t).abs() > 1e-9 => format!(" (paper: {} s)", seconds(pt)),
        _ => String::new(),
    };
    let late = if shown_t < p.t - 0.01 {
        ", the silo emptied"
    } else {
        ""
    };
    let sep = if p.label.ends_with(')') { " " } else { ", " };
    format!("{}{sep}t = {} s{paper}{late}", p.label, seconds(shown_t))
}

/// A time in seconds with no more digits than it needs (at most three decimals).
pub fn seconds(t: f64) -> String {
    let s = format!("{t:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.to_string()
    }
}
