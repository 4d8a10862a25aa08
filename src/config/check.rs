//! `siloflow check`: the numbers a scenario implies, and whether its time step is stable.
//!
//! For every contact type (each pair of size classes, each class against a wall; also under the
//! settling damping when a fill settles) it reports the reduced mass, damping coefficient and
//! ratio, restitution, contact time and the stable dt of the chosen integrator: normal direction
//! with its dashpot (notes/physics.md) and the undamped tangential spring, whose frequency
//! sqrt(k_s / m_t) with 1/m_t = sum(1/m + R^2/I) is the higher one for spheres and disks. With
//! rolling friction it also reports the rolling stiffness k_r = 2.25 k_n mu_r^2 R_r^2
//! ([`crate::contact::rolling`]) and the undamped rolling spring's frequency sqrt(k_r / I*),
//! I* = I_1 I_2 / (I_1 + I_2) the reduced moment of inertia about the centres (the particle's
//! own I at a wall): the spring turns the two bodies against each other, and taking their
//! centres as fixed gives the highest frequency of that motion. It is far below the normal one
//! (for equal spheres w_r / w_0 = 1.19 mu_r), so it bounds dt only for very large mu_r.

use crate::config::Scenario;
use crate::contact::damping::{contact_time, damping_ratio, restitution_from_zeta};
use crate::contact::{rolling, ContactLaw, Damping};
use crate::integrate::{Integrator, Stability};
use crate::math::Real;
use std::fmt;

/// Numbers of one contact type.
#[derive(Clone, Debug)]
pub struct ContactReport {
    /// What touches what.
    pub label: String,
    /// Reduced mass m* (kg).
    pub m_eff: Real,
    /// Damping eta (N s/m).
    pub eta: Real,
    /// Damping ratio zeta.
    pub zeta: Real,
    /// Restitution e.
    pub restitution: Real,
    /// Contact time t_c (s).
    pub t_c: Real,
    /// Normal natural frequency w0 (rad/s).
    pub w0: Real,
    /// Tangential natural frequency (rad/s).
    pub w_t: Real,
    /// Sliding friction coefficient mu (-).
    pub mu: Real,
    /// Rolling friction coefficient mu_r (-).
    pub mu_r: Real,
    /// Rolling stiffness k_r (N m / rad), zero without rolling friction.
    pub k_r: Real,
    /// Reduced moment of inertia I* (kg m^2) the rolling spring turns.
    pub inertia_eff: Real,
    /// Rolling natural frequency sqrt(k_r / I*) (rad/s).
    pub w_r: Real,
    /// Largest stable dt (s), or None when the scheme is unstable at any dt.
    pub stable_dt: Option<Real>,
    /// For unstable schemes: growth per step at the scenario's dt.
    pub growth_per_step: Option<Real>,
}

/// The whole report.
#[derive(Clone, Debug)]
pub struct CheckReport {
    /// Scenario name.
    pub scenario: String,
    /// The named material the laws start from, with its source ("" without one).
    pub material: String,
    /// Integrator.
    pub integrator: Integrator,
    /// Time step (s).
    pub dt: Real,
    /// Mass of each size class (kg) with its diameter (m).
    pub masses: Vec<(Real, Real)>,
    /// Contact types.
    pub contacts: Vec<ContactReport>,
    /// Largest stable dt over all contacts (s); None if unstable at any dt.
    pub stable_dt: Option<Real>,
    /// Shortest contact time (s).
    pub min_contact_time: Real,
    /// How an automatic dt was chosen.
    pub dt_auto: Option<(Real, Real)>,
    /// One line per mesh wall: its triangles, those left out, what it replaces, its reach.
    pub meshes: Vec<String>,
}

impl CheckReport {
    /// Whether the scenario's dt is stable.
    pub fn is_stable(&self) -> bool {
        matches!(self.stable_dt, Some(s) if self.dt <= s)
    }
}

fn contact(
    label: String,
    law: &ContactLaw,
    integ: Integrator,
    dt: Real,
    bodies: &[(Real, Real, Real)],
) -> ContactReport {
    // bodies: (mass, radius, inertia)
    let inv_m: Real = bodies.iter().map(|b| 1.0 / b.0).sum();
    let m_eff = 1.0 / inv_m;
    let inv_mt: Real = bodies.iter().map(|b| 1.0 / b.0 + b.1 * b.1 / b.2).sum();
    let eta = law.eta(m_eff);
    let zeta = damping_ratio(law.kn, eta, m_eff);
    let w0 = (law.kn / m_eff).sqrt();
    let w_t = (law.ks * inv_mt).sqrt();
    // Rolling radius: r_1 r_2 / (r_1 + r_2) for a pair, r at a wall.
    let r_r = match bodies {
        [a, b] => a.1 * b.1 / (a.1 + b.1),
        _ => bodies[0].1,
    };
    let inertia_eff = 1.0 / bodies.iter().map(|b| 1.0 / b.2).sum::<Real>();
    let k_r = if law.has_rolling() {
        rolling::stiffness(law.kn, law.mu_r, r_r)
    } else {
        0.0
    };
    let w_r = (k_r / inertia_eff).sqrt();
    let mut stable = Some(Real::INFINITY);
    let mut growth = None;
    for (w, z) in [(w0, zeta), (w_t, 0.0), (w_r, 0.0)] {
        if w == 0.0 {
            continue;
        }
        match integ.stability(w, z, dt) {
            Stability::Below(s) => stable = stable.map(|x| x.min(s)),
            Stability::Never { growth_per_step } => {
                stable = None;
                growth = Some(growth.map_or(growth_per_step, |g: Real| g.max(growth_per_step)));
            }
        }
    }
    ContactReport {
        label,
        m_eff,
        eta,
        zeta,
        restitution: restitution_from_zeta(zeta),
        t_c: contact_time(law.kn, eta, m_eff),
        w0,
        w_t,
        mu: law.mu,
        mu_r: law.mu_r,
        k_r,
        inertia_eff,
        w_r,
        stable_dt: stable,
        growth_per_step: growth,
    }
}

/// Derived numbers of a scenario.
pub fn check(scn: &Scenario) -> CheckReport {
    let diam = scn.class_diameters();
    let body = |d: Real| {
        let r = 0.5 * d;
        let m = scn.mass_model.mass(r, scn.density);
        (m, r, scn.mass_model.inertia(m, r))
    };
    let mut laws: Vec<(&str, ContactLaw, ContactLaw)> = vec![("", scn.pp, scn.pw)];
    if let Some(crate::config::Fill {
        method:
            crate::config::FillMethod::Lattice {
                settle_damping: Some(d),
                ..
            },
        ..
    }) = &scn.fill
    {
        let d = *d;
        let with = |l: ContactLaw, d: Damping| ContactLaw { damping: d, ..l };
        laws.push(("settling: ", with(scn.pp, d), with(scn.pw, d)));
    }
    let mut contacts = Vec::new();
    for (prefix, pp, pw) in &laws {
        for i in 0..diam.len() {
            for j in i..diam.len() {
                contacts.push(contact(
                    format!(
                        "{prefix}particle {:.4} m - particle {:.4} m",
                        diam[i], diam[j]
                    ),
                    pp,
                    scn.integrator,
                    scn.dt,
                    &[body(diam[i]), body(diam[j])],
                ));
            }
        }
        for d in &diam {
            contacts.push(contact(
                format!("{prefix}particle {d:.4} m - wall"),
                pw,
                scn.integrator,
                scn.dt,
                &[body(*d)],
            ));
        }
    }
    let stable_dt = contacts
        .iter()
        .map(|c| c.stable_dt)
        .try_fold(Real::INFINITY, |acc, s| s.map(|s| acc.min(s)));
    CheckReport {
        scenario: scn.name.clone(),
        material: crate::config::materials::named(scn.material)
            .map(|m| format!("{} ({})", m.name, m.source))
            .unwrap_or_default(),
        integrator: scn.integrator,
        dt: scn.dt,
        masses: diam.iter().map(|&d| (d, body(d).0)).collect(),
        min_contact_time: contacts
            .iter()
            .map(|c| c.t_c)
            .fold(Real::INFINITY, Real::min),
        contacts,
        stable_dt,
        dt_auto: scn.dt_auto,
        meshes: mesh_lines(scn),
    }
}

/// The report's line for each mesh wall (3-D).
fn mesh_lines(scn: &Scenario) -> Vec<String> {
    #[cfg(dim3)]
    return scn
        .walls
        .iter()
        .filter_map(|w| match &w.shape {
            crate::walls::Shape::Mesh(m) => {
                let replaced: Vec<&str> = scn
                    .replaced_walls
                    .iter()
                    .filter(|(_, by)| *by == w.name)
                    .map(|(o, _)| o.as_str())
                    .collect();
                Some(format!(
                    "wall {}: a mesh of {} triangles ({} without area left out){}, searched within {:.3e} m of each bean centre",
                    w.name,
                    m.len(),
                    m.skipped(),
                    if replaced.is_empty() {
                        String::new()
                    } else {
                        format!(", in place of the silo's {}", replaced.join(", "))
                    },
                    m.reach()
                ))
            }
            _ => None,
        })
        .collect();
    #[cfg(not(dim3))]
    {
        let _ = scn;
        Vec::new()
    }
}

impl fmt::Display for CheckReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "scenario {}: integrator {}, dt = {:.4e} s",
            self.scenario,
            self.integrator.name(),
            self.dt
        )?;
        if !self.material.is_empty() {
            writeln!(
                f,
                "  material {}; the keys of [materials.particle_particle] / [materials.particle_wall] override it",
                self.material
            )?;
        }
        for (d, m) in &self.masses {
            writeln!(f, "  particle {d:.4} m: mass {m:.4e} kg")?;
        }
        for line in &self.meshes {
            writeln!(f, "  {line}")?;
        }
        writeln!(
            f,
            "  {:<44} {:>10} {:>10} {:>8} {:>7} {:>10} {:>7} {:>5} {:>5} {:>11}",
            "contact",
            "m* (kg)",
            "eta N s/m",
            "zeta",
            "e",
            "t_c (s)",
            "t_c/dt",
            "mu",
            "mu_r",
            "stable dt"
        )?;
        for c in &self.contacts {
            let st = match (c.stable_dt, c.growth_per_step) {
                (Some(s), _) => format!("{s:.3e}"),
                (None, Some(g)) => format!("never (x{g:.4}/step)"),
                (None, None) => "never".into(),
            };
            writeln!(
                f,
                "  {:<44} {:>10.3e} {:>10.3e} {:>8.3} {:>7.3} {:>10.3e} {:>7.1} {:>5.3} {:>5.3} {:>11}",
                c.label,
                c.m_eff,
                c.eta,
                c.zeta,
                c.restitution,
                c.t_c,
                c.t_c / self.dt,
                c.mu,
                c.mu_r,
                st
            )?;
            if c.k_r > 0.0 {
                // The rolling spring's own bound, with the integrator's undamped limit.
                let bound = match self.integrator.stability(c.w_r, 0.0, self.dt) {
                    Stability::Below(s) => format!("stable below dt = {s:.3e} s"),
                    Stability::Never { .. } => "unstable at any dt".into(),
                };
                writeln!(
                    f,
                    "  {:<44} k_r = {:.3e} N m/rad (2.25 k_n mu_r^2 R_r^2), I* = {:.3e} kg m^2, w_r = sqrt(k_r / I*) = {:.3e} rad/s: {bound}",
                    "  rolling spring",
                    c.k_r,
                    c.inertia_eff,
                    c.w_r
                )?;
            }
        }
        match self.stable_dt {
            Some(s) if self.dt <= s => {
                let accuracy = if self.min_contact_time.is_finite() {
                    format!("dt = t_c/{:.1} of the shortest contact (t_c/50 is the usual accuracy target)", self.min_contact_time / self.dt)
                } else {
                    "every contact is over-damped (no rebound, no finite contact time)".to_string()
                };
                writeln!(
                    f,
                    "STABLE: dt = {:.4e} s is {:.2} of the stable limit {:.4e} s; {accuracy}",
                    self.dt,
                    self.dt / s,
                    s
                )
            }
            Some(s) => writeln!(
                f,
                "UNSTABLE: dt = {:.4e} s exceeds the stable limit {:.4e} s of {} on these contacts; largest safe dt = {:.4e} s (or change the damping reading)",
                self.dt,
                s,
                self.integrator.name(),
                s
            ),
            None => writeln!(
                f,
                "UNSTABLE: {} is unstable at every dt on these contacts (see the growth per step); use integrator = \"velocity_verlet\"",
                self.integrator.name()
            ),
        }
    }
}
