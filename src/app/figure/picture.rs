//! What one silo panel shows: the beans (centre, true radius, colour) and the walls at one
//! instant, read from a saved state (`siloflow run --save-state`) and the scenario it names.
//!
//! A state holds the beans and which walls are active (the gate opens), not the walls' shapes:
//! those come from the scenario, found by [`scenario_for`].

use crate::config::Scenario;
use crate::io::colours::bean_colour;
use crate::scene::{SavedState, STATE_FORMAT};
use std::path::{Path, PathBuf};

/// The fix named by every error about a file that is not a state.
const MAKE_ONE: &str =
    "make one with `siloflow run SCENARIO.toml --duration S --save-state FILE.state.json`";

/// One wall as drawn: its outline (m) and whether it takes part in contacts (a closed gate
/// does, an open one does not and is not drawn).
#[derive(Clone, Debug)]
pub struct WallLine {
    /// Wall name ("gate" is drawn in red).
    pub name: String,
    /// Outline points (m).
    pub points: Vec<[f64; 2]>,
    /// Whether the wall is active.
    pub active: bool,
}

/// A silo at one instant, in the simulation's coordinates (m, y up).
#[derive(Clone, Debug, Default)]
pub struct Picture {
    /// Simulated time (s); negative while a lattice fill settles.
    pub t: f64,
    /// Bean centres (m).
    pub pos: Vec<[f64; 2]>,
    /// Bean radii (m).
    pub radius: Vec<f64>,
    /// Bean colours (RGB): the stratum's where the bean has one, else its size class's.
    pub colour: Vec<[u8; 3]>,
    /// Whether any bean is coloured by stratum (else all are by size class).
    pub by_stratum: bool,
    /// The walls.
    pub walls: Vec<WallLine>,
}

impl Picture {
    /// The picture of a saved state, with the walls of its scenario.
    pub fn of_state(state: &SavedState, scn: &Scenario) -> Result<Picture, String> {
        let world = scn.build_world();
        let active = &state.world.walls_active;
        if active.len() != world.walls.len() {
            return Err(format!(
                "the state has {} walls and the scenario \"{}\" {}: it was saved from another \
                 scene; name its scenario with --scenario FILE.toml",
                active.len(),
                scn.name,
                world.walls.len()
            ));
        }
        let walls = world
            .walls
            .list
            .iter()
            .zip(active)
            .map(|(w, &a)| WallLine {
                name: w.name.clone(),
                points: w.outline().iter().map(|v| [v.x, v.y]).collect(),
                active: a,
            })
            .collect();
        let p = &state.world.particles;
        let colour = p
            .class
            .iter()
            .zip(&p.stratum)
            .map(|(&c, &s)| {
                let [r, g, b, _] = bean_colour(c, s);
                [r, g, b]
            })
            .collect();
        Ok(Picture {
            t: state.world.time,
            pos: p.pos.iter().map(|v| [v.x, v.y]).collect(),
            radius: p.radius.clone(),
            colour,
            by_stratum: p.stratum.iter().any(|&s| s != 0),
            walls,
        })
    }

    /// The box (m) of the walls and the beans near them: ([x0, y0], [x1, y1]). A bean far
    /// outside the walls (one falling away under the outlet) does not stretch it by more than
    /// 0.1 m.
    pub fn bounds(&self) -> ([f64; 2], [f64; 2]) {
        let mut lo = [f64::INFINITY; 2];
        let mut hi = [f64::NEG_INFINITY; 2];
        for p in self.walls.iter().flat_map(|w| &w.points) {
            for k in 0..2 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        let (wlo, whi) = (lo, hi);
        for (p, r) in self.pos.iter().zip(&self.radius) {
            for k in 0..2 {
                let (a, b) = if wlo[k].is_finite() {
                    (wlo[k] - 0.1, whi[k] + 0.1)
                } else {
                    (f64::NEG_INFINITY, f64::INFINITY)
                };
                lo[k] = lo[k].min((p[k] - r).max(a));
                hi[k] = hi[k].max((p[k] + r).min(b));
            }
        }
        if !lo[0].is_finite() {
            return ([-0.5, -0.5], [0.5, 0.5]);
        }
        (lo, hi)
    }
}

/// Reads a saved state, with an error that names the file and the fix: a missing file, a file
/// that is not JSON or not a state (a summary, a scenario), or a state of another format.
pub fn read_state(path: &Path) -> Result<SavedState, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read the state {}: {e}; {MAKE_ONE}", path.display()))?;
    let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| {
        format!(
            "{} is not a siloflow state (not JSON: {e}); {MAKE_ONE}",
            path.display()
        )
    })?;
    match v.get("format").and_then(|f| f.as_str()) {
        Some(STATE_FORMAT) => {}
        Some(other) => {
            return Err(format!(
                "{} is a state of format \"{other}\", and this siloflow reads \"{STATE_FORMAT}\": \
                 save it again with this version (`siloflow run SCENARIO.toml --save-state FILE`)",
                path.display()
            ))
        }
        None => {
            let what = if v.get("discharge_series").is_some() {
                " (it is a run summary)"
            } else {
                ""
            };
            return Err(format!(
                "{} is not a siloflow state{what}: it has no \"format\": \"{STATE_FORMAT}\"; {MAKE_ONE}",
                path.display()
            ));
        }
    }
    serde_json::from_value(v).map_err(|e| {
        format!(
            "{} is not a 2-D siloflow state ({e}): `render` draws 2-D states; {MAKE_ONE}",
            path.display()
        )
    })
}

/// The scenario whose walls a state is drawn with: `given` if any; else, for the scenario
/// name the state holds, `scenario.toml` beside the state (a sweep point, a figure's run),
/// `scenarios/NAME.toml` under the working directory or above the state's folder, or the
/// embedded scenario of that name (the default scene, the paper's studies).
pub fn scenario_for(
    state: &SavedState,
    state_path: &Path,
    given: Option<&Path>,
) -> Result<Scenario, String> {
    let load = |p: &Path| Scenario::from_path(p).map_err(|e| format!("{}: {e}", p.display()));
    if let Some(p) = given {
        return load(p);
    }
    let name = &state.scenario;
    let dir = state_path.parent().unwrap_or(Path::new(""));
    let beside = dir.join("scenario.toml");
    if beside.is_file() {
        if let Ok(s) = load(&beside) {
            if &s.name == name {
                return Ok(s);
            }
        }
    }
    let mut tried: Vec<PathBuf> = vec![beside];
    let file = format!("scenarios/{name}.toml");
    for base in std::iter::once(Path::new("")).chain(dir.ancestors()) {
        let p = base.join(&file);
        if p.is_file() {
            return load(&p);
        }
        tried.push(p);
    }
    if let Some(src) = super::papers::embedded_scenario(name) {
        return Scenario::from_str(src, name).map_err(|e| format!("{name} (embedded): {e}"));
    }
    Err(format!(
        "the state {} names the scenario \"{name}\", found in none of {}: give it with \
         --scenario FILE.toml",
        state_path.display(),
        tried
            .iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    ))
}
