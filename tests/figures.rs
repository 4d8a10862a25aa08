//! Figures without a screen: `siloflow render` draws a saved state as a PNG whose pixels are
//! the beans' colours at the beans' centres and the background elsewhere; a bad input is
//! refused naming the file and the fix; `siloflow figure` with an unknown number lists the
//! known ones. A tiny silo of 300 beans, run for a few hundredths of a second: about a second.

extern crate siloflow2d as siloflow;

use siloflow::app::figure::{draw, papers, parse_size, picture, render_state};
use siloflow::io::colours::stratum_colour;
use std::path::{Path, PathBuf};
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_siloflow"))
}

/// A small silo (0.2 m x 0.5 m) of 300 beans in strata, settled for 0.05 s, opened for 0.02 s.
const TINY: &str = r#"
name = "tiny"
[time]
dt_s = 5.2711e-6
duration_s = 0.02
[silo]
width_m = 0.2
height_m = 0.5
hopper_angle_deg = 45
outlet_width_m = 0.04
[particles]
density_kg_m3 = 1033
seed = 3
classes = [{ diameter_m = 0.006, count = 150 }, { diameter_m = 0.0075, count = 150 }]
[particles.fill]
method = "lattice"
settle_s = 0.05
[discharge]
mode = "varied"
[strata]
layer_height_m = 0.02
[materials.particle_particle]
damping = { restitution = 0.5 }
[materials.particle_wall]
damping = { restitution = 0.5 }
"#;

/// A folder of its own for each test, with the tiny scenario as `scenario.toml`.
fn dir(test: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("siloflow-figures-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    std::fs::write(d.join("scenario.toml"), TINY).unwrap();
    d
}

/// Runs the tiny scenario and saves its final state in `d`.
fn saved_state(d: &Path) -> PathBuf {
    let state = d.join("tiny.state.json");
    let out = bin()
        .args([
            "run",
            "scenario.toml",
            "--no-cache",
            "--threads",
            "1",
            "--out",
            "tiny.rrd",
        ])
        .args(["--save-state", "tiny.state.json"])
        .current_dir(d)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    state
}

/// The pixel under a point (m) of a panel.
fn pixel_at(c: &draw::Canvas, m: &draw::PanelMap, p: [f64; 2]) -> [u8; 3] {
    let (x, y) = m.to_px(p);
    c.pixel(x.floor() as u32, y.floor() as u32)
}

#[test]
fn a_saved_state_renders_its_beans_walls_and_background() {
    let d = dir("render");
    let state = saved_state(&d);
    // The scenario is found beside the state (`scenario.toml` naming "tiny").
    let (canvas, map, pic) = render_state(&state, None, (300, 640)).unwrap();
    assert_eq!(canvas.size, (300, 640));
    assert!(
        pic.by_stratum && pic.pos.len() > 200,
        "{} beans",
        pic.pos.len()
    );
    // One metre is as many pixels across as up (equal aspect), and the beans are a few
    // pixels wide at their true radii.
    let (w, h) = (
        (map.px.0.end - map.px.0.start) as f64 / (map.m.0.end - map.m.0.start),
        (map.px.1.end - map.px.1.start) as f64 / (map.m.1.end - map.m.1.start),
    );
    assert!((w - h).abs() / w < 0.01, "{w} px/m across, {h} px/m up");
    assert!(
        map.scale() * 0.003 > 1.5,
        "a 6 mm bean is {} px across",
        map.scale() * 0.006
    );
    // At every bean's centre, the bean's own colour (a stratum's: strata were set at t = 0).
    let strata = [stratum_colour(1), stratum_colour(2)].map(|c| [c[0], c[1], c[2]]);
    // (The walls are drawn over the beans: a bean against a wall is left out.)
    let near_wall = |p: &[f64; 2]| {
        let px = 3.0 / map.scale();
        pic.walls
            .iter()
            .any(|w| w.points.windows(2).any(|s| distance(*p, s[0], s[1]) < px))
    };
    let mut checked = 0;
    for (p, c) in pic.pos.iter().zip(&pic.colour) {
        assert!(strata.contains(c));
        if !near_wall(p) {
            assert_eq!(pixel_at(&canvas, &map, *p), *c, "bean at {p:?}");
            checked += 1;
        }
    }
    assert!(
        checked > pic.pos.len() * 3 / 4,
        "{checked} of {} beans",
        pic.pos.len()
    );
    // Above the beans, inside the silo, the background; y is up: the top is empty.
    let top = pic.pos.iter().map(|p| p[1]).fold(f64::MIN, f64::max);
    assert!(top < 0.4, "the beans reach {top} m");
    for y in [0.42, 0.45, 0.48] {
        assert_eq!(pixel_at(&canvas, &map, [0.1, y]), draw::BACKGROUND);
    }
    // The left wall (x = 0, from the hopper's top to 0.5 m) is drawn dark, within a pixel or
    // two of where it is (plotters rounds its lines to whole pixels).
    let (x, y) = map.to_px([0.0, 0.4]);
    let dark = (-2..=2).any(|dx| {
        let px = canvas.pixel((x.floor() as i64 + dx) as u32, y.floor() as u32);
        px.iter().all(|&v| v < 120)
    });
    assert!(dark, "no wall near ({x}, {y}) px");

    // Through the command line: the PNG has the size asked and the same pixels.
    let png = d.join("tiny.png");
    let out = bin()
        .args(["render", state.to_str().unwrap(), "--size", "300x640"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (size, rgb) = decode(&png);
    assert_eq!(size, (300, 640));
    assert_eq!(rgb, canvas.rgb, "the PNG holds the canvas exactly");
    assert!(std::fs::metadata(&png).unwrap().len() < 300_000);
}

/// The distance (m) from `p` to the segment `a`-`b`.
fn distance(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (ab, ap) = ([b[0] - a[0], b[1] - a[1]], [p[0] - a[0], p[1] - a[1]]);
    let s = ((ap[0] * ab[0] + ap[1] * ab[1]) / (ab[0] * ab[0] + ab[1] * ab[1])).clamp(0.0, 1.0);
    ((ap[0] - s * ab[0]).powi(2) + (ap[1] - s * ab[1]).powi(2)).sqrt()
}

/// A PNG's size and RGB pixels.
fn decode(path: &Path) -> ((u32, u32), Vec<u8>) {
    let mut dec = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    dec.set_transformations(png::Transformations::EXPAND);
    let mut r = dec.read_info().unwrap();
    let mut buf = vec![0; r.output_buffer_size().unwrap()];
    let info = r.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    buf.truncate(info.buffer_size());
    ((info.width, info.height), buf)
}

#[test]
fn bad_inputs_are_refused_naming_the_file_and_the_fix() {
    let d = dir("bad");
    let err = |p: &Path| picture::read_state(p).expect_err("refused");
    // A missing file.
    let missing = d.join("nothing.state.json");
    let e = err(&missing);
    assert!(
        e.contains("nothing.state.json") && e.contains("--save-state"),
        "{e}"
    );
    // A run summary.
    let summary = d.join("run.summary.json");
    std::fs::write(&summary, r#"{"scenario": "tiny", "discharge_series": []}"#).unwrap();
    let e = err(&summary);
    assert!(
        e.contains("run.summary.json") && e.contains("run summary") && e.contains("--save-state"),
        "{e}"
    );
    // A scenario file, not JSON at all.
    let e = err(&d.join("scenario.toml"));
    assert!(
        e.contains("scenario.toml") && e.contains("not a siloflow state"),
        "{e}"
    );
    // A state of another format.
    let old = d.join("old.state.json");
    std::fs::write(
        &old,
        r#"{"format": "siloflow-state-1", "scenario": "tiny"}"#,
    )
    .unwrap();
    let e = err(&old);
    assert!(
        e.contains("old.state.json")
            && e.contains("siloflow-state-1")
            && e.contains("save it again"),
        "{e}"
    );
    // The command line exits 2 with the message.
    let out = bin()
        .args(["render", missing.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("nothing.state.json") && stderr.contains("--save-state"),
        "{stderr}"
    );
    // Sizes.
    assert_eq!(parse_size("640x480"), Ok((640, 480)));
    for bad in ["640", "640x", "x480", "50x50", "axb"] {
        assert!(parse_size(bad).is_err(), "{bad}");
    }
}

#[test]
fn an_unknown_figure_lists_the_known_ones() {
    let out = bin().args(["figure", "12"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("no figure \"12\""), "{stderr}");
    for n in ["3:", "4:", "5:", "6:", "7:", "8:", "9:", "10:", "11:"] {
        assert!(stderr.contains(n), "{n} missing from: {stderr}");
    }
}

#[test]
fn quick_figures_take_a_third_of_the_beans_and_the_papers_times_over_40() {
    let beans = |quick| -> usize {
        let r = papers::run_of("fill_q32_a45", quick).unwrap();
        r.scn
            .fill
            .iter()
            .flat_map(|f| &f.classes)
            .map(|c| c.count)
            .sum()
    };
    assert_eq!((beans(false), beans(true)), (7500, 2500));
    let quick = papers::run_of("fill_q32_a45", true).unwrap();
    assert_eq!(quick.key, "fill_q32_a45-quick");
    assert_eq!(quick.scn.strata_fill_period_s, Some(5.0 / 40.0));
    // Fig. 7 at the paper's 10, 19 and 22 s, or those / 40; every panel names the paper's time.
    let times = |quick| -> Vec<f64> {
        let f = papers::panel_figure(7, quick).unwrap();
        f.panels.iter().map(|p| p.t).collect()
    };
    assert_eq!(times(false), [10.0, 19.0, 22.0]);
    assert_eq!(times(true), [0.25, 0.475, 0.55]);
    let f = papers::panel_figure(7, true).unwrap();
    assert!(f.title.contains("quick"), "{}", f.title);
    assert_eq!(
        papers::panel_caption(&f.panels[1], 0.475),
        "(b) t = 0.475 s (paper: 19 s)"
    );
}
