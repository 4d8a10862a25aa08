//! The demo scenes' claims, each asserted against its analytic value on the shipped file
//! itself: `bounce.toml` and `bounce3d.toml` (rebound speed ratio e, heights falling by e^2),
//! `incline.toml` (rolling at 5/7 g sin(theta); a bean with backspin skids for the time
//! Coulomb friction takes to bring its contact point to rest, then rolls) and
//! `soybean_incline.toml` (a bean rests below the rolling-friction angle, tan(theta) = mu_r,
//! and rolls at 5/7 g (sin(theta) - mu_r cos(theta)) above it); `clog_teaching.toml` (some 60
//! beans run out, then an arch forms over the outlet within a second and holds);
//! `silo3d_constant.toml` (every discharged bean is put back at the top, over the whole
//! section), `silo3d_arching.toml`
//! (a dome within a second, that holds) and `silo3d_fill.toml` (beans delivered at its volume
//! rate).

extern crate siloflow2d as siloflow;

use siloflow::config::Scenario;
use siloflow::math::Real;
use siloflow::scene;

fn scene(file: &str) -> (Scenario, scene::Scene) {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(file);
    let scn = Scenario::from_path(&p).unwrap_or_else(|e| panic!("{file}: {e}"));
    let sc = scene::setup(&scn);
    (scn, sc)
}

/// Least-squares slope of y against x.
fn slope(pts: &[(Real, Real)]) -> Real {
    let n = pts.len() as Real;
    let mx = pts.iter().map(|p| p.0).sum::<Real>() / n;
    let my = pts.iter().map(|p| p.1).sum::<Real>() / n;
    let sxy: Real = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: Real = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    sxy / sxx
}

#[test]
fn bounce_rebounds_at_its_restitution_and_the_heights_fall_by_e_squared() {
    let (scn, mut sc) = scene("bounce.toml");
    let mut heights = Vec::new();
    while sc.world.time < scn.duration {
        sc.step();
        let p = &sc.world.particles;
        heights.push((p.radius[0], p.pos[0].y, p.vel[0].y));
    }
    assert_bounces(&heights);
}

#[test]
fn bounce3d_rebounds_at_its_restitution_and_the_heights_fall_by_e_squared() {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/bounce3d.toml");
    let scn = siloflow3d::config::Scenario::from_path(&p).expect("bounce3d.toml");
    let mut sc = siloflow3d::scene::setup(&scn);
    let mut heights = Vec::new();
    while sc.world.time < scn.duration {
        sc.step();
        let p = &sc.world.particles;
        heights.push((p.radius[0], p.pos[0].z, p.vel[0].z));
        // Straight down and up: no sideways drift, no spin.
        assert!(p.pos[0].x.abs() + p.pos[0].y.abs() < 1e-12 && p.omega[0].norm() < 1e-9);
    }
    assert_bounces(&heights);
}

/// A bean's (radius, height, vertical speed) per step, dropped from 0.1 m onto a floor at
/// height 0 with e = 0.5 (the files' restitution): each rebound's speed ratio is e, and the
/// apex heights fall by e^2.
fn assert_bounces(track: &[(Real, Real, Real)]) {
    let e = 0.5;
    let r = track[0].0;
    let (mut v_in, mut impacts, mut apexes) = (None, Vec::new(), Vec::new());
    let mut last_vy = 0.0;
    for &(_, y, vy) in track {
        if y < r && v_in.is_none() && vy < 0.0 {
            v_in = Some(-vy);
        }
        if y >= r && vy > 0.0 {
            if let Some(vi) = v_in.take() {
                impacts.push((vi, vy));
            }
        }
        if last_vy > 0.0 && vy <= 0.0 {
            apexes.push(y - r);
        }
        last_vy = vy;
    }
    // The analytic e holds for the spring-dashpot alone: gravity during the 0.2 ms contact and
    // the step (100 per contact) shift it by a few tenths of a per cent.
    assert!(impacts.len() >= 3, "{impacts:?}");
    for &(vi, vo) in &impacts[..3] {
        let ratio = vo / vi;
        assert!(
            (ratio - e).abs() < 0.01 * e,
            "rebound ratio {ratio}, e = {e}"
        );
    }
    assert!(apexes.len() >= 2, "{apexes:?}");
    let drop = 0.1 - r;
    let first = apexes[0] / drop;
    let second = apexes[1] / apexes[0];
    for q in [first, second] {
        assert!(
            (q - e * e).abs() < 0.02 * e * e,
            "height ratio {q}, e^2 = {}",
            e * e
        );
    }
}

#[test]
fn incline_rolls_at_five_sevenths_g_sin_theta_and_backspin_skids_then_rolls() {
    let (scn, mut sc) = scene("incline.toml");
    let slope_wall = &sc.world.walls.list[0];
    let t = slope_wall.direction();
    let sin_t = -t.y;
    let cos_t = t.x;
    let g = -scn.gravity.y;
    let mu = scn.pw.mu;
    let a_roll = 5.0 / 7.0 * g * sin_t;
    let r = sc.world.particles.radius[2];
    let slip0 = sc.world.particles.omega[2] * r;
    // Kinetic friction slows the contact point's slip at g (3.5 mu cos - sin) (I = 2/5 m r^2).
    let slip_rate = g * (3.5 * mu * cos_t - sin_t);
    let t_skid = slip0 / slip_rate;
    // Per bean: (time, speed down the slope, slip speed of the contact point).
    let mut track: Vec<Vec<(Real, Real, Real)>> = vec![Vec::new(); 3];
    let mut closest: Real = Real::INFINITY;
    while sc.world.time < scn.duration {
        sc.step();
        let p = &sc.world.particles;
        for (k, tr) in track.iter_mut().enumerate() {
            let i = p.id.iter().position(|&id| id as usize == k);
            let i = i.expect("no bean left");
            let u = p.vel[i].dot(&t);
            tr.push((sc.world.time, u, u + p.omega[i] * p.radius[i]));
        }
        for i in 0..p.len() {
            for j in 0..i {
                closest = closest.min((p.pos[i] - p.pos[j]).norm() - p.radius[i] - p.radius[j]);
            }
        }
    }
    assert!(closest > 0.0, "the beans met: gap {closest} m");
    let speed = |k: usize, from: Real, to: Real| -> Vec<(Real, Real)> {
        track[k]
            .iter()
            .filter(|s| s.0 >= from && s.0 <= to)
            .map(|s| (s.0, s.1))
            .collect()
    };
    for (k, tr) in track.iter().enumerate().take(2) {
        let a = slope(&speed(k, 0.05, scn.duration));
        assert!(
            (a - a_roll).abs() < 0.01 * a_roll,
            "bean {k}: a = {a}, 5/7 g sin = {a_roll}"
        );
        let worst_slip = tr
            .iter()
            .filter(|s| s.0 > 0.05)
            .map(|s| s.2.abs())
            .fold(0.0, Real::max);
        assert!(worst_slip < 1e-3, "bean {k} slips at {worst_slip} m/s");
    }
    // The backspun bean: its slip falls linearly at slip_rate to zero at t_skid, then it rolls.
    let rolls_from = track[2]
        .iter()
        .find(|s| s.2 < 0.01 * slip0)
        .map(|s| s.0)
        .expect("it never rolls");
    assert!(
        (rolls_from - t_skid).abs() < 0.05 * t_skid,
        "rolls from {rolls_from} s, Coulomb friction predicts {t_skid} s"
    );
    let slipping: Vec<(Real, Real)> = track[2]
        .iter()
        .filter(|s| s.0 > 0.1 * t_skid && s.0 < 0.9 * t_skid)
        .map(|s| (s.0, s.2))
        .collect();
    let rate = -slope(&slipping);
    assert!(
        (rate - slip_rate).abs() < 0.02 * slip_rate,
        "slip falls at {rate} m/s^2, predicted {slip_rate}"
    );
    let skid_accel = slope(&speed(2, 0.1 * t_skid, 0.9 * t_skid));
    let predicted = g * (sin_t - mu * cos_t);
    assert!(
        (skid_accel - predicted).abs() < 0.05 * predicted.abs().max(0.1),
        "skidding a = {skid_accel}, predicted {predicted}"
    );
    let a = slope(&speed(2, t_skid + 0.05, scn.duration));
    assert!(
        (a - a_roll).abs() < 0.01 * a_roll,
        "bean 2 rolls at {a}, 5/7 g sin = {a_roll}"
    );
}

#[test]
fn soybean_incline_one_bean_stays_below_the_rolling_friction_angle_one_rolls_above() {
    let (scn, mut sc) = scene("soybean_incline.toml");
    let mu_r = scn.pw.mu_r;
    assert_eq!(mu_r, 0.05, "the soybean material's rolling friction");
    let g = -scn.gravity.y;
    // Per bean: its slope's direction down, and (time, distance down it, speed down it, slip
    // speed of the contact point).
    let dirs: Vec<_> = sc.world.walls.list.iter().map(|w| w.direction()).collect();
    let tan = |k: usize| -dirs[k].y / dirs[k].x;
    assert!(tan(0) < mu_r && tan(1) > mu_r && tan(1) < 3.5 * scn.pw.mu);
    // (Bean k is the file's k-th body; the slots follow the spatial sort.)
    let slot = |p: &siloflow::engine::particles::Particles, k: usize| {
        p.id.iter().position(|&id| id as usize == k).unwrap()
    };
    let x0: Vec<_> = (0..2)
        .map(|k| sc.world.particles.pos[slot(&sc.world.particles, k)])
        .collect();
    let mut track: Vec<Vec<(Real, Real, Real, Real)>> = vec![Vec::new(); 2];
    while sc.world.time < scn.duration {
        sc.step();
        let p = &sc.world.particles;
        for (k, tr) in track.iter_mut().enumerate() {
            let i = slot(p, k);
            let u = p.vel[i].dot(&dirs[k]);
            tr.push((
                sc.world.time,
                (p.pos[i] - x0[k]).dot(&dirs[k]),
                u,
                u + p.omega[i] * p.radius[i],
            ));
        }
    }
    // The bean below the angle stays where it was put, once its contact has settled.
    let after = |k: usize, t0: Real| track[k].iter().filter(move |s| s.0 >= t0);
    // (Its contact settles in its first few milliseconds, the rolling spring creeping at its cap
    // while the normal force rings down; then it rocks in place.)
    let settled = after(0, 0.05).next().unwrap().1;
    let placed = track[0].iter().map(|s| s.1.abs()).fold(0.0, Real::max);
    let rocked = after(0, 0.05)
        .map(|s| (s.1 - settled).abs())
        .fold(0.0, Real::max);
    let fastest = after(0, 0.05).map(|s| s.2.abs()).fold(0.0, Real::max);
    assert!(
        placed < 2e-6 && rocked < 5e-7,
        "the bean on the 2-degree slope moved {placed} m from where it was put, {rocked} m after 0.05 s"
    );
    assert!(fastest < 1e-3, "and moves at up to {fastest} m/s");
    // The bean above it rolls, without slipping, at 5/7 g (sin - mu_r cos).
    let (s, c) = (-dirs[1].y, dirs[1].x);
    let a_roll = 5.0 / 7.0 * g * (s - mu_r * c);
    let a = slope(&after(1, 0.05).map(|s| (s.0, s.2)).collect::<Vec<_>>());
    assert!(
        (a - a_roll).abs() < 0.02 * a_roll,
        "the bean on the 4-degree slope rolls at {a} m/s^2, 5/7 g (sin - mu_r cos) = {a_roll}"
    );
    let worst_slip = after(1, 0.05).map(|s| s.3.abs()).fold(0.0, Real::max);
    assert!(worst_slip < 1e-3, "it slips at {worst_slip} m/s");
    // Without rolling friction it would roll at 5/7 g sin: the resistance is what holds the first.
    assert!(a < 0.5 * 5.0 / 7.0 * g * s);
}

/// A 2-D scene's summary over its own duration, on one thread, unrecorded.
fn run2d(scn: &Scenario) -> siloflow::io::summary::Summary {
    let (tx, rx) = crossbeam_channel::unbounded();
    drop(rx);
    let stop = std::sync::atomic::AtomicBool::new(false);
    let opts = scene::RunOptions {
        duration: None,
        threads: 1,
        stop: &stop,
        progress: false,
        max_overlap_ratio: 0.5,
    };
    scene::run(scn, &opts, &scene::StartFrom::default(), &tx).unwrap()
}

#[test]
fn clog_teaching_clogs_within_a_second_and_stays_clogged() {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/clog_teaching.toml");
    let scn = Scenario::from_path(&p).unwrap();
    let s = run2d(&scn);
    assert_eq!(s.status, "completed", "{:?}", s.stop_reason);
    let w = scn.silo.as_ref().unwrap().outlet_width;
    assert_eq!(s.arch_events.len(), 1, "one arch: {:?}", s.arch_events);
    let a = &s.arch_events[0];
    assert!(a.t_formed < 1.0, "the arch formed at {} s", a.t_formed);
    assert!(a.t_broken.is_none(), "and broke at {:?} s", a.t_broken);
    // The chain spans the outlet: at least three beans, centres at least half a width apart.
    assert!(
        a.n_particles >= 3 && a.span_m > 0.5 * w,
        "{} beans spanning {} m over a {w} m outlet",
        a.n_particles,
        a.span_m
    );
    assert!(
        (30..=120).contains(&s.discharged),
        "{} beans ran out before it clogged",
        s.discharged
    );
}

#[test]
fn a_clogged_run_stops_once_its_arch_has_held_stop_when_held_s() {
    // The teaching silo arches at 0.45 s; with `[arch] stop_when_held_s = 0.5` the run ends
    // at the first frame where the arch stands and has held 0.5 s (it is confirmed 1 s after
    // the last bean left, so at about 1.45 s), not at its 3 s.
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/clog_teaching.toml");
    let src = std::fs::read_to_string(p).unwrap();
    let src = src.replace("[view]", "[arch]\nstop_when_held_s = 0.5\n\n[view]");
    let scn = Scenario::from_str(&src, "held").unwrap();
    let s = run2d(&scn);
    assert_eq!(s.status, "completed");
    let why = s.stop_reason.unwrap_or_default();
    assert!(why.starts_with("clogged"), "{why}");
    let a = &s.arch_events[0];
    assert!(a.t_broken.is_none());
    assert!(
        s.sim_time_s >= a.t_formed + 0.5 && s.sim_time_s < 0.5 * scn.duration,
        "stopped at {} s, the arch formed at {} s",
        s.sim_time_s,
        a.t_formed
    );
}

#[test]
fn silo3d_constant_puts_every_discharged_bean_back() {
    let s = run3d("silo3d_constant.toml", Some(0.4));
    assert!(s.discharged > 100, "{} discharged in 0.4 s", s.discharged);
    // A bean that waits for room at the top is out of the silo for a moment.
    let waiting = s.discharged - s.reinserted;
    assert!(
        waiting <= 2,
        "{} put back of {}",
        s.reinserted,
        s.discharged
    );
    assert_eq!(s.particles_initial, 1000);
    assert_eq!(s.particles_final + waiting, 1000);
}

#[test]
fn silo3d_constant_puts_the_beans_back_over_the_whole_section() {
    // Re-entering beans are placed at random over the cylinder's disc near the top: the beans
    // still falling from there (above the fill) spread across it, rms y about R / 2 for a
    // uniform disc (they once all re-entered on the plane y = 0).
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/silo3d_constant.toml");
    let scn = siloflow3d::config::Scenario::from_path(&p).unwrap();
    let silo = scn.silo.clone().unwrap();
    let mut sc = siloflow3d::scene::setup(&scn);
    while sc.log.reinserted < 40 {
        sc.step();
        assert!(sc.world.time < 1.0, "{} put back by 1 s", sc.log.reinserted);
    }
    let top = silo.height - 0.05;
    let ys: Vec<Real> = (0..sc.world.particles.len())
        .filter(|&i| sc.world.particles.pos[i][2] > top)
        .map(|i| sc.world.particles.pos[i][1])
        .collect();
    let rms = (ys.iter().map(|y| y * y).sum::<Real>() / ys.len() as Real).sqrt();
    let r = silo.radius();
    assert!(ys.len() >= 10, "{} beans above {top} m", ys.len());
    assert!(
        rms > 0.3 * r && rms < 0.7 * r,
        "rms y {rms:.4} m of {} falling beans, R = {r} m",
        ys.len()
    );
}

/// A 3-D scene's summary after `duration` s (None: its own), on one thread, unrecorded.
fn run3d(file: &str, duration: Option<Real>) -> siloflow3d::io::summary::Summary {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(file);
    let scn = siloflow3d::config::Scenario::from_path(&p).unwrap();
    let (tx, rx) = crossbeam_channel::unbounded();
    drop(rx);
    let stop = std::sync::atomic::AtomicBool::new(false);
    let opts = siloflow3d::scene::RunOptions {
        duration,
        threads: 1,
        stop: &stop,
        progress: false,
        max_overlap_ratio: 0.5,
    };
    let start = siloflow3d::scene::StartFrom::default();
    let s = siloflow3d::scene::run(&scn, &opts, &start, &tx).unwrap();
    assert_eq!(s.status, "completed", "{file}: {:?}", s.stop_reason);
    s
}

#[test]
fn silo3d_arching_domes_within_a_second_and_holds() {
    let s = run3d("silo3d_arching.toml", None);
    assert_eq!(s.arch_events.len(), 1, "one dome: {:?}", s.arch_events);
    let a = &s.arch_events[0];
    assert!(a.t_formed < 1.0, "the dome formed at {} s", a.t_formed);
    assert!(a.t_broken.is_none(), "and broke at {:?} s", a.t_broken);
    // Resting beans spanning the 0.021 m hole: several, their centres wider apart than it.
    assert!(
        a.n_particles >= 3 && a.span_m > 0.021,
        "{} beans spanning {} m",
        a.n_particles,
        a.span_m
    );
    assert!(s.discharged < 100, "{} ran out first", s.discharged);
}

#[test]
fn silo3d_fill_delivers_beans_at_its_volume_rate() {
    let s = run3d("silo3d_fill.toml", Some(1.0));
    // 60 ml/s for 1 s; the beans' volumes (spheres), inserted while the owed volume covers one.
    let v = |d: Real| 4.0 / 3.0 * std::f64::consts::PI * (d / 2.0).powi(3);
    let (vs, vl) = (v(0.006), v(0.0075));
    let owed = 60e-6 * 1.0;
    // The count's bounds: all small (the most beans) or all large (the fewest), minus one.
    let (lo, hi) = ((owed / vl).floor() - 1.0, (owed / vs).ceil() + 1.0);
    let n = s.inserted as Real;
    assert!(lo <= n && n <= hi, "{n} beans in 1 s, expected {lo}..{hi}");
    // With the mix's mean volume (47 % small by count), within a few beans of Q t / v_mean.
    let mean = 0.47 * vs + 0.53 * vl;
    assert!(
        (n - owed / mean).abs() < 0.1 * owed / mean,
        "{n} beans against {} from the mean volume",
        owed / mean
    );
}
