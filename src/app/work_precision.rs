//! `siloflow bench work-precision`: error against run time, the classic work-precision
//! diagram, for each integrator and a ladder of time steps (t_c/dt on the shortest contact).
//!
//! - Analytic cases (restitution and contact time of a head-on collision, the rolling
//!   acceleration on an incline): the error is |value - exact| / |exact|.
//! - Silo cases (the beans discharged in 0.6 s and the mean hopper-wall pressure of a small silo,
//!   [`bench::discharge`]): a discharge is chaotic, so each case runs over several seeds, and the
//!   error is that of the seeds' mean against the mean of a velocity-Verlet reference at a 4x
//!   finer step on the same seeds. Each carries its error bar (one standard error of that
//!   difference, from the seed-to-seed scatter of both) and the spread: the seed-to-seed standard
//!   deviation of one reference run, relative, i.e. how far one realisation of the flow is from
//!   another. An error inside the spread cannot be told from the flow's chaos.
//!
//! The largest dt whose silo errors all stay inside the spread (at that dt and every finer one;
//! an error counts as inside when, less one standard error, it is at most the spread) is what `dt_s = "auto"` with `auto_accuracy = "spread"` uses
//! ([`crate::config::time_step::SPREAD_STEPS_PER_CONTACT`]).
//! Results: `work-precision.csv`, `.md` and `.png` (drawn by [`crate::app::figure::plot`]).

use crate::app::bench::{self, collision, discharge, incline};
use crate::app::figure::plot::{charts, Chart, Series};
use crate::integrate::Integrator;
use crate::math::Real;
use std::fmt::Write as _;
use std::time::Instant;

/// One measured case.
#[derive(Clone, Debug)]
pub struct Row {
    /// Integrator name.
    pub integrator: &'static str,
    /// Scene and quantity.
    pub case: &'static str,
    /// Time steps per shortest contact time.
    pub steps_per_tc: Real,
    /// Time step (s).
    pub dt: Real,
    /// Measured value (the seeds' mean for a silo case).
    pub value: Real,
    /// Reference value.
    pub reference: Real,
    /// Relative error |value - reference| / |reference| (NaN if it blew up).
    pub rel_error: Real,
    /// One standard error of `rel_error` from the seeds (0 for an analytic case).
    pub err_bar: Real,
    /// Seed-to-seed standard deviation of one reference run, relative (0 for an analytic
    /// case).
    pub spread: Real,
    /// Seeds run.
    pub seeds: usize,
    /// Wall-clock time of one run of the case (s), single-threaded.
    pub run_time_s: Real,
}

fn rel(v: Real, r: Real) -> Real {
    ((v - r) / r).abs()
}

/// Mean and sample standard deviation.
fn mean_sd(v: &[Real]) -> (Real, Real) {
    let n = v.len() as Real;
    let m = v.iter().sum::<Real>() / n;
    let var = v.iter().map(|x| (x - m).powi(2)).sum::<Real>() / (n - 1.0).max(1.0);
    (m, var.sqrt())
}

/// The silo discharge on every seed, the seeds run on parallel threads (one engine thread
/// each): per seed (discharged, pressure), and the mean wall time of one run; None if any
/// blew up.
fn over_seeds(integ: Integrator, dt: Real, seeds: &[u64]) -> Option<(Vec<(Real, Real)>, Real)> {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut out = Vec::new();
    let mut time = 0.0;
    for chunk in seeds.chunks(cores) {
        let runs: Vec<Option<((Real, Real), Real)>> = std::thread::scope(|s| {
            let hs: Vec<_> = chunk
                .iter()
                .map(|&seed| {
                    s.spawn(move || {
                        let t = Instant::now();
                        discharge(integ, dt, seed).map(|r| (r, t.elapsed().as_secs_f64()))
                    })
                })
                .collect();
            hs.into_iter().map(|h| h.join().ok().flatten()).collect()
        });
        for r in runs {
            let (v, t) = r?;
            out.push(v);
            time += t / seeds.len() as Real;
        }
    }
    Some((out, time))
}

/// Runs the benchmark; `quick` uses a shorter ladder and three seeds.
pub fn work_precision(quick: bool, progress: bool) -> Vec<Row> {
    let ladder: &[Real] = if quick {
        &[10.0, 27.0, 100.0]
    } else {
        &[10.0, 20.0, 27.0, 50.0, 100.0, 200.0, 400.0]
    };
    let mut rows = Vec::new();
    let analytic = |integrator, case, steps_per_tc, dt, value, reference, t: Real| Row {
        integrator,
        case,
        steps_per_tc,
        dt,
        value,
        reference,
        rel_error: rel(value, reference),
        err_bar: 0.0,
        spread: 0.0,
        seeds: 1,
        run_time_s: t,
    };
    for integ in Integrator::ALL {
        for &s in ladder {
            let t = Instant::now();
            let (res, tc, dt) = collision(integ, s);
            let el = t.elapsed().as_secs_f64();
            let (e, tcm) = res.unwrap_or((Real::NAN, Real::NAN));
            let name = integ.name();
            rows.push(analytic(name, CASE_E, s, dt, e, 0.5, el));
            rows.push(analytic(name, CASE_TC, s, dt, tcm, tc, el));
            let t = Instant::now();
            let (acc, dt) = incline(integ, s);
            let exact = 5.0 / 7.0 * 9.81 * 20f64.to_radians().sin();
            let a = acc.unwrap_or(Real::NAN);
            let el = t.elapsed().as_secs_f64();
            rows.push(analytic(name, CASE_ROLL, s, dt, a, exact, el));
        }
        if progress {
            eprintln!("  {}: analytic cases done", integ.name());
        }
    }
    rows.extend(silo_rows(quick, progress));
    rows
}

const CASE_E: &str = "collision restitution (analytic e = 0.5)";
const CASE_TC: &str = "collision contact time (analytic)";
const CASE_ROLL: &str = "incline rolling acceleration (analytic 5/7 g sin)";
const CASE_COUNT: &str = "silo beans discharged in 0.6 s (ref: 4x finer dt, same seeds)";
const CASE_PRESSURE: &str = "silo mean hopper normal pressure (ref: 4x finer dt, same seeds)";

/// The silo cases: every integrator on the silo ladder, over the seeds.
fn silo_rows(quick: bool, progress: bool) -> Vec<Row> {
    let tc_min = bench::silo_min_contact_time();
    let ladder: &[Real] = if quick {
        &[10.0, 27.0]
    } else {
        &[5.0, 7.0, 10.0, 14.0, 20.0, 27.0, 40.0, 54.0]
    };
    let seeds: Vec<u64> = if quick {
        (1..=3).collect()
    } else {
        (1..=6).collect()
    };
    let finest = ladder.iter().cloned().fold(0.0, Real::max);
    let dt_ref = tc_min / finest / 4.0;
    let (refs, _) = over_seeds(Integrator::VelocityVerlet, dt_ref, &seeds).expect("reference run");
    let (ref_n, ref_p): (Vec<Real>, Vec<Real>) = refs.into_iter().unzip();
    let (rn, rp) = (mean_sd(&ref_n), mean_sd(&ref_p));
    let root_n = (seeds.len() as Real).sqrt();
    if progress {
        eprintln!(
            "  silo reference at t_c/dt = {} (dt = {dt_ref:.3e} s), {} seeds: {:.1} +- {:.1} beans, {:.1} +- {:.1} Pa",
            finest * 4.0,
            seeds.len(),
            rn.0,
            rn.1,
            rp.0,
            rp.1
        );
    }
    let mut rows = Vec::new();
    for integ in Integrator::ALL {
        for &s in ladder {
            let dt = tc_min / s;
            let res = over_seeds(integ, dt, &seeds);
            let t = res.as_ref().map_or(0.0, |r| r.1);
            for (case, pick, (rm, rsd)) in [(CASE_COUNT, 0, rn), (CASE_PRESSURE, 1, rp)] {
                let (m, sd) = match &res {
                    Some((v, _)) => {
                        let x: Vec<Real> = v
                            .iter()
                            .map(|p| if pick == 0 { p.0 } else { p.1 })
                            .collect();
                        mean_sd(&x)
                    }
                    None => (Real::NAN, Real::NAN),
                };
                rows.push(Row {
                    integrator: integ.name(),
                    case,
                    steps_per_tc: s,
                    dt,
                    value: m,
                    reference: rm,
                    rel_error: rel(m, rm),
                    err_bar: (sd * sd + rsd * rsd).sqrt() / root_n / rm.abs(),
                    spread: rsd / rm.abs(),
                    seeds: seeds.len(),
                    run_time_s: t,
                });
            }
        }
        if progress {
            eprintln!("  {}: silo cases done", integ.name());
        }
    }
    rows
}

/// Whether a silo case's error cannot be told from the flow's chaos: its error, one standard
/// error lower (the seeds' means are themselves chaotic), is inside the spread of one run.
pub fn inside_spread(r: &Row) -> bool {
    r.rel_error - r.err_bar <= r.spread
}

/// Per integrator, the smallest t_c/dt of the silo ladder from which on (it and every finer
/// step) both silo errors stay inside the spread; None if not even the finest does.
pub fn largest_dt_within_spread(rows: &[Row]) -> Vec<(&'static str, Option<Real>)> {
    let mut out = Vec::new();
    for integ in Integrator::ALL {
        let name = integ.name();
        let silo: Vec<&Row> = rows
            .iter()
            .filter(|r| r.integrator == name && (r.case == CASE_COUNT || r.case == CASE_PRESSURE))
            .collect();
        let mut steps: Vec<Real> = silo.iter().map(|r| r.steps_per_tc).collect();
        steps.sort_by(|a, b| b.total_cmp(a));
        steps.dedup();
        let mut best = None;
        for s in steps {
            let inside = silo
                .iter()
                .filter(|r| r.steps_per_tc == s)
                .all(|r| inside_spread(r));
            if !inside {
                break;
            }
            best = Some(s);
        }
        out.push((name, best));
    }
    out
}

/// CSV of the rows.
pub fn to_csv(rows: &[Row]) -> String {
    let mut s = String::from(
        "integrator,case,steps_per_tc,dt_s,value,reference,rel_error,err_bar,spread,seeds,run_time_s\n",
    );
    for r in rows {
        let _ = writeln!(
            s,
            "{},\"{}\",{},{:e},{},{},{},{},{},{},{:.4}",
            r.integrator,
            r.case,
            r.steps_per_tc,
            r.dt,
            r.value,
            r.reference,
            r.rel_error,
            r.err_bar,
            r.spread,
            r.seeds,
            r.run_time_s
        );
    }
    s
}

/// Markdown: the largest dt within the spread, then one table per case.
pub fn to_markdown(rows: &[Row], header: &str) -> String {
    let mut s = format!("# Work-precision benchmark\n\n{header}\n");
    let tc_min = bench::silo_min_contact_time();
    let _ = writeln!(
        s,
        "\n## The largest dt inside the seed-to-seed spread\n\nThe smallest t_c/dt (shortest contact t_c = {tc_min:.4e} s; the paper's dt 5.2711e-6 s is t_c/{:.1}) from which on both silo errors stay inside the spread of one run (the error less one standard error at most the spread):\n\n| integrator | t_c/dt | dt (s) |\n|---|---|---|",
        tc_min / 5.2711e-6
    );
    for (name, best) in largest_dt_within_spread(rows) {
        let _ = match best {
            Some(n) => writeln!(s, "| {name} | {n} | {:.3e} |", tc_min / n),
            None => writeln!(s, "| {name} | none on the ladder | - |"),
        };
    }
    let mut cases: Vec<&str> = rows.iter().map(|r| r.case).collect();
    cases.sort();
    cases.dedup();
    for c in cases {
        let _ = writeln!(s, "\n## {c}\n\n| integrator | t_c/dt | dt (s) | value | reference | rel. error | +- (1 s.e.) | spread of one run | seeds | run time (s) |\n|---|---|---|---|---|---|---|---|---|---|");
        for r in rows.iter().filter(|r| r.case == c) {
            let err = if r.rel_error.is_nan() {
                "blew up".to_string()
            } else {
                format!("{:.2e}", r.rel_error)
            };
            let _ = writeln!(
                s,
                "| {} | {} | {:.3e} | {:.5e} | {:.5e} | {} | {:.1e} | {:.1e} | {} | {:.3} |",
                r.integrator,
                r.steps_per_tc,
                r.dt,
                r.value,
                r.reference,
                err,
                r.err_bar,
                r.spread,
                r.seeds,
                r.run_time_s
            );
        }
    }
    s
}

/// The work-precision diagram: per case, the relative error against the run time on log-log
/// axes, a line per integrator where it did not blow up, with the silo cases' error bars and
/// each silo case's spread of one run as a line of its own.
pub fn plot(rows: &[Row], title: &str) -> Result<crate::app::figure::draw::Canvas, String> {
    let mut cases: Vec<&str> = rows.iter().map(|r| r.case).collect();
    cases.sort();
    cases.dedup();
    let mut list = Vec::new();
    for c in cases {
        let mut series = Vec::new();
        for (k, integ) in Integrator::ALL.iter().enumerate() {
            let mut pts: Vec<&Row> = rows
                .iter()
                .filter(|r| r.case == c && r.integrator == integ.name() && r.rel_error.is_finite())
                .collect();
            // In the ladder's order: a zig-zag in x is the timing's noise.
            pts.sort_by(|a, b| a.steps_per_tc.total_cmp(&b.steps_per_tc));
            if pts.is_empty() {
                continue;
            }
            let bars = if pts.iter().any(|r| r.err_bar > 0.0) {
                pts.iter().map(|r| r.err_bar).collect()
            } else {
                Vec::new()
            };
            series.push(Series {
                label: integ.name().to_string(),
                points: pts
                    .iter()
                    .map(|r| (r.run_time_s.max(1e-6), r.rel_error))
                    .collect(),
                colour: k,
                bars,
            });
        }
        let spread = rows.iter().find(|r| r.case == c).map_or(0.0, |r| r.spread);
        if spread > 0.0 {
            let t: Vec<Real> = rows
                .iter()
                .filter(|r| r.case == c && r.run_time_s > 0.0)
                .map(|r| r.run_time_s)
                .collect();
            let (lo, hi) = t
                .iter()
                .fold((Real::MAX, 0.0 as Real), |(a, b), &x| (a.min(x), b.max(x)));
            series.push(Series {
                label: "spread of one run (seeds)".into(),
                points: vec![(lo, spread), (hi, spread)],
                colour: 4,
                bars: Vec::new(),
            });
        }
        list.push(Chart {
            caption: c.to_string(),
            x_desc: "run time of one case (s)".into(),
            y_desc: "relative error".into(),
            series,
            log_axes: true,
        });
    }
    charts((1800, 1100), title, &list)
}
