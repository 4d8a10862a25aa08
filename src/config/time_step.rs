//! `dt_s = "auto"`, resolved once the scenario is read: the largest step that gives each
//! contact `auto_steps_per_contact` steps and stays within `auto_stability_fraction` of the
//! integrator's stable step (from [`super::check`]).

use super::check::check;
use super::fields::Ctx;
use super::{Scenario, ScenarioError};

/// Sets `scn.dt` where the file asked for `dt_s = "auto"`; `src` is the file's text (for the
/// line of an error).
pub fn resolve(scn: &mut Scenario, src: &str) -> Result<(), ScenarioError> {
    let Some((steps, fraction)) = scn.dt_auto else {
        return Ok(());
    };
    let rep = check(scn);
    let Some(stable) = rep.stable_dt else {
        return Err(Ctx { src }.err(
            "time.dt_s",
            format!(
                "\"auto\" needs a scheme that is stable at some dt; {} is not on these contacts",
                scn.integrator.name()
            ),
        ));
    };
    scn.dt = (rep.min_contact_time / steps).min(fraction * stable);
    Ok(())
}
