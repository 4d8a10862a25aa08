//! Loading a scenario: the file read and validated ([`crate::config::read`]), its automatic time
//! step resolved ([`crate::config::time_step`]), and its start checked with the scene's own
//! builders: the lattice fill must fit the silo, and no placed bean may overlap a wall or
//! another bean ([`crate::scene::placement`]).

use crate::config::fields::Ctx;
use crate::config::{read, time_step, FillMethod, Scenario, ScenarioError};
use crate::scene::fill::lattice_fill;
use crate::scene::placement::check_placed;
use std::path::Path;

impl Scenario {
    /// Reads a scenario file; a state fill's `state_file` and a mesh's `stl` are relative to
    /// the file's folder.
    pub fn from_path(path: &Path) -> Result<Scenario, ScenarioError> {
        let src = std::fs::read_to_string(path).map_err(|e| ScenarioError {
            key: path.display().to_string(),
            line: None,
            message: format!("cannot read the file: {e}"),
        })?;
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let mut scn = Scenario::from_str_in(&src, &stem, path.parent().unwrap_or(Path::new("")))?;
        if let Some(FillMethod::State { path: state }) = scn.fill.as_mut().map(|f| &mut f.method) {
            if state.is_relative() {
                *state = path.parent().unwrap_or(Path::new("")).join(&*state);
            }
        }
        Ok(scn)
    }

    /// Reads scenario text; `default_name` is used when it has no `name`; relative files (a
    /// mesh's `stl`) are read from the working folder.
    #[allow(clippy::should_implement_trait)]
    pub fn from_str(src: &str, default_name: &str) -> Result<Scenario, ScenarioError> {
        Scenario::from_str_in(src, default_name, Path::new(""))
    }

    /// [`Scenario::from_str`] with relative files read from the folder `base`.
    pub fn from_str_in(
        src: &str,
        default_name: &str,
        base: &Path,
    ) -> Result<Scenario, ScenarioError> {
        let mut scn = read::read_str(src, default_name, base)?;
        time_step::resolve(&mut scn, src)?;
        let cx = Ctx { src };
        if let (Some(fill), Some(silo)) = (&scn.fill, &scn.silo) {
            if matches!(fill.method, FillMethod::Lattice { .. }) {
                if let Err(m) = lattice_fill(silo, &fill.classes, fill.seed) {
                    return Err(cx.err(
                        "particles.classes",
                        format!("{m}: fewer particles, or a taller silo"),
                    ));
                }
            }
        }
        check_placed(&cx, &scn)?;
        Ok(scn)
    }
}
