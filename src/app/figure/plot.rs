//! Line plots (the paper's pressure figures): one or more charts side by side under a figure
//! title, each with axis labels and units and a legend, drawn with plotters into an RGB
//! canvas with the embedded font.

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
}

/// The charts side by side under `title`, on a canvas of `size` (px). Each chart's ranges
/// cover its data (y from 0, as pressures are), padded by 5 %.
pub fn charts(size: (u32, u32), title: &str, charts: &[Chart]) -> Result<Canvas, String> {
    register_font();
    let mut canvas = Canvas::new(size);
    {
        let root = BitMapBackend::with_buffer(&mut canvas.rgb, size).into_drawing_area();
        let (head, body) = root.split_vertically(44);
        head.draw_text(title, &text_style(20), (12, 12))
            .map_err(|e| e.to_string())?;
        for (chart, cell) in charts
            .iter()
            .zip(body.split_evenly((1, charts.len().max(1))))
        {
            let pts = chart.series.iter().flat_map(|s| &s.points);
            let (mut x0, mut x1, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, 0.0f64);
            for &(x, y) in pts {
                x0 = x0.min(x);
                x1 = x1.max(x);
                y1 = y1.max(y);
            }
            if !x0.is_finite() || x1 <= x0 {
                (x0, x1) = (0.0, 1.0);
            }
            let y1 = if y1 > 0.0 { y1 * 1.05 } else { 1.0 };
            let pad = 0.02 * (x1 - x0);
            let mut ch = ChartBuilder::on(&cell)
                .caption(&chart.caption, text_style(16))
                .margin(12)
                .x_label_area_size(46)
                .y_label_area_size(64)
                .build_cartesian_2d(x0 - pad..x1 + pad, 0.0..y1)
                .map_err(|e| e.to_string())?;
            ch.configure_mesh()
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
                ch.draw_series(LineSeries::new(s.points.iter().copied(), c.stroke_width(2)))
                    .map_err(|e| e.to_string())?
                    .label(s.label.as_str())
                    .legend(move |(x, y)| {
                        PathElement::new([(x, y), (x + 24, y)], c.stroke_width(2))
                    });
            }
            ch.configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .background_style(WHITE.mix(0.9))
                .border_style(RGBColor(120, 120, 120))
                .label_font(text_style(13))
                .draw()
                .map_err(|e| e.to_string())?;
        }
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(canvas)
}
