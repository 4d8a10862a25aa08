//! Figures without a screen (2-D crate only): `siloflow render STATE.json` draws a saved
//! state as a PNG, and `siloflow figure N` makes the paper's figure N from the studies' runs,
//! simulating what is not kept yet.
//!
//! - [`picture`]: a saved state and its scenario's walls, as what a panel shows;
//! - [`draw`]: silo panels (beans at their true radii, walls, axes in metres, y up, equal
//!   aspect) into an RGB canvas; [`plot`]: line charts; [`png_out`]: the canvas as PNG;
//! - [`papers`]: what each of the paper's figures shows; [`runs`]: the runs behind them, kept
//!   as saved states for reuse; [`pressure`]: the pressure figures' data.
//!
//! Drawing uses plotters' bitmap backend with text from a font embedded in the binary, so it
//! needs no display and no system font.

pub mod draw;
pub mod papers;
pub mod picture;
pub mod plot;
pub mod png_out;
pub mod pressure;
pub mod runs;

use picture::{read_state, scenario_for, Picture};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// `siloflow render`: draw a saved state as a PNG.
#[derive(clap::Args, Debug)]
pub struct RenderArgs {
    /// A saved state (`siloflow run SCENARIO.toml --save-state FILE`).
    pub state: PathBuf,
    /// PNG to write (default: the state's path with `.png` for `.state.json`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Image size in pixels, WIDTHxHEIGHT.
    #[arg(long, default_value = "440x1000", value_parser = parse_size)]
    pub size: (u32, u32),
    /// Scenario whose walls to draw (default: the one the state names, from `scenario.toml`
    /// beside the state, `scenarios/NAME.toml`, or the embedded studies).
    #[arg(long)]
    pub scenario: Option<PathBuf>,
}

/// `siloflow figure`: one of the paper's figures as a PNG.
#[derive(clap::Args, Debug)]
pub struct FigureArgs {
    /// The paper's figure number (3 to 11).
    pub n: String,
    /// Folder for the PNG (`figN.png`, or `figN_quick.png` with --quick).
    #[arg(long, default_value = "docs/figures")]
    pub out: PathBuf,
    /// Short runs: 2,500 beans and the paper's times / 40 (titles say so).
    #[arg(long)]
    pub quick: bool,
    /// Threads for the simulations (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
}

/// Parses `WIDTHxHEIGHT` (pixels, each 100 to 8000).
pub fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let bad = || format!("size \"{s}\" is not WIDTHxHEIGHT in pixels, e.g. 440x1000");
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(bad)?;
    let (w, h): (u32, u32) = (
        w.trim().parse().map_err(|_| bad())?,
        h.trim().parse().map_err(|_| bad())?,
    );
    if !(100..=8000).contains(&w) || !(100..=8000).contains(&h) {
        return Err(format!(
            "size {w}x{h}: each side must be 100 to 8000 pixels"
        ));
    }
    Ok((w, h))
}

/// A saved state drawn on a canvas of `size`: the canvas, where the panel's metres landed,
/// and the picture drawn.
pub fn render_state(
    state: &Path,
    scenario: Option<&Path>,
    size: (u32, u32),
) -> Result<(draw::Canvas, draw::PanelMap, Picture), String> {
    let s = read_state(state)?;
    let scn = scenario_for(&s, state, scenario)?;
    let pic = Picture::of_state(&s, &scn)?;
    let title = format!(
        "{}: t = {:.3} s{}",
        s.scenario,
        pic.t,
        if pic.t < 0.0 { " (settling)" } else { "" }
    );
    let caption = format!(
        "{} beans, coloured by {}",
        pic.pos.len(),
        if pic.by_stratum {
            "stratum"
        } else {
            "size class"
        }
    );
    let (canvas, mut maps) = draw::panels(size, &title, (1, 1), &[(caption, &pic)])?;
    Ok((canvas, maps.remove(0), pic))
}

/// The default PNG of a state: `X.state.json` -> `X.png`.
fn png_beside(state: &Path) -> PathBuf {
    let name = state
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let stem = name
        .strip_suffix(".state.json")
        .or_else(|| name.strip_suffix(".json"))
        .unwrap_or(&name);
    state.with_file_name(format!("{stem}.png"))
}

/// `siloflow render`; returns the exit code (2 for a bad input).
pub fn render(args: RenderArgs) -> i32 {
    let t0 = Instant::now();
    let out = args.out.clone().unwrap_or_else(|| png_beside(&args.state));
    let done = render_state(&args.state, args.scenario.as_deref(), args.size)
        .and_then(|(c, _, _)| png_out::write(&c, &out));
    match done {
        Ok(bytes) => {
            eprintln!(
                "wrote {} ({} KB) in {:.2} s",
                out.display(),
                bytes.div_ceil(1024),
                t0.elapsed().as_secs_f64()
            );
            0
        }
        Err(e) => {
            eprintln!("error: {e}");
            2
        }
    }
}

/// The list of figures `figure` makes, one a line.
pub fn known_list() -> String {
    papers::KNOWN
        .iter()
        .map(|(n, what)| format!("  {n:>2}: {what}"))
        .collect::<Vec<_>>()
        .join("\n")
}

/// `siloflow figure N`; returns the exit code (2 for an unknown figure).
pub fn figure(args: FigureArgs) -> i32 {
    let n: Option<u32> = args.n.trim_start_matches("fig").parse().ok();
    let Some(n) = n.filter(|n| papers::KNOWN.iter().any(|(k, _)| k == n)) else {
        eprintln!(
            "error: no figure \"{}\": the figures siloflow makes are\n{}",
            args.n,
            known_list()
        );
        return 2;
    };
    let threads = args
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let name = format!("fig{n}{}.png", if args.quick { "_quick" } else { "" });
    let out = args.out.join(name);
    match make(n, args.quick, threads, &out) {
        Ok((bytes, sim_s, render_s)) => {
            eprintln!(
                "wrote {} ({} KB): {render_s:.2} s to render{}",
                out.display(),
                bytes.div_ceil(1024),
                if sim_s > 0.0 {
                    format!(", {sim_s:.0} s simulating")
                } else {
                    ", from kept runs (recordings/cache/figures/)".to_string()
                }
            );
            0
        }
        Err(e) => {
            eprintln!("error: figure {n}: {e}");
            1
        }
    }
}

/// Makes figure `n` into `out`: (PNG bytes, seconds simulating, seconds rendering).
fn make(n: u32, quick: bool, threads: usize, out: &Path) -> Result<(usize, f64, f64), String> {
    if let Some(fig) = papers::panel_figure(n, quick) {
        let mut runs: Vec<runs::Run> = Vec::new();
        for p in &fig.panels {
            if !runs.iter().any(|r| r.scn.name == p.scenario) {
                runs.push(papers::run_of(p.scenario, quick)?);
            }
        }
        let run_of = |s: &str| runs.iter().find(|r| r.scn.name == s).expect("made above");
        let jobs: Vec<(&runs::Run, Vec<f64>)> = runs
            .iter()
            .map(|r| {
                let ts = fig
                    .panels
                    .iter()
                    .filter(|p| p.scenario == r.scn.name)
                    .map(|p| p.t);
                (r, ts.collect())
            })
            .collect();
        let sim_s = runs::ensure(&jobs, threads)?;
        let t0 = Instant::now();
        let mut pics = Vec::new();
        for p in &fig.panels {
            let run = run_of(p.scenario);
            let path = run.state_path(p.t);
            let pic = Picture::of_state(&read_state(&path)?, &run.scn)?;
            pics.push((papers::panel_caption(p, pic.t), pic));
        }
        let items: Vec<(String, &Picture)> = pics.iter().map(|(c, p)| (c.clone(), p)).collect();
        let (canvas, _) = draw::panels(fig.size, &fig.title, fig.grid, &items)?;
        let bytes = png_out::write(&canvas, out)?;
        return Ok((bytes, sim_s, t0.elapsed().as_secs_f64()));
    }
    let fig = match n {
        4 | 9 | 10 => pressure::series_figure(n, quick, threads)?,
        5 => pressure::fill_profile_figure(quick, threads)?,
        _ => pressure::profile_figure(quick, threads)?,
    };
    let t0 = Instant::now();
    let canvas = plot::charts(fig.size, &fig.title, &fig.charts)?;
    let bytes = png_out::write(&canvas, out)?;
    Ok((bytes, fig.sim_s, t0.elapsed().as_secs_f64()))
}
