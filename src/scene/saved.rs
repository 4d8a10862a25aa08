//! Saved states of a scene (`--save-state`, `--resume`, state fills) and the settled-fill cache.

use crate::config::{Fill, FillMethod, Scenario};
use crate::engine::{World, WorldState};
use crate::measure::pressure::WallPressure;
use crate::scene::placement::{worst_overlap, STATE_TOLERANCE};
use crate::scene::process::RunLog;
use std::path::Path;

use super::setup;

/// Version tag of saved states.
pub const STATE_FORMAT: &str = "siloflow-state-2";

/// A saved run: world, process states, counters and pressure averages. JSON keeps every f64
/// exactly (shortest round-trip digits), so a resumed run continues bitwise.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct SavedState {
    /// [`STATE_FORMAT`].
    pub format: String,
    /// Scenario it came from.
    pub scenario: String,
    /// The world.
    pub world: WorldState,
    /// Counters.
    pub log: RunLog,
    /// Per process, its own state.
    pub processes: Vec<serde_json::Value>,
    /// Pressure accumulators.
    pub pressure: Option<WallPressure>,
}

impl SavedState {
    /// Writes the state as JSON.
    pub fn write(&self, path: &Path) -> Result<(), String> {
        let f = std::fs::File::create(path)
            .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        serde_json::to_writer(std::io::BufWriter::new(f), self)
            .map_err(|e| format!("cannot write {}: {e}", path.display()))
    }

    /// Reads a state written by [`SavedState::write`].
    pub fn read(path: &Path) -> Result<SavedState, String> {
        let f = std::fs::File::open(path)
            .map_err(|e| format!("cannot read the state {}: {e}", path.display()))?;
        serde_json::from_reader(std::io::BufReader::new(f))
            .map_err(|e| format!("{} is not a siloflow state: {e}", path.display()))
    }
}

/// Refuses a loaded state with a bean overlapping a wall or another bean beyond
/// [`STATE_TOLERANCE`] of its radius: it was not saved from a run of these walls (see
/// [`crate::scene::placement`]).
pub(crate) fn check_state_placement(w: &World) -> Result<(), String> {
    let p = &w.particles;
    let Some(o) = worst_overlap(&p.pos, &p.radius, &w.walls, STATE_TOLERANCE) else {
        return Ok(());
    };
    let name = |j: usize| format!("particle {}", p.id[j]);
    let x = p.pos[o.bean];
    Err(format!(
        "the state's {} at {} m {}: a state holds the overlaps of its contacts under load (well below that), so this one was not saved from a run of this scenario's walls and beans: save it again from this scenario (`siloflow run --save-state`)",
        name(o.bean),
        crate::math::show(&x, 4),
        o.describe(&w.walls, STATE_TOLERANCE, name)
    ))
}

/// Where the settled fill of a scenario is cached in `dir`.
pub fn fill_cache_path(dir: &Path, scn: &Scenario) -> std::path::PathBuf {
    dir.join(format!("{}-{}.state.json", scn.name, fill_cache_key(scn)))
}

/// A key for the settled fill of a scenario: everything that shapes the fill, hashed (FNV-1a).
pub fn fill_cache_key(scn: &Scenario) -> String {
    let mut text = format!(
        "{:?}|{:?}|{:?}|{:?}|{:?}|{}|{:?}|{}|{:?}|{}|{:?}|{:?}",
        scn.silo,
        scn.fill,
        scn.pp,
        scn.pw,
        scn.mass_model,
        scn.density,
        scn.gravity,
        scn.dt,
        scn.integrator,
        scn.skin,
        scn.walls.iter().map(|w| &w.shape).collect::<Vec<_>>(),
        scn.pressure.is_some()
    );
    // (Only where a mesh replaces silo walls, so that other keys stay as they were.)
    if !scn.replaced_walls.is_empty() {
        text.push_str(&format!("|replaced {:?}", scn.replaced_walls));
    }
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    // The state format is in the key: a new format (or engine) settles afresh. So is the
    // settling's own revision, "settle-2": fills cached under an older revision (which could
    // leave the settling's processes active for one job after t = 0) are not reused.
    for b in STATE_FORMAT.bytes().chain("|settle-2".bytes()) {
        h ^= b as u64;
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    format!("{}-{h:016x}", env!("CARGO_PKG_VERSION"))
}

/// The checks of a run's start that need more than the scenario file: a state fill's file is
/// read and its beans' placement checked ([`crate::scene::placement`]); the beans the file places
/// were checked when it was read.
pub fn check_start(scn: &Scenario) -> Result<(), String> {
    if let Some(Fill {
        method: FillMethod::State { path },
        ..
    }) = &scn.fill
    {
        setup(scn).start_from_state(SavedState::read(path)?, scn)?;
    }
    Ok(())
}
