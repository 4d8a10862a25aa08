//! Drawing silo panels into an RGB buffer: a grid of panels under a figure title, each with
//! its own title, the beans as filled disks at their true radii, the walls as lines, and axes
//! in metres, y up at equal aspect. No screen and no system font: plotters' bitmap backend
//! draws the axes, walls and text (with the font embedded in the binary), and the beans are
//! painted straight into the buffer, so a bean of radius r covers exactly the pixels whose
//! centres lie within r of its centre (plotters would round every disk to whole pixels).

use super::picture::Picture;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::ops::Range;

/// The embedded font (DejaVu Sans cut to Latin-1 and Greek, 35 KB; see LICENSE-DejaVuSans.txt
/// beside it).
const FONT: &[u8] = include_bytes!("DejaVuSans-subset.ttf");

/// Background of every figure.
pub const BACKGROUND: [u8; 3] = [255, 255, 255];
/// Walls, and the gate while it is closed.
const WALL: RGBColor = RGBColor(40, 40, 40);
const GATE: RGBColor = RGBColor(200, 40, 40);

/// Registers the embedded font as plotters' "sans-serif", once per process.
pub fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        if plotters::style::register_font("sans-serif", FontStyle::Normal, FONT).is_err() {
            panic!("the embedded font DejaVuSans-subset.ttf does not load");
        }
    });
}

/// A panel's title height, the figure title's, and the axes' label areas (px).
const PANEL_TITLE_PX: u32 = 30;
const FIGURE_TITLE_PX: u32 = 44;
const X_LABELS_PX: u32 = 42;
const Y_LABELS_PX: u32 = 58;
const MARGIN_PX: u32 = 8;

/// An RGB image being drawn.
pub struct Canvas {
    /// Width and height (px).
    pub size: (u32, u32),
    /// Pixels, row by row from the top, 3 bytes each.
    pub rgb: Vec<u8>,
}

impl Canvas {
    /// A white canvas.
    pub fn new(size: (u32, u32)) -> Canvas {
        let n = size.0 as usize * size.1 as usize;
        Canvas {
            size,
            rgb: BACKGROUND.repeat(n),
        }
    }

    /// The pixel at column `x`, row `y` (from the top).
    pub fn pixel(&self, x: u32, y: u32) -> [u8; 3] {
        let i = 3 * (y as usize * self.size.0 as usize + x as usize);
        [self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]]
    }

    /// The canvas as plotters' drawing area.
    fn area(&mut self) -> DrawingArea<BitMapBackend<'_>, Shift> {
        BitMapBackend::with_buffer(&mut self.rgb, self.size).into_drawing_area()
    }
}

/// Where a panel's data (m) lands in pixels: the plotting rectangle and the metres it spans,
/// stretched so one metre is as many pixels across as up.
#[derive(Clone, Debug)]
pub struct PanelMap {
    /// Plotting rectangle (px): columns and rows.
    pub px: (Range<i32>, Range<i32>),
    /// The metres it spans: x and y.
    pub m: (Range<f64>, Range<f64>),
}

impl PanelMap {
    /// Pixels per metre.
    pub fn scale(&self) -> f64 {
        (self.px.0.end - self.px.0.start) as f64 / (self.m.0.end - self.m.0.start)
    }

    /// The pixel position (column, row; fractional) of a point (m).
    pub fn to_px(&self, p: [f64; 2]) -> (f64, f64) {
        let s = self.scale();
        (
            self.px.0.start as f64 + (p[0] - self.m.0.start) * s,
            self.px.1.end as f64 - (p[1] - self.m.1.start) * s,
        )
    }
}

/// A grid of silo panels: `rows` x `cols`, filled row by row, all at the same scale over the
/// union of their boxes, under `title`.
pub fn panels(
    size: (u32, u32),
    title: &str,
    grid: (usize, usize),
    items: &[(String, &Picture)],
) -> Result<(Canvas, Vec<PanelMap>), String> {
    register_font();
    let mut canvas = Canvas::new(size);
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for (_, pic) in items {
        let (a, b) = pic.bounds();
        for k in 0..2 {
            lo[k] = lo[k].min(a[k] - 0.01);
            hi[k] = hi[k].max(b[k] + 0.01);
        }
    }
    // Pass 1: the plotting rectangles (building a chart draws nothing), then one scale that
    // fits the box in every panel.
    let rects: Vec<(Range<i32>, Range<i32>)> = {
        let root = canvas.area();
        let cells = panel_cells(&root, grid, items.len());
        cells
            .iter()
            .map(|(_, c)| {
                chart(c, 0.0..1.0, 0.0..1.0).map(|ch| ch.plotting_area().get_pixel_range())
            })
            .collect::<Result<_, _>>()?
    };
    let scale = rects
        .iter()
        .map(|(x, y)| {
            ((x.end - x.start) as f64 / (hi[0] - lo[0]))
                .min((y.end - y.start) as f64 / (hi[1] - lo[1]))
        })
        .fold(f64::INFINITY, f64::min);
    let maps: Vec<PanelMap> = rects
        .into_iter()
        .map(|(x, y)| {
            let (w, h) = (
                (x.end - x.start) as f64 / scale,
                (y.end - y.start) as f64 / scale,
            );
            let (cx, cy) = ((lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0);
            PanelMap {
                px: (x, y),
                m: (cx - w / 2.0..cx + w / 2.0, cy - h / 2.0..cy + h / 2.0),
            }
        })
        .collect();
    // Pass 2: the beans, painted into the buffer.
    for ((_, pic), map) in items.iter().zip(&maps) {
        paint_beans(&mut canvas, pic, map);
    }
    // Pass 3: axes, walls and titles over them.
    {
        let root = canvas.area();
        let (head, _) = root.split_vertically(FIGURE_TITLE_PX);
        head.draw_text(title, &text_style(22), (MARGIN_PX as i32 + 4, 12))
            .map_err(|e| e.to_string())?;
        let cells = panel_cells(&root, grid, items.len());
        for (((caption, pic), map), (top, cell)) in items.iter().zip(&maps).zip(&cells) {
            top.draw_text(caption, &text_style(16), (Y_LABELS_PX as i32, 8))
                .map_err(|e| e.to_string())?;
            let mut ch = chart(cell, map.m.0.clone(), map.m.1.clone())?;
            ch.configure_mesh()
                .disable_mesh()
                .x_desc("x (m)")
                .y_desc("y (m)")
                .x_labels(5)
                .y_labels(8)
                .label_style(text_style(13))
                .axis_desc_style(text_style(14))
                .draw()
                .map_err(|e| e.to_string())?;
            for w in pic.walls.iter().filter(|w| w.active || w.name != "gate") {
                let colour = if w.name == "gate" { GATE } else { WALL };
                let pts = w.points.iter().map(|p| (p[0], p[1]));
                ch.draw_series(LineSeries::new(pts, colour.stroke_width(2)))
                    .map_err(|e| e.to_string())?;
            }
        }
        root.present().map_err(|e| e.to_string())?;
    }
    Ok((canvas, maps))
}

/// The text style of the embedded font at `px` pixels.
pub fn text_style(px: u32) -> TextStyle<'static> {
    ("sans-serif", px).into_font().color(&BLACK)
}

/// The panel cells under the figure title: each one's title strip and chart area.
fn panel_cells<'a>(
    root: &DrawingArea<BitMapBackend<'a>, Shift>,
    grid: (usize, usize),
    n: usize,
) -> Vec<Cell<'a>> {
    let (_, body) = root.split_vertically(FIGURE_TITLE_PX);
    body.split_evenly(grid)
        .into_iter()
        .take(n)
        .map(|c| c.split_vertically(PANEL_TITLE_PX))
        .collect()
}

/// A panel's title strip and chart area.
type Cell<'a> = (
    DrawingArea<BitMapBackend<'a>, Shift>,
    DrawingArea<BitMapBackend<'a>, Shift>,
);

type Chart<'a, 'b> = ChartContext<
    'a,
    BitMapBackend<'b>,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

/// The chart of one panel cell: the same label areas in every pass, so its plotting
/// rectangle is known before anything is drawn.
fn chart<'a, 'b>(
    cell: &'a DrawingArea<BitMapBackend<'b>, Shift>,
    x: Range<f64>,
    y: Range<f64>,
) -> Result<Chart<'a, 'b>, String> {
    ChartBuilder::on(cell)
        .margin(MARGIN_PX)
        // Room above the plot for the top tick label, clear of the panel title.
        .margin_top(2 * MARGIN_PX)
        .x_label_area_size(X_LABELS_PX)
        .y_label_area_size(Y_LABELS_PX)
        .build_cartesian_2d(x, y)
        .map_err(|e| e.to_string())
}

/// Paints each bean as a disk: every pixel whose centre lies within the bean's radius of its
/// centre takes its colour (hard edges keep the palette small: see `png_out`).
fn paint_beans(canvas: &mut Canvas, pic: &Picture, map: &PanelMap) {
    let s = map.scale();
    let (w, h) = (canvas.size.0 as i64, canvas.size.1 as i64);
    let (x0, x1) = (map.px.0.start as i64, map.px.0.end as i64);
    let (y0, y1) = (map.px.1.start as i64, map.px.1.end as i64);
    for ((p, r), c) in pic.pos.iter().zip(&pic.radius).zip(&pic.colour) {
        let (cx, cy) = map.to_px(*p);
        // At least the centre pixel, however small the scale.
        let rp = (r * s).max(0.71);
        let (ia, ib) = ((cx - rp).floor() as i64, (cx + rp).ceil() as i64);
        let (ja, jb) = ((cy - rp).floor() as i64, (cy + rp).ceil() as i64);
        for j in ja.max(y0).max(0)..=jb.min(y1 - 1).min(h - 1) {
            for i in ia.max(x0).max(0)..=ib.min(x1 - 1).min(w - 1) {
                let (dx, dy) = (i as f64 + 0.5 - cx, j as f64 + 0.5 - cy);
                if dx * dx + dy * dy <= rp * rp {
                    let k = 3 * (j * w + i) as usize;
                    canvas.rgb[k..k + 3].copy_from_slice(c);
                }
            }
        }
    }
}
