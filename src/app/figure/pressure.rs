//! The paper's pressure figures from the runs: Fig. 4, 9 and 10, the normal pressure against
//! time on some hopper-wall segments (filling at 32 and 172 ml/s, 45 degrees; varied and
//! constant discharge, 30 degrees); Fig. 5 and 11, the mean normal pressure along the hopper
//! wall, C to D of Fig. 2 (Fig. 5: filling at 15, 45 and 60 degrees, (a) 32 and (b) 172 ml/s;
//! Fig. 11: (a) varied discharge at 30, 45 and 60 degrees, (b) varied against constant at 45).
//!
//! The series come from the runs' pressure frames (each the mean over one output frame, 0.1 s),
//! the means from the runs' summaries (`wall_segments`: the mean over the `[pressure]` window,
//! here the whole run); for Fig. 11 a full-size `recordings/NAME.summary.json` from
//! `siloflow run` is used where one exists.

use super::papers::{run_of, QUICK_TIME_DIVISOR};
use super::plot::{Chart, Series};
use super::runs::{self, Run};
use std::path::Path;

/// A pressure figure ready to draw: its title and charts, and the seconds spent simulating.
pub struct PlotFigure {
    /// Title.
    pub title: String,
    /// Charts, side by side.
    pub charts: Vec<Chart>,
    /// Image size (px).
    pub size: (u32, u32),
    /// Wall-clock seconds of simulation it needed (0 when all was kept).
    pub sim_s: f64,
}

/// How far the pressure runs go: the paper's 90 s of discharge (a varied one stops when the
/// silo is empty, after about 8 s), or 3 s quick.
fn end_time(quick: bool) -> f64 {
    if quick {
        3.0
    } else {
        90.0
    }
}

fn mode(quick: bool) -> &'static str {
    if quick {
        " [quick: 2,500 beans, first 3 s]"
    } else {
        ""
    }
}

/// How far the filling runs go: the paper's last filling time, 110 s (Fig. 3), or 110 s / 40
/// quick (the time the quick Fig. 3 keeps).
fn fill_end_time(quick: bool) -> f64 {
    if quick {
        110.0 / QUICK_TIME_DIVISOR
    } else {
        110.0
    }
}

fn fill_mode(quick: bool) -> String {
    if quick {
        format!(" [quick: 2,500 beans, first {:.2} s]", fill_end_time(true))
    } else {
        String::new()
    }
}

/// One chart of the normal pressure against time on segments 1, 4, 7 and 10 of the left
/// hopper wall (counted from the outlet), from t = 0 (not the settling) to `t` (s).
fn series_chart(run: &Run, t: f64, caption: &str) -> Result<Chart, String> {
    let pts = run.pressure(t)?;
    let segments = run.scn.pressure.as_ref().map_or(10, |p| p.segments);
    let series = [0, 3, 6, 9]
        .iter()
        .filter(|&&k| k < segments)
        .enumerate()
        .map(|(i, &k)| Series {
            label: format!("segment {}", k + 1),
            colour: i,
            points: pts
                .iter()
                .filter(|p| p.wall == "left_hopper" && p.t >= 0.0)
                .filter_map(|p| p.normal_pa.get(k).map(|&v| (p.t, v as f64 / 1000.0)))
                .collect(),
            bars: Vec::new(),
        })
        .collect();
    Ok(Chart {
        caption: format!(
            "{caption}segments of {segments} from the outlet, means over 0.1 s ({} thickness)",
            thickness(run)
        ),
        x_desc: "t (s)".into(),
        y_desc: "normal pressure (kPa)".into(),
        series,
        log_axes: false,
    })
}

/// Fig. 9 (`varied`) or 10 (`constant`): the discharges at 30 degrees; Fig. 4: the fillings
/// at 32 and 172 ml/s, 45 degrees, side by side.
pub fn series_figure(n: u32, quick: bool, threads: usize) -> Result<PlotFigure, String> {
    if n == 4 {
        let t = fill_end_time(quick);
        let runs = [
            run_of("fill_q32_a45", quick)?,
            run_of("fill_q172_a45", quick)?,
        ];
        let sim_s = runs::ensure(&[(&runs[0], vec![t]), (&runs[1], vec![t])], threads)?;
        return Ok(PlotFigure {
            title: format!(
                "Fig. 4: normal pressure on the left hopper wall while filling, 45°, 0.08 m outlet{}",
                fill_mode(quick)
            ),
            charts: vec![
                series_chart(&runs[0], t, "(a) Q = 32 ml/s: ")?,
                series_chart(&runs[1], t, "(b) Q = 172 ml/s: ")?,
            ],
            size: (1500, 650),
            sim_s,
        });
    }
    let (scenario, what) = if n == 9 {
        ("discharge_varied_a30", "varied")
    } else {
        ("discharge_constant_a30", "constant")
    };
    let run = run_of(scenario, quick)?;
    let t = end_time(quick);
    let sim_s = runs::ensure(&[(&run, vec![t])], threads)?;
    Ok(PlotFigure {
        title: format!(
            "Fig. {n}: normal pressure on the left hopper wall, {what} discharge, 30°{}",
            mode(quick)
        ),
        charts: vec![series_chart(&run, t, "")?],
        size: (1100, 650),
        sim_s,
    })
}

/// Fig. 5: the mean normal pressure along the hopper wall over the filling, 15, 45 and 60
/// degrees, (a) at 32 and (b) at 172 ml/s.
pub fn fill_profile_figure(quick: bool, threads: usize) -> Result<PlotFigure, String> {
    let t = fill_end_time(quick);
    let mut runs = Vec::new();
    for q in [32, 172] {
        for a in [15, 45, 60] {
            runs.push((q, a, run_of(&format!("fill_q{q}_a{a}"), quick)?));
        }
    }
    let jobs: Vec<(&Run, Vec<f64>)> = runs.iter().map(|(_, _, r)| (r, vec![t])).collect();
    let sim_s = runs::ensure(&jobs, threads)?;
    let mut charts = Vec::new();
    for (tag, q) in [("(a)", 32), ("(b)", 172)] {
        let mut series = Vec::new();
        for (i, (_, a, run)) in runs.iter().filter(|r| r.0 == q).enumerate() {
            series.push(Series {
                label: format!("{a}°"),
                colour: i,
                points: profile(&run.summary(t)?)?,
                bars: Vec::new(),
            });
        }
        charts.push(Chart {
            caption: format!("{tag} Q = {q} ml/s, mean over the filling"),
            x_desc: "distance along the hopper wall from the outlet (m)".into(),
            y_desc: "mean normal pressure (kPa)".into(),
            series,
            log_axes: false,
        });
    }
    Ok(PlotFigure {
        title: format!(
            "Fig. 5: mean normal pressure along the hopper walls while filling, left and right averaged{}",
            fill_mode(quick)
        ),
        charts,
        size: (1300, 650),
        sim_s,
    })
}

fn thickness(run: &Run) -> String {
    run.scn.pressure.as_ref().map_or("the default".into(), |p| {
        format!("{:.1} mm", p.thickness_m * 1000.0)
    })
}

/// Fig. 11: the mean normal pressure per hopper segment against the distance from the outlet,
/// left and right walls averaged.
pub fn profile_figure(quick: bool, threads: usize) -> Result<PlotFigure, String> {
    let t = end_time(quick);
    let names = [
        "discharge_varied_a30",
        "discharge_varied_a45",
        "discharge_varied_a60",
        "discharge_constant_a45",
    ];
    // A full-size run's own summary where one was made (`siloflow run`), else a kept run.
    let mut sources = Vec::new();
    let mut jobs = Vec::new();
    for name in names {
        let kept = format!("recordings/{name}.summary.json");
        let reuse = !quick && Path::new(&kept).is_file();
        let run = run_of(name, quick)?;
        sources.push((name, reuse.then_some(kept), run));
    }
    for (_, reuse, run) in &sources {
        if reuse.is_none() {
            jobs.push((run, vec![t]));
        }
    }
    let sim_s = runs::ensure(&jobs, threads)?;
    let mut profiles = Vec::new();
    for (name, reuse, run) in &sources {
        let summary = match reuse {
            Some(p) => {
                let text = std::fs::read_to_string(p).map_err(|e| format!("{p}: {e}"))?;
                serde_json::from_str(&text).map_err(|e| format!("{p}: {e}"))?
            }
            None => run.summary(t)?,
        };
        profiles.push((*name, profile(&summary)?));
    }
    let label = |name: &str| {
        let (kind, a) = name
            .trim_start_matches("discharge_")
            .split_once("_a")
            .unwrap_or((name, "?"));
        format!("{kind}, {a}°")
    };
    let chart = |caption: &str, pick: &[usize]| Chart {
        caption: caption.into(),
        x_desc: "distance along the hopper wall from the outlet (m)".into(),
        y_desc: "mean normal pressure (kPa)".into(),
        series: pick
            .iter()
            .map(|&i| Series {
                label: label(profiles[i].0),
                colour: i,
                points: profiles[i].1.clone(),
                bars: Vec::new(),
            })
            .collect(),
        log_axes: false,
    };
    Ok(PlotFigure {
        title: format!(
            "Fig. 11: mean normal pressure along the hopper walls (C to D), left and right averaged{}",
            mode(quick)
        ),
        charts: vec![
            chart("(a) varied discharge, three hopper angles", &[0, 1, 2]),
            chart("(b) varied against constant discharge, 45°", &[1, 3]),
        ],
        size: (1300, 650),
        sim_s,
    })
}

/// (distance from the outlet (m), mean normal pressure (kPa)) per hopper segment, the left and
/// right walls averaged, from a summary's `wall_segments`.
fn profile(summary: &serde_json::Value) -> Result<Vec<(f64, f64)>, String> {
    let segs = summary["wall_segments"]
        .as_array()
        .cloned()
        .unwrap_or_default();
    let mut by_index: Vec<(f64, f64, usize)> = Vec::new();
    for wall in ["left_hopper", "right_hopper"] {
        let of_wall: Vec<&serde_json::Value> = segs.iter().filter(|s| s["wall"] == wall).collect();
        let Some(first) = of_wall.iter().find(|s| s["index"] == 0) else {
            continue;
        };
        let a0 = point(&first["a_m"]);
        for s in &of_wall {
            let i = s["index"].as_u64().unwrap_or(0) as usize;
            let (a, b) = (point(&s["a_m"]), point(&s["b_m"]));
            let mid = [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0];
            let d = ((mid[0] - a0[0]).powi(2) + (mid[1] - a0[1]).powi(2)).sqrt();
            let p = s["mean_normal_pressure_pa"].as_f64().unwrap_or(0.0) / 1000.0;
            if by_index.len() <= i {
                by_index.resize(i + 1, (0.0, 0.0, 0));
            }
            let e = &mut by_index[i];
            *e = (e.0 + d, e.1 + p, e.2 + 1);
        }
    }
    if by_index.iter().all(|e| e.2 == 0) {
        return Err(
            "the run's summary has no hopper-wall segments (no [pressure] section?)".into(),
        );
    }
    Ok(by_index
        .into_iter()
        .filter(|e| e.2 > 0)
        .map(|(d, p, n)| (d / n as f64, p / n as f64))
        .collect())
}

fn point(v: &serde_json::Value) -> [f64; 2] {
    [v[0].as_f64().unwrap_or(0.0), v[1].as_f64().unwrap_or(0.0)]
}
