//! Named materials: `[materials] name = "..."` gives both contact types' stiffnesses, friction,
//! rolling friction and damping at once, and each key of `[materials.particle_particle]` or
//! `[materials.particle_wall]` overrides its value one by one. Without a name the defaults are
//! Table 1's stiffnesses and friction, no rolling friction, and no damping (the file must give
//! one: Table 1's number needs a reading, README "Damping").
//!
//! - `"paper_table1"`: the paper's Table 1 under the gamma reading of its damping number
//!   (gamma = 130.48 1/s for pairs, 139.62 1/s at walls, eta = gamma m*), the reading the
//!   paper's scenes use: the same laws as those files' explicit keys.
//! - `"soybean"`: the single-sphere soybean of Boac, Casada, Maghirang & Harner (2010),
//!   "Material and interaction properties of selected grains and oilseeds for modeling
//!   discrete particles", Trans. ASABE 53(4), 1201-1216: the particle model that best matched
//!   soybeans' bulk density and angle of repose had a coefficient of restitution of 0.6,
//!   static friction 0.45 soybean-soybean and 0.30 soybean-steel, and rolling friction 0.05
//!   (their abstract). Their contacts are Hertz-Mindlin with a shear modulus of 1.04 MPa, which
//!   has no single linear stiffness; the linear law here keeps Table 1's stiffnesses, so a
//!   bean's contact time is the paper's, and takes the restitution (0.6) for the damping of
//!   both contact types (their one value for the particle).

use super::{TABLE1_PP, TABLE1_PW};
use crate::contact::Damping;
use crate::math::Real;

/// One contact type's values of a material, each overridable by its key.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactDefaults {
    /// Normal stiffness k_n (N/m), `kn_n_per_m`.
    pub kn: Real,
    /// Tangential stiffness k_s (N/m), `ks_n_per_m`.
    pub ks: Real,
    /// Sliding (static) friction coefficient mu (-), `mu`.
    pub mu: Real,
    /// Rolling friction coefficient mu_r (-), `rolling_friction`.
    pub mu_r: Real,
    /// Normal damping, `damping`; `None`: the file must give it.
    pub damping: Option<Damping>,
}

/// A material: its values for particle-particle and particle-wall contacts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    /// Its name in `[materials] name`, or "" for the defaults without one.
    pub name: &'static str,
    /// Where its values come from.
    pub source: &'static str,
    /// Particle-particle values.
    pub pp: ContactDefaults,
    /// Particle-wall values.
    pub pw: ContactDefaults,
}

/// Table 1's column `t` (k_n N/m, k_s N/m, mu), with rolling friction `mu_r` and `damping`.
const fn table1(t: (Real, Real, Real), mu_r: Real, damping: Option<Damping>) -> ContactDefaults {
    ContactDefaults {
        kn: t.0,
        ks: t.1,
        mu: t.2,
        mu_r,
        damping,
    }
}

/// The defaults of a file that names no material: Table 1's stiffnesses and friction, no
/// rolling friction, the damping left to the file.
pub const UNNAMED: Material = Material {
    name: "",
    source: "the paper's Table 1 (stiffnesses and friction; damping from the file)",
    pp: table1(TABLE1_PP, 0.0, None),
    pw: table1(TABLE1_PW, 0.0, None),
};

/// The paper's Table 1, damping read as gamma (1/s).
pub const PAPER_TABLE1: Material = Material {
    name: "paper_table1",
    source: "the paper's Table 1, damping read as gamma = 130.48 / 139.62 1/s",
    pp: table1(TABLE1_PP, 0.0, Some(Damping::Gamma(130.48))),
    pw: table1(TABLE1_PW, 0.0, Some(Damping::Gamma(139.62))),
};

/// Soybeans as single spheres (Boac et al. 2010), with Table 1's stiffnesses.
pub const SOYBEAN: Material = Material {
    name: "soybean",
    source: "Boac et al. 2010, Trans. ASABE 53(4) (e 0.6, mu 0.45 / 0.30 on steel, mu_r 0.05); \
             stiffnesses of the paper's Table 1",
    pp: ContactDefaults {
        kn: TABLE1_PP.0,
        ks: TABLE1_PP.1,
        mu: 0.45,
        mu_r: 0.05,
        damping: Some(Damping::Restitution(0.6)),
    },
    pw: ContactDefaults {
        kn: TABLE1_PW.0,
        ks: TABLE1_PW.1,
        mu: 0.30,
        mu_r: 0.05,
        damping: Some(Damping::Restitution(0.6)),
    },
};

/// Every named material.
pub const NAMED: [&Material; 2] = [&PAPER_TABLE1, &SOYBEAN];

/// The material called `name`, if there is one.
pub fn named(name: &str) -> Option<&'static Material> {
    NAMED.iter().copied().find(|m| m.name == name)
}

/// The names of the named materials, quoted, for messages: `"paper_table1", "soybean"`.
pub fn names() -> String {
    NAMED
        .iter()
        .map(|m| format!("\"{}\"", m.name))
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_name_is_found_and_unique() {
        for m in NAMED {
            assert_eq!(named(m.name), Some(m));
        }
        assert_eq!(named("sand"), None);
        assert_eq!(names(), "\"paper_table1\", \"soybean\"");
    }
}
