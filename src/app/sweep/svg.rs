//! A plot of one column of the table against another (an axis), as an SVG written by hand:
//! axes with 1-2-5 ticks, a grid, the points, a line per series and a legend.
//!
//! The series are the combinations of the other axes' values (for the clogging sweep: one
//! per seed; the legend names those axes and each series by its values), so a plot of `clogged` against `silo.outlet_width_m` shows every run. A column
//! of booleans plots as 0 and 1; an axis of text (or inline tables) is placed in the order of
//! its values.

use super::table::{Kind, Table};
use std::fmt::Write as _;

const W: f64 = 760.0;
const H: f64 = 460.0;
const LEFT: f64 = 80.0;
const RIGHT: f64 = 230.0;
const TOP: f64 = 40.0;
const BOTTOM: f64 = 60.0;
const COLORS: [&str; 10] = [
    "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f",
    "#bcbd22", "#17becf",
];

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// At most `n` characters of `s`, the cut marked with an ellipsis.
fn short(s: &str, n: usize) -> String {
    if s.chars().count() <= n.max(4) {
        s.to_string()
    } else {
        s.chars().take(n.max(4) - 1).chain(['\u{2026}']).collect()
    }
}

/// Tick positions over [lo, hi]: about five, at 1, 2 or 5 times a power of ten.
pub fn ticks(lo: f64, hi: f64) -> Vec<f64> {
    let span = (hi - lo).abs().max(f64::MIN_POSITIVE);
    let raw = span / 5.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last).map(|k| k as f64 * step).collect()
}

fn fmt_tick(v: f64, step: f64) -> String {
    let decimals = if step >= 1.0 {
        0
    } else {
        (-step.log10().floor()) as usize
    };
    let v = if v.abs() < step * 1e-9 { 0.0 } else { v };
    if v != 0.0 && (v.abs() >= 1e6 || v.abs() < 1e-4) {
        format!("{v:.2e}")
    } else {
        format!("{v:.decimals$}")
    }
}

fn range(vals: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in vals {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo < 1e-12 * hi.abs().max(1.0) {
        let pad = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
        return (lo - pad, hi + pad);
    }
    let pad = 0.05 * (hi - lo);
    (lo - pad, hi + pad)
}

/// The SVG of `column` against `against`.
pub fn plot(t: &Table, column: &str, against: &str) -> Result<String, String> {
    let names = || {
        t.columns
            .iter()
            .map(|c| c.name.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    };
    let ycol = t
        .column(column)
        .ok_or_else(|| format!("--plot {column}: no such column; the table has {}", names()))?;
    let xcol = t.column(against).ok_or_else(|| {
        format!(
            "--against {against}: no such column; the axes are {} (any column of the table \
             works: {})",
            t.axes()
                .iter()
                .map(|c| c.name.as_str())
                .collect::<Vec<_>>()
                .join(", "),
            names()
        )
    })?;
    if ycol.kind() == Kind::Text {
        return Err(format!(
            "--plot {column}: the column holds text, not numbers; plot a numeric or true/false \
             column (e.g. mean_flow_rate_kg_s, discharged, clogged)"
        ));
    }
    // x: numbers, or the order of first appearance of each text value.
    let mut cats: Vec<String> = Vec::new();
    let xkind = xcol.kind();
    let x_of = |r: usize, cats: &mut Vec<String>| -> Option<f64> {
        if matches!(xkind, Kind::Int | Kind::Float | Kind::Bool) {
            return xcol.number(r);
        }
        if xcol.cells[r].is_null() {
            return None;
        }
        let s = xcol.text(r, xkind);
        let i = cats.iter().position(|c| *c == s).unwrap_or_else(|| {
            cats.push(s);
            cats.len() - 1
        });
        Some(i as f64)
    };
    let others: Vec<_> = t.axes().iter().filter(|c| c.name != against).collect();
    let mut series: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
    for r in 0..t.rows() {
        let (Some(x), Some(y)) = (x_of(r, &mut cats), ycol.number(r)) else {
            continue;
        };
        let label = if others.is_empty() {
            column.to_string()
        } else {
            others
                .iter()
                .map(|c| c.text(r, c.kind()))
                .collect::<Vec<_>>()
                .join(", ")
        };
        match series.iter_mut().find(|(l, _)| *l == label) {
            Some((_, pts)) => pts.push((x, y)),
            None => series.push((label, vec![(x, y)])),
        }
    }
    if series.is_empty() {
        return Err(format!(
            "--plot {column}: no point has both {column} and {against} (are the points done? \
             `siloflow collect` shows their state)"
        ));
    }
    let all = || series.iter().flat_map(|(_, p)| p.iter());
    let (x0, x1) = if cats.is_empty() {
        range(all().map(|p| p.0))
    } else {
        (-0.5, cats.len() as f64 - 0.5)
    };
    let (y0, y1) = range(all().map(|p| p.1));
    let (pw, ph) = (W - LEFT - RIGHT, H - TOP - BOTTOM);
    let sx = |x: f64| LEFT + (x - x0) / (x1 - x0) * pw;
    let sy = |y: f64| TOP + ph - (y - y0) / (y1 - y0) * ph;
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{W}\" height=\"{H}\" \
         viewBox=\"0 0 {W} {H}\" font-family=\"sans-serif\" font-size=\"12\">\n\
         <rect width=\"{W}\" height=\"{H}\" fill=\"white\"/>\n\
         <text x=\"{}\" y=\"22\" text-anchor=\"middle\" font-size=\"15\">{} against {}</text>\n",
        LEFT + pw / 2.0,
        esc(column),
        esc(against)
    );
    let xt = if cats.is_empty() {
        ticks(x0, x1)
    } else {
        (0..cats.len()).map(|i| i as f64).collect()
    };
    let xstep = if xt.len() > 1 { xt[1] - xt[0] } else { 1.0 };
    for &v in &xt {
        let x = sx(v);
        let label = if cats.is_empty() {
            fmt_tick(v, xstep)
        } else {
            short(&cats[v as usize], (pw / xt.len() as f64 / 7.0) as usize)
        };
        let _ = writeln!(
            s,
            "<line x1=\"{x:.1}\" y1=\"{TOP}\" x2=\"{x:.1}\" y2=\"{:.1}\" stroke=\"#e5e5e5\"/>\
             <line x1=\"{x:.1}\" y1=\"{:.1}\" x2=\"{x:.1}\" y2=\"{:.1}\" stroke=\"black\"/>\
             <text x=\"{x:.1}\" y=\"{:.1}\" text-anchor=\"middle\">{}</text>",
            TOP + ph,
            TOP + ph,
            TOP + ph + 5.0,
            TOP + ph + 19.0,
            esc(&label)
        );
    }
    let yt = ticks(y0, y1);
    let ystep = if yt.len() > 1 { yt[1] - yt[0] } else { 1.0 };
    for &v in &yt {
        let y = sy(v);
        let _ = writeln!(
            s,
            "<line x1=\"{LEFT}\" y1=\"{y:.1}\" x2=\"{:.1}\" y2=\"{y:.1}\" stroke=\"#e5e5e5\"/>\
             <line x1=\"{:.1}\" y1=\"{y:.1}\" x2=\"{LEFT}\" y2=\"{y:.1}\" stroke=\"black\"/>\
             <text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"end\">{}</text>",
            LEFT + pw,
            LEFT - 5.0,
            LEFT - 8.0,
            y + 4.0,
            fmt_tick(v, ystep)
        );
    }
    let _ = writeln!(
        s,
        "<rect x=\"{LEFT}\" y=\"{TOP}\" width=\"{pw}\" height=\"{ph}\" fill=\"none\" \
         stroke=\"black\"/>\n\
         <text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"middle\">{}</text>\n\
         <text x=\"18\" y=\"{:.1}\" text-anchor=\"middle\" transform=\"rotate(-90 18 {:.1})\">{}</text>",
        LEFT + pw / 2.0,
        H - 18.0,
        esc(against),
        TOP + ph / 2.0,
        TOP + ph / 2.0,
        esc(column)
    );
    // The legend: the other axes' names above, each series by their values.
    let title = if others.is_empty() {
        String::new()
    } else {
        others
            .iter()
            .map(|c| c.name.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    };
    let _ = writeln!(
        s,
        "<text x=\"{:.1}\" y=\"{:.1}\" font-weight=\"bold\">{}</text>",
        LEFT + pw + 10.0,
        TOP + 10.0,
        esc(&short(&title, 32))
    );
    for (k, (label, pts)) in series.iter_mut().enumerate() {
        let color = COLORS[k % COLORS.len()];
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        if pts.len() > 1 {
            let path: Vec<String> = pts
                .iter()
                .map(|&(x, y)| format!("{:.1},{:.1}", sx(x), sy(y)))
                .collect();
            let _ = writeln!(
                s,
                "<polyline points=\"{}\" fill=\"none\" stroke=\"{color}\" stroke-width=\"1.5\"/>",
                path.join(" ")
            );
        }
        for &(x, y) in pts.iter() {
            let _ = writeln!(
                s,
                "<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"3.5\" fill=\"{color}\"/>",
                sx(x),
                sy(y)
            );
        }
        let ly = TOP + 28.0 + 18.0 * k as f64;
        let lx = LEFT + pw + 15.0;
        let _ = writeln!(
            s,
            "<circle cx=\"{lx}\" cy=\"{ly:.1}\" r=\"4\" fill=\"{color}\"/>\
             <text x=\"{:.1}\" y=\"{:.1}\">{}</text>",
            lx + 10.0,
            ly + 4.0,
            esc(&short(label, 30))
        );
    }
    s.push_str("</svg>\n");
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_fall_on_round_numbers_inside_the_range() {
        let t = ticks(0.0, 1.0);
        assert_eq!(t.len(), 6);
        assert!(t
            .iter()
            .zip([0.0, 0.2, 0.4, 0.6, 0.8, 1.0])
            .all(|(a, b)| (a - b).abs() < 1e-12));
        let t = ticks(0.037, 0.083);
        assert!(t.first().unwrap() >= &0.037 && t.last().unwrap() <= &0.083);
        assert!(t.len() >= 3 && t.len() <= 11, "{t:?}");
        assert_eq!(fmt_tick(0.04, 0.01), "0.04");
        assert_eq!(fmt_tick(150.0, 50.0), "150");
    }
}
