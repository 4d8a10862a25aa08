//! `siloflow bench validate`: validation against physics beyond the unit tests.
//!
//! - Restitution obtained against requested, for e from 0.1 to 0.99 (head-on, t_c/dt = 50).
//! - Beverloo: discharge rates of a flat-bottomed 2-D silo over several outlet widths D, fitted
//!   to Q = C n_A sqrt(g) (D - k d)^(3/2) (particles per second, n_A the number of particles per
//!   unit area of the settled packing, d the mean diameter), and with a free exponent.
//! - Janssen: wall normal force per length along a tall poured column with sliding walls
//!   ([`crate::app::janssen`]), against the saturation
//!   value rho_b g W / (2 mu_w) (per unit thickness) and the Janssen profile.

use crate::app::bench::collision_with;
use crate::config::Scenario;
use crate::contact::Damping;
use crate::integrate::Integrator;
use crate::math::Real;
use crate::scene;
use std::fmt::Write as _;

/// Restitution measured for requested values at t_c/dt = 50: (requested, measured).
pub fn restitution_sweep() -> Vec<(Real, Real)> {
    [0.1, 0.3, 0.5, 0.7, 0.9, 0.99]
        .iter()
        .map(|&e| {
            (
                e,
                collision_with(Integrator::VelocityVerlet, 50.0, Damping::Restitution(e))
                    .0
                    .map_or(Real::NAN, |r| r.0),
            )
        })
        .collect()
}

fn flat_silo(
    width: Real,
    outlet: Real,
    n: usize,
    seed: u64,
    settle: Real,
    duration: Real,
) -> String {
    format!(
        r#"
[time]
dt_s = 5.2711e-6
duration_s = {duration}
[silo]
width_m = {width}
height_m = 1.0
hopper_angle_deg = 0
outlet_width_m = {outlet}
[particles]
density_kg_m3 = 1033
seed = {seed}
classes = [{{ diameter_m = 0.006, count = {a} }}, {{ diameter_m = 0.0075, count = {b} }}]
[particles.fill]
method = "lattice"
settle_s = {settle}
settle_damping = {{ restitution = 0.1 }}
[arch]
detect = false
[materials.particle_particle]
damping = {{ gamma_per_s = 130.48 }}
[materials.particle_wall]
damping = {{ gamma_per_s = 139.62 }}
"#,
        a = n * 7 / 15,
        b = n - n * 7 / 15
    )
}

/// Number of particles per unit area (1/m^2) and mean diameter (m) of the particles in a box.
fn packing(w: &crate::engine::World, x: (Real, Real), y: (Real, Real)) -> (Real, Real) {
    let p = &w.particles;
    let mut n = 0;
    let mut d = 0.0;
    for i in 0..p.len() {
        let q = p.pos[i];
        if q.x > x.0 && q.x < x.1 && q.y > y.0 && q.y < y.1 {
            n += 1;
            d += 2.0 * p.radius[i];
        }
    }
    (
        n as Real / ((x.1 - x.0) * (y.1 - y.0)),
        d / n.max(1) as Real,
    )
}

/// One Beverloo point: outlet width (m), rate (particles/s), n_A (1/m^2), mean d (m).
pub fn beverloo_point(outlet: Real, seed: u64) -> (Real, Real, Real, Real) {
    let src = flat_silo(0.3, outlet, 1500, seed, 0.4, 1.2);
    let scn = Scenario::from_str(&src, "beverloo").expect("valid");
    let mut sc = scene::setup(&scn);
    let mut na = (0.0, 0.0);
    let mut pts = Vec::new();
    let every = (0.02 / scn.dt) as u64;
    while sc.world.time < scn.duration {
        if na.0 == 0.0 && sc.world.time >= -scn.dt {
            na = packing(&sc.world, (0.05, 0.25), (0.03, 0.12));
        }
        sc.step();
        if sc.world.time > 0.3 && sc.world.steps.is_multiple_of(every) {
            pts.push((sc.world.time, sc.log.discharged as Real));
        }
    }
    let n = pts.len() as Real;
    let mt = pts.iter().map(|p| p.0).sum::<Real>() / n;
    let mc = pts.iter().map(|p| p.1).sum::<Real>() / n;
    let sxy: Real = pts.iter().map(|p| (p.0 - mt) * (p.1 - mc)).sum();
    let sxx: Real = pts.iter().map(|p| (p.0 - mt).powi(2)).sum();
    (outlet, sxy / sxx, na.0, na.1)
}

/// Fit of Beverloo points: (C, k, exponent of the free fit, C of the free fit).
pub fn beverloo_fit(pts: &[(Real, Real, Real, Real)]) -> (Real, Real, Real, Real) {
    let g: Real = 9.81;
    let na = pts.iter().map(|p| p.2).sum::<Real>() / pts.len() as Real;
    let d = pts.iter().map(|p| p.3).sum::<Real>() / pts.len() as Real;
    // Q^(2/3) = (C n_A sqrt g)^(2/3) (D - k d): linear in D.
    let xs: Vec<Real> = pts.iter().map(|p| p.0).collect();
    let ys: Vec<Real> = pts.iter().map(|p| p.1.powf(2.0 / 3.0)).collect();
    let n = xs.len() as Real;
    let (mx, my) = (xs.iter().sum::<Real>() / n, ys.iter().sum::<Real>() / n);
    let s = xs
        .iter()
        .zip(&ys)
        .map(|(x, y)| (x - mx) * (y - my))
        .sum::<Real>()
        / xs.iter().map(|x| (x - mx).powi(2)).sum::<Real>();
    let b = my - s * mx;
    let k = -b / s / d;
    let c = s.powf(1.5) / (na * g.sqrt());
    // Free exponent with that k: log Q = log A + m log(D - k d).
    let lx: Vec<Real> = pts.iter().map(|p| (p.0 - k * d).max(1e-6).ln()).collect();
    let ly: Vec<Real> = pts.iter().map(|p| p.1.ln()).collect();
    let (mlx, mly) = (lx.iter().sum::<Real>() / n, ly.iter().sum::<Real>() / n);
    let m = lx
        .iter()
        .zip(&ly)
        .map(|(x, y)| (x - mlx) * (y - mly))
        .sum::<Real>()
        / lx.iter().map(|x| (x - mlx).powi(2)).sum::<Real>();
    let a = (mly - m * mlx).exp();
    (c, k, m, a / (na * g.sqrt()))
}

/// Seeds of the validation's poured Janssen columns.
const JANSSEN_SEEDS: [u64; 3] = [1, 2, 3];

/// The Janssen section of the validation: the tall poured column of
/// [`crate::app::janssen::tall_column_text`] for each of [`JANSSEN_SEEDS`], against Janssen's
/// saturation and profile.
pub fn janssen_section(progress: bool) -> String {
    use crate::app::janssen::{run_column, tall_column_text};
    let cols: Vec<_> = JANSSEN_SEEDS
        .iter()
        .map(|&seed| {
            let c = run_column(&tall_column_text(seed), 1).expect("valid column");
            if progress {
                eprintln!(
                    "  Janssen seed {seed}: deep / saturation {:.3}",
                    c.deep() / c.sat
                );
            }
            c
        })
        .collect();
    let mut s = String::new();
    let c0 = &cols[0];
    let _ = writeln!(
        s,
        "## Janssen, poured column (0.1 m wide, 2,300 beans poured at random, walls sliding up at 2 mm/s)\n\nThe paper's mix poured at 172 ml/s into a flat-bottomed column 0.1 m wide (to about {:.2} m, 10 W), soybean contacts (`[materials] name = \"soybean\"`: mu = 0.45 between beans, mu_w = {:.2} at the walls, rolling friction 0.05), the side walls sliding upwards past the beans at 2 mm/s from the start (`[silo] wall_slide_m_s`) so that their friction is mobilised upwards on the fill, as when a Janssen test's floor is lowered. Wall normal force per length (both walls, 60 segments) averaged over t = 3.2-3.6 s; rho_b from the beans 1-3 W above the floor; depth below the flat surface that holds all beans at rho_b. Saturation rho_b g W / (2 mu_w) against the mean deeper than 2.5 W; K fitted to the whole profile sigma_h(z) = sat (1 - exp(-2 mu_w K z / W)) with the saturation fixed.\n\n| seed | rho_b g (N/m^2) | saturation (N/m) | mean below 2.5 W (N/m) | ratio | fitted K | decay length (m) | rms misfit / sat | mobilised |\n|---|---|---|---|---|---|---|---|---|",
        c0.surface, c0.mu_w
    );
    for (c, seed) in cols.iter().zip(JANSSEN_SEEDS) {
        let _ = writeln!(
            s,
            "| {seed} | {:.1} | {:.2} | {:.2} | **{:.3}** | {:.2} | {:.3} | {:.2} | {:.2} |",
            c.rho_b_g,
            c.sat,
            c.deep(),
            c.deep() / c.sat,
            c.k,
            c.lambda(),
            c.misfit,
            c.mobilised
        );
    }
    let _ = writeln!(
        s,
        "\nSeed {} in 0.1 m depth bands (wall normal force per length, N/m, against Janssen's profile with the fitted K):\n\n| depth (m) | measured | Janssen |\n|---|---|---|",
        JANSSEN_SEEDS[0]
    );
    let lambda = c0.lambda();
    let mut z0 = 0.0;
    while z0 < c0.surface {
        let z1 = z0 + 0.1;
        let pts: Vec<_> = c0
            .profile
            .iter()
            .filter(|p| p.0 > z0 && p.0 <= z1)
            .collect();
        if !pts.is_empty() {
            let n = pts.len() as Real;
            let m = pts.iter().map(|p| p.1).sum::<Real>() / n;
            let j = pts
                .iter()
                .map(|p| crate::measure::janssen::profile(p.0, c0.sat, lambda))
                .sum::<Real>()
                / n;
            let _ = writeln!(s, "| {z0:.1}-{z1:.1} | {m:.2} | {j:.2} |");
        }
        z0 = z1;
    }
    // The runs that tell what it takes: the shipped 0.08 m column with other contacts (made
    // by hand, by editing its materials; not rerun here).
    s.push_str(JANSSEN_WHAT_IT_TAKES);
    s
}

/// What the poured column needs, from runs of `scenarios/janssen_column.toml` with its
/// materials changed (tests/janssen.rs runs the shipped one).
const JANSSEN_WHAT_IT_TAKES: &str = "\nWhat it takes (the 0.08 m column of `scenarios/janssen_column.toml`, seeds 1-2, tests/janssen.rs): a random pour instead of a lattice, a slow upward slide of the side walls (2 mm/s; with Table 1's contacts 1 cm/s spins the wall beans faster and mobilises 56 % instead of 73 %), and contacts under which the beans at a wall slide along it rather than roll. With Table 1's contacts (friction 0.33 between beans, below the walls' 0.35, no rolling friction) the wall beans roll: 22 % of the wall force is on sliding contacts, the friction is 73 % mobilised and the deep stress is 1.35 x the saturation; Table 1 with rolling friction 0.1 gives 86-91 % and 1.11-1.17 x; the soybean contacts 82-98 % and 0.93-1.11 x over four seeds (these from the shipped file with its materials changed, window 1.6-2.0 s). The fitted K (1.3-2.0, decay length about one width) is not Jaky's 1 - sin(phi) (about 0.5): it rests on the top two widths, where a wall segment of 2-3 beans carries force chains whose spread (30-50 % per segment) the fit's misfit shows; deep down the spread averages out and the saturation does not depend on K. The earlier column settled from a lattice with still walls gave 2.79 x.\n";

/// Runs the validation and returns it as markdown.
pub fn validate(progress: bool) -> String {
    let mut s = String::from("# Validation against physics\n\nProduced by `siloflow bench validate` (see README). Table 1 stiffness and friction, sphere masses, dt = 5.2711e-6 s, velocity Verlet.\n");
    let _ = writeln!(s, "\n## Restitution obtained against requested (head-on 6 mm / 7.5 mm pair, t_c/dt = 50)\n\n| requested e | measured e | error |\n|---|---|---|");
    for (e, m) in restitution_sweep() {
        let _ = writeln!(s, "| {e} | {m:.4} | {:+.4} |", m - e);
    }
    if progress {
        eprintln!("  restitution sweep done");
    }
    let outlets = [0.04, 0.05, 0.06, 0.07, 0.08];
    let mut pts = Vec::new();
    for &d in &outlets {
        let p = beverloo_point(d, 1);
        if progress {
            eprintln!("  Beverloo D = {d} m: {:.1} particles/s", p.1);
        }
        pts.push(p);
    }
    let (c, k, m, c_free) = beverloo_fit(&pts);
    let _ = writeln!(
        s,
        "\n## Beverloo, flat-bottomed 2-D silo (0.3 m wide, 1,500 beans, gamma damping reading)\n\nRate = slope of the discharged count over t = 0.3-1.2 s after the gate opens.\n\n| D (m) | rate (particles/s) | n_A (1/m^2) | mean d (m) |\n|---|---|---|---|"
    );
    for p in &pts {
        let _ = writeln!(s, "| {} | {:.1} | {:.0} | {:.5} |", p.0, p.1, p.2, p.3);
    }
    let _ = writeln!(
        s,
        "\nFit Q = C n_A sqrt(g) (D - k d)^(3/2): **C = {c:.3}, k = {k:.2}**. With k fixed and the exponent free: **exponent = {m:.2}** (C = {c_free:.3}).\nLiterature for 2-D (Beverloo form): exponent 3/2, k between 1 and 3, C of order 1 (e.g. Mankoc et al. 2007; Janda et al. 2012).\n"
    );
    if progress {
        eprintln!("  Beverloo fit: C = {c:.3}, k = {k:.2}, exponent {m:.2}");
    }
    s.push_str(&janssen_section(progress));
    s
}

/// One run of the clogging sweep: seed, outlet (m), the arch events, discharged count, end time.
#[derive(Clone, Debug)]
pub struct ClogRun {
    /// Seed of the fill.
    pub seed: u64,
    /// Outlet width (m).
    pub outlet: Real,
    /// Arches detected.
    pub arches: Vec<crate::measure::arch::ArchEvent>,
    /// Discharged count at the end.
    pub discharged: usize,
    /// Time the run ended (s): at max_time, or when the silo emptied.
    pub t_end: Real,
    /// Whether it ended with the outlet blocked.
    pub clogged_at_end: bool,
}

/// The paper's Fig. 7 silo (15-degree hopper, 0.4 m wide) with `n` beans of the paper's mix,
/// discharged through `outlet` until `max_time` (s) or until it empties; arches detected at
/// 10 frames/s with the default detector (1 s without discharge, beans near the outlet at rest).
pub fn clog_run(
    outlet: Real,
    n: usize,
    seed: u64,
    max_time: Real,
    angle: Real,
    restitution: Option<Real>,
) -> ClogRun {
    let src = format!(
        r#"
[time]
dt_s = 5.2711e-6
duration_s = {max_time}
[silo]
width_m = 0.4
height_m = 1.2
hopper_angle_deg = {angle}
outlet_width_m = {outlet}
[particles]
density_kg_m3 = 1033
seed = {seed}
classes = [{{ diameter_m = 0.006, count = {a} }}, {{ diameter_m = 0.0075, count = {b} }}]
[particles.fill]
method = "lattice"
settle_s = 0.6
settle_damping = {{ restitution = 0.1 }}
[materials.particle_particle]
damping = {{ {pp} }}
[materials.particle_wall]
damping = {{ {pw} }}
"#,
        a = n * 7 / 15,
        b = n - n * 7 / 15,
        pp = restitution.map_or("gamma_per_s = 130.48".to_string(), |e| format!(
            "restitution = {e}"
        )),
        pw = restitution.map_or("gamma_per_s = 139.62".to_string(), |e| format!(
            "restitution = {e}"
        )),
    );
    let scn = Scenario::from_str(&src, "clog").expect("valid");
    let mut sc = scene::setup(&scn);
    sc.world.set_threads(1); // the sweep runs whole scenes in parallel instead
    let every = (0.1 / scn.dt).round() as u64;
    let mut clogged_for = 0.0;
    while sc.world.time < max_time && !sc.world.particles.is_empty() {
        sc.step();
        if sc.world.time >= 0.0 && sc.world.steps.is_multiple_of(every) {
            let (t, d) = (sc.world.time, sc.log.discharged);
            let a = sc.arch.as_mut().unwrap();
            a.update(&sc.world.particles, t, d);
            // A clog that has held for 5 s is permanent for this sweep: stop early.
            if a.chain().is_some() {
                clogged_for += 0.1;
                if clogged_for > 5.0 {
                    break;
                }
            } else {
                clogged_for = 0.0;
            }
        }
    }
    let a = sc.arch.as_ref().unwrap();
    ClogRun {
        seed,
        outlet,
        arches: a.events.clone(),
        discharged: sc.log.discharged,
        t_end: sc.world.time,
        clogged_at_end: a.chain().is_some(),
    }
}

/// The clogging sweep over outlets and seeds, as markdown; runs two at a time.
pub fn clogging(
    outlets: &[Real],
    seeds: &[u64],
    n: usize,
    max_time: Real,
    restitution: Option<Real>,
    progress: bool,
) -> String {
    let jobs: Vec<(Real, u64)> = outlets
        .iter()
        .flat_map(|&o| seeds.iter().map(move |&s| (o, s)))
        .collect();
    let runs: Vec<ClogRun> = {
        use rayon::prelude::*;
        jobs.par_iter()
            .map(|&(o, s)| {
                let r = clog_run(o, n, s, max_time, 15.0, restitution);
                if progress {
                    eprintln!(
                        "  D = {o} m, seed {s}: {} arch(es), {} discharged, ended at {:.2} s{}",
                        r.arches.len(),
                        r.discharged,
                        r.t_end,
                        if r.clogged_at_end { " (clogged)" } else { "" }
                    );
                }
                r
            })
            .collect()
    };
    let mut s = format!(
        "# Clogging sweep (Fig. 7 silo: 15-degree hopper, 0.4 m wide, {n} beans of the paper's mix; damping: {})\n\nProduced by `siloflow bench clogging`. Each run discharges until {max_time} s, until the silo empties, or until an arch has held for 5 s. An arch: a contact chain spanning the outlet while no bean left for 1 s and those near the outlet are at rest.\n\n| D (m) | D / d_mean | seed | arches (t_formed s -> t_broken s) | clogged at the end | discharged | end (s) |\n|---|---|---|---|---|---|---|\n",
        restitution.map_or("Table 1 read as gamma (e ~ 0.99)".to_string(), |e| format!("restitution e = {e}"))
    );
    for r in &runs {
        let arches = if r.arches.is_empty() {
            "none".to_string()
        } else {
            r.arches
                .iter()
                .map(|e| match e.t_broken {
                    Some(b) => format!("{:.2} -> {:.2} ({} beans)", e.t_formed, b, e.n_particles),
                    None => format!("{:.2} -> held ({} beans)", e.t_formed, e.n_particles),
                })
                .collect::<Vec<_>>()
                .join("; ")
        };
        let _ = writeln!(
            s,
            "| {} | {:.1} | {} | {} | {} | {} | {:.2} |",
            r.outlet,
            r.outlet / 0.0068,
            r.seed,
            arches,
            r.clogged_at_end,
            r.discharged,
            r.t_end
        );
    }
    let _ = writeln!(s, "\n| D (m) | runs | clogged within {max_time} s | fraction | formation times of the first arch (s) |\n|---|---|---|---|---|");
    for &o in outlets {
        let rs: Vec<&ClogRun> = runs.iter().filter(|r| r.outlet == o).collect();
        let clog = rs.iter().filter(|r| r.clogged_at_end).count();
        let times: Vec<String> = rs
            .iter()
            .filter_map(|r| r.arches.first().map(|e| format!("{:.2}", e.t_formed)))
            .collect();
        let _ = writeln!(
            s,
            "| {o} | {} | {clog} | {:.2} | {} |",
            rs.len(),
            clog as Real / rs.len() as Real,
            if times.is_empty() {
                "-".into()
            } else {
                times.join(", ")
            }
        );
    }
    s
}
