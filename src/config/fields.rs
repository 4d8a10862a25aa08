//! Field readers: each checks one value of the file and, when it is wrong, names its key and
//! line with what to do.

use super::errors::{line_of, ScenarioError};
use super::materials::{self, ContactDefaults};
use super::schema::{DampingSec, MaterialSec, Numbers};
use crate::contact::{ContactLaw, Damping};
use crate::math::{ang_from_slice, vector_from_slice, AngVector, Real, Vector, ANG_DIM, DIM};

/// The text being read, for the lines of its keys.
pub(crate) struct Ctx<'a> {
    /// The scenario file's text.
    pub(crate) src: &'a str,
}

impl Ctx<'_> {
    /// An error at the dotted `key`.
    pub(crate) fn err(&self, key: &str, msg: impl Into<String>) -> ScenarioError {
        let path: Vec<&str> = key.split('.').collect();
        ScenarioError {
            key: key.to_string(),
            line: line_of(self.src, &path),
            message: msg.into(),
        }
    }

    /// A positive, finite number.
    pub(crate) fn positive(&self, key: &str, v: Real) -> Result<Real, ScenarioError> {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(self.err(key, format!("must be a positive number, got {v}")))
        }
    }

    /// Zero or a positive, finite number.
    pub(crate) fn non_negative(&self, key: &str, v: Real) -> Result<Real, ScenarioError> {
        if v.is_finite() && v >= 0.0 {
            Ok(v)
        } else {
            Err(self.err(key, format!("must be zero or positive, got {v}")))
        }
    }

    /// A vector of this build's dimension: [x, y] in 2-D, [x, y, z] in 3-D.
    pub(crate) fn vector(&self, key: &str, v: &[Real]) -> Result<Vector, ScenarioError> {
        if v.len() != DIM || v.iter().any(|x| !x.is_finite()) {
            let form = if DIM == 2 { "[x, y]" } else { "[x, y, z]" };
            return Err(self.err(
                key,
                format!("must be {DIM} finite numbers {form} in a {DIM}-D scenario, got {v:?}"),
            ));
        }
        Ok(vector_from_slice(v))
    }

    /// An angular velocity: one number (about z) in 2-D, three components in 3-D.
    pub(crate) fn spin(&self, key: &str, v: &Numbers) -> Result<AngVector, ScenarioError> {
        let v = match v {
            Numbers::One(x) => vec![*x],
            Numbers::Many(v) => v.clone(),
        };
        if v.len() != ANG_DIM || v.iter().any(|x| !x.is_finite()) {
            let form = if ANG_DIM == 1 {
                "one number (rad/s about z)"
            } else {
                "three numbers [wx, wy, wz] (rad/s)"
            };
            return Err(self.err(
                key,
                format!("must be {form} in a {DIM}-D scenario, got {v:?}"),
            ));
        }
        Ok(ang_from_slice(&v))
    }

    /// A normal damping: exactly one of the three readings of Table 1's number.
    pub(crate) fn damping(
        &self,
        key: &str,
        d: Option<DampingSec>,
    ) -> Result<Damping, ScenarioError> {
        let Some(d) = d else {
            return Err(self.err(
                key,
                format!(
                    "is required: give exactly one of `eta_n_s_per_m` (absolute, N s/m), \
                     `gamma_per_s` (mass-scaled, eta = gamma m*) or `restitution` (0 < e <= 1), \
                     or name a material that has one (`[materials] name = ...`, one of {}); \
                     Table 1's \"N/m\" needs a reading, see README \"Damping\"",
                    materials::names()
                ),
            ));
        };
        let n = d.eta_n_s_per_m.is_some() as u8
            + d.gamma_per_s.is_some() as u8
            + d.restitution.is_some() as u8;
        if n != 1 {
            return Err(self.err(
                key,
                "give exactly one of `eta_n_s_per_m`, `gamma_per_s` or `restitution`",
            ));
        }
        if let Some(e) = d.eta_n_s_per_m {
            return Ok(Damping::Eta(
                self.non_negative(&format!("{key}.eta_n_s_per_m"), e)?,
            ));
        }
        if let Some(g) = d.gamma_per_s {
            return Ok(Damping::Gamma(
                self.non_negative(&format!("{key}.gamma_per_s"), g)?,
            ));
        }
        let e = d.restitution.unwrap_or(0.0);
        if !(e > 0.0 && e <= 1.0) {
            return Err(self.err(
                &format!("{key}.restitution"),
                format!("must be in (0, 1], got {e}"),
            ));
        }
        Ok(Damping::Restitution(e))
    }

    /// A contact law: the keys of `m`, each defaulting to the material's value in `base`.
    pub(crate) fn material(
        &self,
        key: &str,
        m: Option<MaterialSec>,
        base: &ContactDefaults,
    ) -> Result<ContactLaw, ScenarioError> {
        let m = m.unwrap_or_default();
        let kn = self.positive(
            &format!("{key}.kn_n_per_m"),
            m.kn_n_per_m.unwrap_or(base.kn),
        )?;
        let ks = self.non_negative(
            &format!("{key}.ks_n_per_m"),
            m.ks_n_per_m.unwrap_or(base.ks),
        )?;
        let mu = self.non_negative(&format!("{key}.mu"), m.mu.unwrap_or(base.mu))?;
        let mu_r = self.rolling_friction(
            &format!("{key}.rolling_friction"),
            m.rolling_friction.unwrap_or(base.mu_r),
        )?;
        let damping = match (m.damping, base.damping) {
            (None, Some(d)) => d,
            (d, _) => self.damping(&format!("{key}.damping"), d)?,
        };
        Ok(ContactLaw {
            kn,
            ks,
            mu,
            mu_r,
            damping,
        })
    }

    /// A rolling friction coefficient mu_r (-): from 0 (none) to 1.
    pub(crate) fn rolling_friction(&self, key: &str, v: Real) -> Result<Real, ScenarioError> {
        if v.is_finite() && (0.0..=1.0).contains(&v) {
            return Ok(v);
        }
        Err(self.err(
            key,
            format!(
                "must be a rolling friction coefficient mu_r from 0 (no rolling resistance) to 1 \
                 (dimensionless: the rolling torque is capped at mu_r R |F_n|; soybeans take about \
                 0.05), got {v}"
            ),
        ))
    }

    /// Refuses keys present for a method that does not use them.
    pub(crate) fn only(
        &self,
        section: &str,
        keys: &[(&str, bool)],
        method: &str,
    ) -> Result<(), ScenarioError> {
        match keys.iter().find(|(_, present)| *present) {
            Some((k, _)) => Err(self.err(
                &format!("{section}.{k}"),
                format!("is not used by method = \"{method}\""),
            )),
            None => Ok(()),
        }
    }
}
