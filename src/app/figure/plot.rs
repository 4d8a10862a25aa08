//! Line plots (the paper's pressure figures, the work-precision diagram): one or more charts
//! in rows of up to three under a figure title, each with axis labels and units and a legend,
//! linear or log-log, with optional error bars, drawn with plotters into an RGB canvas with the
//! embedded font.

use super::draw::{register_font, text_style, Canvas};
use plotters::prelude::*;

/// Colours of successive series (the paper's figures are black and white; these stay
/// distinct in grey too).
const COLOURS: [RGBColor; 5] = [
    RGBColor(20, 20, 20),
    RGBColor(200, 60, 40),
    RGBColor(40, 110, 190),
    RGBColor(60, 150, 60),
    RGBColor(150, 80, 170),
];

/// One line.
#[derive(Clone, Debug)]
pub struct Series {
    /// Its legend entry.
    pub label: String,
    /// Points (x, y) in the chart's units.
    pub points: Vec<(f64, f64)>,
    /// Its colour's index in the palette (the same quantity keeps its colour across charts).
    pub colour: usize,
    /// Half-heights of error bars at the points, in y units (empty: no bars).
    pub bars: Vec<f64>,
}

/// One chart.
#[derive(Clone, Debug)]
pub struct Chart {
    /// Its caption.
    pub caption: String,
    /// The x axis label, with its unit.
    pub x_desc: String,
    /// The y axis label, with its unit.
    pub y_desc: String,
    /// Its lines.
    pub series: Vec<Series>,
    /// Logarithmic x and y axes (points with a coordinate <= 0 are left out), else linear
    /// with y from 0.
    pub log_axes: bool,
}

/// The charts under `title`, in rows of up to three, on a canvas of `size` (px). A linear
/// chart's ranges cover its data (y from 0, as pressures are), padded by 5 %; a log-log chart's
/// cover its positive data and bars, widened by a fifth of a decade.
pub fn charts(size: (u32, u32), title: &str, charts: &[Chart]) -> Result<Canvas, String> {
    register_font();
    let mut canvas = Canvas::new(size);
    {
        let root = BitMapBackend::with_buffer(&mut canvas.rgb, size).into_drawing_area();
        let (head, body) = root.split_vertically(44);
        head.draw_text(title, &text_style(20), (12, 12))
            .map_err(|e| e.to_string())?;
        let cols = charts.len().clamp(1, 3);
        let rows = charts.len().div_ceil(cols).max(1);
        for (chart, cell) in charts.iter().zip(body.split_evenly((rows, cols))) {
            if chart.log_axes {
                let (x, y) = log_ranges(chart);
                draw(&cell, chart, x.log_scale(), y.log_scale())?;
            } else {
                let (x, y) = linear_ranges(chart);
                draw(&cell, chart, x, y)?;
            }
        }
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(canvas)
}

type Cell<'a> = DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>;

fn linear_ranges(chart: &Chart) -> (std::ops::Range<f64>, std::ops::Range<f64>) {
    let (mut x0, mut x1, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, 0.0f64);
    for s in &chart.series {
        for (k, &(x, y)) in s.points.iter().enumerate() {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y1 = y1.max(y + s.bars.get(k).copied().unwrap_or(0.0));
        }
    }
    if !x0.is_finite() || x1 <= x0 {
        (x0, x1) = (0.0, 1.0);
    }
    let y1 = if y1 > 0.0 { y1 * 1.05 } else { 1.0 };
    let pad = 0.02 * (x1 - x0);
    (x0 - pad..x1 + pad, 0.0..y1)
}

fn log_ranges(chart: &Chart) -> (std::ops::Range<f64>, std::ops::Range<f64>) {
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for s in &chart.series {
        for (k, &(x, y)) in s.points.iter().enumerate() {
            if x > 0.0 && y > 0.0 {
                let b = s.bars.get(k).copied().unwrap_or(0.0);
                (x0, x1) = (x0.min(x), x1.max(x));
                (y0, y1) = (y0.min(if y > b { y - b } else { y }), y1.max(y + b));
            }
        }
    }
    let widen = |lo: f64, hi: f64| {
        if lo > hi {
            (0.1, 1.0)
        } else {
            (lo / 10f64.powf(0.2), hi * 10f64.powf(0.2))
        }
    };
    let ((x0, x1), (y0, y1)) = (widen(x0, x1), widen(y0, y1));
    (x0..x1, y0..y1)
}

/// One chart into its cell, on the axes `x`, `y`.
fn draw<X, Y>(cell: &Cell, chart: &Chart, x: X, y: Y) -> Result<(), String>
where
    X: plotters::coord::ranged1d::AsRangedCoord<Value = f64>,
    Y: plotters::coord::ranged1d::AsRangedCoord<Value = f64>,
    X::CoordDescType: plotters::coord::ranged1d::ValueFormatter<f64>,
    Y::CoordDescType: plotters::coord::ranged1d::ValueFormatter<f64>,
{
    let mut ch = ChartBuilder::on(cell)
        .caption(&chart.caption, text_style(16))
        .margin(12)
        .x_label_area_size(46)
        .y_label_area_size(64)
        .build_cartesian_2d(x, y)
        .map_err(|e| e.to_string())?;
    // Log axes label their ticks as 1e-3, 2e-3, ...; linear ones as plotters does.
    let log_label = |v: &f64| format!("{v:.0e}");
    let lin_label = |v: &f64| format!("{}", (v * 1e6).round() / 1e6);
    let label: &dyn Fn(&f64) -> String = if chart.log_axes {
        &log_label
    } else {
        &lin_label
    };
    ch.configure_mesh()
        .x_label_formatter(label)
        .y_label_formatter(label)
        .x_desc(chart.x_desc.as_str())
        .y_desc(chart.y_desc.as_str())
        .label_style(text_style(13))
        .axis_desc_style(text_style(14))
        .light_line_style(RGBColor(235, 235, 235))
        .bold_line_style(RGBColor(215, 215, 215))
        .draw()
        .map_err(|e| e.to_string())?;
    for s in &chart.series {
        let c = COLOURS[s.colour % COLOURS.len()];
        let shown = |&&(x, y): &&(f64, f64)| !chart.log_axes || (x > 0.0 && y > 0.0);
        let pts: Vec<(f64, f64)> = s.points.iter().filter(shown).copied().collect();
        ch.draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(2)))
            .map_err(|e| e.to_string())?
            .label(s.label.as_str())
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 24, y)], c.stroke_width(2)));
        if s.bars.is_empty() {
            continue;
        }
        ch.draw_series(pts.iter().map(|&p| Circle::new(p, 3, c.filled())))
            .map_err(|e| e.to_string())?;
        // Each bar from y - b (or, on log axes, a tenth of y where b >= y) to y + b.
        let bars = s.points.iter().zip(&s.bars).filter(|(p, _)| shown(p));
        ch.draw_series(bars.map(|(&(x, y), &b)| {
            let lo = if chart.log_axes && b >= y {
                0.1 * y
            } else {
                y - b
            };
            PathElement::new([(x, lo), (x, y + b)], c.stroke_width(1))
        }))
        .map_err(|e| e.to_string())?;
    }
    ch.configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.9))
        .border_style(RGBColor(120, 120, 120))
        .label_font(text_style(13))
        .draw()
        .map_err(|e| e.to_string())?;
    Ok(())
}
