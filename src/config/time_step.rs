//! `dt_s = "auto"`, resolved once the scenario is read: the largest step that gives each
//! contact `auto_steps_per_contact` steps and stays within `auto_stability_fraction` of the
//! integrator's stable step (from [`super::check`]). `auto_accuracy` names the target that sets
//! the steps per contact: `"fine"` (50, the default) or `"spread"`
//! ([`SPREAD_STEPS_PER_CONTACT`]).

use super::check::check;
use crate::math::Real;

/// Steps per shortest contact time of the largest dt whose errors on a silo's discharge and
/// hopper pressures stay inside the seed-to-seed spread of the flow, for velocity Verlet: the
/// value `siloflow bench work-precision` measures (`work-precision.md`, "The largest dt inside
/// the seed-to-seed spread": the coarsest step of its ladder, t_c/5), used by
/// `auto_accuracy = "spread"`. The stability cap (`auto_stability_fraction`, half the stable
/// step, about t_c/5.6 on Table 1's contacts) binds before it.
pub const SPREAD_STEPS_PER_CONTACT: Real = 5.0;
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
