//! Janssen's column, poured: a 2-D column of width W, or a 3-D cylinder of diameter D, filled
//! by a random pour of a bidisperse mix ([`crate::scene::inflow`]), its side walls sliding
//! slowly upwards past the beans (`[silo] wall_slide_m_s`) so that their friction is fully
//! mobilised upwards on the fill, as when the floor of a Janssen test is lowered. The wall
//! normal stress against depth is compared with Janssen's profile (src/measure/janssen.rs),
//! its saturation rho_b g W / (2 mu_w) in 2-D (a force per wall length) and rho_b g D /
//! (4 mu_w) in 3-D (Pa) taken from the beans' bulk density and the walls' mu_w, its stress
//! ratio K fitted. Used by `siloflow bench validate` (a tall 2-D column, several seeds) and by
//! tests/janssen.rs (`scenarios/janssen_column.toml`) and tests/janssen3d.rs
//! (`scenarios/janssen_column3d.toml`).

use crate::config::silo::SIDE_WALLS;
use crate::config::Scenario;
use crate::math::Real;
use crate::measure::janssen::{
    bulk_weight, decay_length, fit_k, saturation, surface_height, wall_profile,
};
use crate::scene;

/// Gravity of the columns (m/s^2).
const G: Real = 9.81;

/// What a poured column gives at the end of its run.
#[derive(Clone, Debug)]
pub struct Column {
    /// Column width W (2-D) or diameter D (3-D) (m).
    pub width: Real,
    /// Wall friction coefficient mu_w (-).
    pub mu_w: Real,
    /// Height of the flat surface that holds the beans at rho_b (m above the floor).
    pub surface: Real,
    /// Bulk weight density rho_b g, from the beans 1-3 W above the floor (N/m^2 per unit depth
    /// in 2-D, N/m^3 in 3-D).
    pub rho_b_g: Real,
    /// Janssen's saturation rho_b g W / (2 mu_w) (N/m; 3-D: rho_b g D / (4 mu_w), Pa).
    pub sat: Real,
    /// (depth m, wall normal stress) per segment, both walls averaged (N/m; 3-D: Pa).
    pub profile: Vec<(Real, Real)>,
    /// Fitted stress ratio K (-), Janssen's profile fitted with the saturation fixed.
    pub k: Real,
    /// The fit's rms misfit over the saturation (-).
    pub misfit: Real,
    /// Mobilised wall friction: the upward wall shear on the fill over mu_w times the wall
    /// normal force, summed over the side walls' segments (-; 1 where every contact slides).
    pub mobilised: Real,
}

impl Column {
    /// Janssen's decay length W / (2 K mu_w) of the fitted K (m).
    pub fn lambda(&self) -> Real {
        decay_length(self.width, self.mu_w, self.k)
    }

    /// Mean wall normal force per length (N/m) over the segments between the depths `z0` and
    /// `z1` (m).
    pub fn mean_between(&self, z0: Real, z1: Real) -> Real {
        let v: Vec<Real> = self
            .profile
            .iter()
            .filter(|p| p.0 > z0 && p.0 <= z1)
            .map(|p| p.1)
            .collect();
        v.iter().sum::<Real>() / v.len().max(1) as Real
    }

    /// Mean wall normal force per length (N/m) deeper than 2.5 W: the saturated part.
    pub fn deep(&self) -> Real {
        self.mean_between(2.5 * self.width, Real::INFINITY)
    }
}

/// Runs the column of scenario text `src` (a `[silo]` with a flat bottom, a fill and
/// `[pressure]`, in 2-D at thickness 1 m so that its pressures are forces per length) to its
/// end on `threads` threads and measures it.
pub fn run_column(src: &str, threads: usize) -> Result<Column, String> {
    let scn = Scenario::from_str(src, "janssen_column").map_err(|e| e.to_string())?;
    let silo = scn.silo.clone().ok_or("the column needs a [silo]")?;
    let mut sc = scene::setup(&scn);
    sc.world.set_threads(threads);
    let mut jobs = 0u64;
    while sc.world.time < scn.duration {
        let left = ((scn.duration - sc.world.time) / scn.dt).ceil().max(1.0) as u64;
        sc.steps_deferring_kick(left.min(200));
        jobs += 1;
        if jobs.is_multiple_of(50) {
            sc.sweep_boundaries();
        }
    }
    let w = &sc.world;
    let width = silo.span();
    let dmax = scn.class_diameters().into_iter().fold(0.0, Real::max);
    // The column's left wall at x = 0 in 2-D; its axis at x = y = 0 in 3-D.
    let rho_b_g = bulk_weight(w, 0.0, width, dmax, (width, 3.0 * width), G);
    let surface = surface_height(w, 0.0, width, rho_b_g, G);
    let mu_w = w.pw.mu;
    let sat = saturation(rho_b_g, width, mu_w);
    let pr = sc.pressure.as_ref().ok_or("the column needs [pressure]")?;
    let profile = wall_profile(w, pr, &[SIDE_WALLS.0, SIDE_WALLS.1], surface);
    let (k, misfit) = fit_k(&profile, sat, width, mu_w);
    let (shear, normal) = pr
        .summary(w)
        .iter()
        .filter(|s| s.wall == SIDE_WALLS.0 || s.wall == SIDE_WALLS.1)
        .fold((0.0, 0.0), |a, s| {
            (
                a.0 + s.mean_shear_pressure_pa,
                a.1 + s.mean_normal_pressure_pa,
            )
        });
    Ok(Column {
        width,
        mu_w,
        surface,
        rho_b_g,
        sat,
        profile,
        k,
        misfit,
        // (The beans push the walls down: the shear on the walls is negative.)
        mobilised: -shear / (mu_w * normal),
    })
}

#[cfg(not(dim3))]
/// The tall column of `siloflow bench validate`: 0.1 m wide, about 10 widths of the paper's
/// mix (2,300 beans), seed `seed`.
pub fn tall_column_text(seed: u64) -> String {
    format!(
        r#"
[time]
dt_s = 5.2711e-6
duration_s = 3.6
[silo]
width_m = 0.1
height_m = 1.2
hopper_angle_deg = 0
outlet_width_m = 0.02
wall_slide_m_s = 0.002
[particles]
density_kg_m3 = 1033
seed = {seed}
classes = [{{ diameter_m = 0.006, count = 1070 }}, {{ diameter_m = 0.0075, count = 1230 }}]
[particles.fill]
method = "inflow"
rate_ml_s = 172
inlet_width_m = 0.09
inlet_speed_m_s = 1.5
[discharge]
mode = "closed"
[pressure]
segments = 60
thickness_m = 1.0
average_from_s = 3.2
average_to_s = 3.6
[materials]
name = "soybean"
"#
    )
}
