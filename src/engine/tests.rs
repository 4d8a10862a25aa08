//! Tests of the step schedules: every fast path gives the plain step bit for bit.

use super::*;
use crate::contact::Damping;
use crate::engine::sums::sum_bands;
use crate::math::ang_zero;
use crate::pairs::kernel::PAIR_PARTS;
use crate::walls::Wall;

/// The pair kernel tests' jammed pile with random velocities and spins, on one thread.
fn pile_world() -> World {
    let (p, _) = crate::pairs::kernel::tests::pile();
    let law = ContactLaw {
        kn: 2.8322e4,
        ks: 2.574e4,
        mu: 0.33,
        mu_r: 0.0,
        damping: Damping::Gamma(8250.0),
    };
    let mut w = World::new(
        p,
        Walls::default(),
        law,
        law,
        Vector::new(0.0, -9.81),
        5.2711e-6,
        Integrator::VelocityVerlet,
        0.0018,
    );
    w.parallel_min_particles = 0;
    w
}

/// Leaving each step's last pass (forces added up, second half-kick) to the next
/// kick-drift changes nothing: bit for bit
/// the run of plain steps, through rebuilds, a change of dt and of gravity, a removal, an
/// added particle (which has no pass due) and on two threads; while a pass is due the
/// velocities are the half-step ones, and `complete_kick` makes them the final ones.
/// The pile on a floor and against a side wall (wall contacts, with a shared corner).
fn walled_pile() -> World {
    let mut w = pile_world();
    let (lo, hi) = w.particles.pos.iter().fold(
        (
            Vector::repeat(Real::INFINITY),
            Vector::repeat(-Real::INFINITY),
        ),
        |(lo, hi), x| (lo.inf(x), hi.sup(x)),
    );
    let corner = lo - Vector::repeat(0.002);
    let floor = Vector::new(hi.x + 0.01, corner.y);
    let top = Vector::new(corner.x, hi.y + 0.01);
    w.walls
        .push(crate::walls::Wall::new("floor", corner, floor));
    w.walls.push(crate::walls::Wall::new("side", corner, top));
    w.record_wall_forces = true;
    w
}

/// A change to the world at some steps of the runs compared below: dt, gravity, a removal
/// and an added particle (which has no pass due).
fn change_at(w: &mut World, s: u64) {
    match s {
        100 => w.dt *= 0.8,
        150 => w.gravity = Vector::new(1.0, -9.0),
        200 => w.remove_particle(17),
        250 => {
            w.particles.push(
                &crate::engine::particles::ParticleInit {
                    radius: 0.003,
                    pos: Vector::new(0.1, 0.4),
                    vel: Vector::new(0.5, -1.0),
                    omega: 3.0,
                    class: 0,
                },
                1033.0,
                crate::engine::particles::MassModel::Sphere,
            );
            w.mark_changed();
        }
        _ => {}
    }
}

/// Steps run in one job each ([`World::run_deferring`]) give the run of single steps
/// bit for bit, on 2 and 3 threads, also with every part made ahead where it can be,
/// through rebuilds and the changes of `change_at` between jobs; a job stops after the
/// step whose lowest centre is below the height asked for.
#[test]
fn steps_in_one_job_give_the_single_steps_bit_for_bit() {
    // Jobs of up to `k` steps between the changes, each run of them ended by a plain step;
    // with `k` = 1 every step is a single one.
    let run = |k: u64, threads: usize, ahead: bool| -> (String, usize) {
        let mut w = walled_pile();
        w.set_threads(threads);
        w.always_ahead = ahead;
        let mut long_jobs = 0;
        let mut s = 0;
        for end in [100, 150, 200, 250, 320, 400] {
            change_at(&mut w, s);
            while s + 1 < end {
                let made = w.run_deferring(k.min(end - 1 - s), Real::NEG_INFINITY);
                assert!(made >= 1 && made <= k.max(1) + 1);
                long_jobs += (made > 1) as usize;
                s += made;
            }
            w.step();
            s += 1;
        }
        assert_eq!(w.steps, 400);
        assert!(w.nl.builds > 3, "{} builds", w.nl.builds);
        (
            serde_json::to_string(&w.export()).expect("a state"),
            long_jobs,
        )
    };
    let (single, _) = run(1, 1, false);
    for (threads, ahead) in [(2, false), (3, false), (3, true)] {
        let (batched, jobs) = run(37, threads, ahead);
        assert!(
            jobs > 5,
            "{jobs} jobs of several steps on {threads} threads"
        );
        assert!(
            batched == single,
            "steps in one job, {threads} threads, ahead {ahead}"
        );
    }
    // The pile falling freely, its lowest centre going down by steps of 0.02 mm: single
    // steps until it is below each, and jobs of up to `k` steps asked to stop there, stop
    // at the same steps (at any step of a job, the first included).
    let lowest = |w: &World| {
        w.particles
            .pos
            .iter()
            .fold(Real::INFINITY, |a, x| a.min(x.y))
    };
    let mut w = pile_world();
    let stops: Vec<Real> = (1..=12).map(|i| lowest(&w) - 2e-5 * i as Real).collect();
    let mut a = w.clone();
    let mut below = Vec::new();
    for &stop in &stops {
        while lowest(&a) >= stop {
            a.step_deferring_kick();
        }
        below.push(a.steps);
    }
    assert!(below[0] > 5 && below[11] < 400, "{below:?}");
    w.set_threads(2);
    let mut jobs = 0;
    for (k, (&stop, &at)) in stops.iter().zip(&below).enumerate() {
        while lowest(&w) >= stop {
            w.run_deferring(2 + k as u64 % 3, stop);
            jobs += 1;
        }
        assert_eq!(w.steps, at, "stopped after the step below {stop}");
    }
    assert!(jobs < w.steps, "{jobs} jobs for {} steps", w.steps);
}

/// The wall masks made from the kept distances ([`World::update_wall_mask`]) are those
/// computed anew at every rebuild, as the pile settles on its floor, after a wall moved
/// and after a particle was put elsewhere by hand; and most particles skip the walls.
#[test]
fn wall_masks_from_kept_distances_are_the_masks_computed_anew() {
    let mut w = walled_pile();
    w.set_threads(2);
    let (mut builds, mut checked, mut skipped) = (0, 0, 0);
    for s in 0..900 {
        if s == 400 {
            // The side wall 1 mm out.
            let (a, b) = (w.walls.list[1].vertex(0), w.walls.list[1].vertex(1));
            let out = Vector::new(0.001, 0.0);
            w.walls.list[1] = Wall::new("side", a.unwrap() - out, b.unwrap() - out);
        }
        if s == 600 {
            // A particle from the middle of the pile to just above the floor's middle.
            let f = &w.walls.list[0];
            let (a, b) = (f.vertex(0).unwrap(), f.vertex(1).unwrap());
            w.particles.pos[800] = (a + b) * 0.5 + Vector::new(0.0, 0.0035);
            w.mark_changed();
        }
        w.step();
        if w.nl.builds == builds {
            continue;
        }
        builds = w.nl.builds;
        let p = &w.particles;
        skipped += (0..p.len())
            .filter(|&i| w.wall_refs[p.id[i] as usize].x != p.pos_at_build[i])
            .count();
        let mut fresh = w.clone();
        fresh.wall_refs.clear();
        fresh.update_wall_mask();
        assert!(fresh.wall_mask == w.wall_mask, "masks at step {s}");
        assert!(fresh.wall_candidates == w.wall_candidates);
        assert!(fresh.particles.wall_springs == w.particles.wall_springs);
        checked += 1;
    }
    assert!(checked > 5, "{checked} rebuilds");
    assert!(
        skipped > checked * 1000,
        "{skipped} masks skipped in {checked} rebuilds"
    );
}

#[test]
fn deferred_kicks_give_the_plain_run_bit_for_bit() {
    let walled = walled_pile;
    let run = |defer: bool, threads: usize| -> String {
        let mut w = walled();
        w.set_threads(threads);
        // Three threads: every pair part made ahead of the rebuild decision where it can
        // be (undone at each rebuild), see `kick_drift_and_pairs`.
        w.always_ahead = threads == 3;
        let mut contacts = 0;
        for s in 0..400 {
            change_at(&mut w, s);
            if defer && s % 7 != 3 {
                w.step_deferring_kick();
            } else {
                w.step();
            }
            contacts += w
                .wall_force_records()
                .filter(|r| r[0].wall != u32::MAX)
                .count();
        }
        assert!(w.nl.builds > 3, "{} builds", w.nl.builds);
        assert!(contacts > 2000, "{contacts} wall contacts in the run");
        serde_json::to_string(&w.export()).expect("a state")
    };
    let plain = run(false, 1);
    assert!(run(true, 1) == plain, "deferred kicks, one thread");
    assert!(run(true, 2) == plain, "deferred kicks, two threads");
    assert!(
        run(true, 3) == plain,
        "deferred kicks, parts made ahead, three threads"
    );
    // A pass due: half-step velocities, forces not added up, until it is made.
    let mut a = walled();
    for _ in 0..5 {
        a.step();
    }
    let mut b = a.clone();
    a.step();
    b.step_deferring_kick();
    assert!(b.kick_pending() && !a.kick_pending());
    assert!(a.particles.vel != b.particles.vel && a.particles.force != b.particles.force);
    assert!(a.particles.pos == b.particles.pos);
    // The state saved meanwhile is the one after the plain step.
    let saved = |w: &World| serde_json::to_string(&w.export()).expect("a state");
    assert!(saved(&b) == saved(&a), "a state saved with the pass due");
    // The particle loop called with a pass due makes that pass.
    let mut c = b.clone();
    c.particle_loop(false);
    assert!(!c.kick_pending() && saved(&c) == saved(&a));
    assert!(a.particles.force == c.particles.force && a.particles.vel == c.particles.vel);
    b.complete_kick();
    assert!(!b.kick_pending());
    assert!(a.particles.vel == b.particles.vel && a.particles.omega == b.particles.omega);
    assert!(a.particles.force == b.particles.force && a.particles.torque == b.particles.torque);
}

/// Where the team's threads cut the pair parts and the particles ([`Balance`]) changes no
/// result: a run on two and three threads whose cuts move every few steps (a thread with
/// no part, with all of them, in between) is bit for bit the run on one thread.
///
/// Also with fewer pairs than parts (the empty parts' bands start at slot 0).
#[test]
fn the_cut_among_the_threads_changes_nothing() {
    let w_pairs = |make: &dyn Fn() -> World| {
        let mut w = make();
        w.rebuild();
        w.nl.len()
    };
    // The pile spread on a grid of 3 cm, but for a chain of six touching beans above it (in
    // the last slots: the empty parts' bands start at 0, below the others').
    let sparse = || {
        let mut w = pile_world();
        for (i, x) in w.particles.pos.iter_mut().enumerate() {
            *x = match i {
                0..6 => Vector::new(0.005 * i as Real, 1.0),
                _ => Vector::new(0.03 * (i % 40) as Real, 0.03 * (i / 40) as Real),
            };
        }
        w
    };
    // (The state, and the steps with fewer pairs than parts, but some.)
    let run = |make: &dyn Fn() -> World, threads: usize| -> (String, usize) {
        let mut w = make();
        w.set_threads(threads);
        let mut few = 0;
        for s in 0..300 {
            if threads > 1 && s % 5 == 0 {
                w.size_balance();
                let k = (s / 5) % (PAIR_PARTS + 1);
                let cut: Vec<usize> = match threads {
                    2 => vec![0, k, PAIR_PARTS],
                    _ => vec![0, k / 2, k, PAIR_PARTS],
                };
                w.balance.set_cut(&cut);
            }
            if s % 3 == 0 {
                w.step();
            } else {
                w.step_deferring_kick();
            }
            few += (1..PAIR_PARTS).contains(&w.nl.len()) as usize;
        }
        assert!(w.nl.builds > 1, "{} builds", w.nl.builds);
        (serde_json::to_string(&w.export()).expect("a state"), few)
    };
    let (one, few) = run(&pile_world, 1);
    assert!(few == 0 && w_pairs(&pile_world) > 100 * PAIR_PARTS);
    assert!(run(&pile_world, 2).0 == one, "two threads, moving cuts");
    assert!(run(&pile_world, 3).0 == one, "three threads, moving cuts");
    let (one, few) = run(&sparse, 1);
    assert!(few > 100, "{few} steps with fewer pairs than parts");
    assert!(run(&sparse, 2).0 == one, "two threads, few pairs");
    assert!(run(&sparse, 3).0 == one, "three threads, few pairs");
}

/// `acc_zero` holds only while every pair sum is zero (the pair loop then skips zeroing its
/// bands), whatever the order of steps, deferred steps, lone pair loops and rebuilds: the
/// run is bit for bit the one whose pair loop always zeroes its bands first.
#[test]
fn the_sums_are_zero_whenever_they_are_said_to_be() {
    let (mut w, mut always) = (pile_world(), pile_world());
    w.set_threads(2);
    always.always_zero_bands = true;
    let mut zero_seen = 0;
    for s in 0..200 {
        for w in [&mut w, &mut always] {
            match s % 10 {
                0 | 4 | 7 => {
                    w.step();
                }
                1 | 2 | 8 => {
                    w.step_deferring_kick();
                }
                3 => {
                    w.pair_forces();
                    w.pair_forces();
                }
                5 => {
                    w.rebuild();
                }
                6 => {
                    w.pair_forces();
                    w.rebuild();
                }
                _ => w.complete_kick(),
            }
        }
        assert!(
            !w.acc_zero || w.acc.iter().all(|s| *s == PairSum::zero()),
            "op {s}"
        );
        let saved = |w: &World| serde_json::to_string(&w.export()).expect("a state");
        assert!(saved(&w) == saved(&always), "op {s}");
        zero_seen += w.acc_zero as usize;
    }
    assert!(zero_seen > 20, "{zero_seen}");
}

/// The list as stored (per part of the pair loop, its near pairs, then its far ones) gives
/// bit for bit the forces, torques and springs of the same list in plain CSR order while no
/// far pair touches: the far pairs' exact zeros change no sum.
#[test]
fn near_first_storage_sums_like_the_csr_order() {
    let mut w = pile_world();
    w.rebuild();
    let csr = w.nl.export();
    let m = csr.first.len();
    let stored: Vec<usize> = (0..m)
        .map(|c| {
            let (a, b) = (csr.first[c] as usize, csr.second[c] as usize);
            w.nl.pair_index(a, b).expect("every CSR pair is stored")
        })
        .collect();
    // Springs by pair, large enough that some contacts slip.
    for (c, &k) in stored.iter().enumerate() {
        w.nl.spring[k] = (c as Real * 0.37).sin() * 1e-4;
    }
    // The stored order: within each part near pairs first, far ones after, and some far.
    let p = &w.particles;
    let far_gap = crate::pairs::grid::FAR_GAP_OF_SKIN * w.nl.skin;
    let far_at = |k: usize| {
        let (i, j) = (w.nl.first[k] as usize, w.nl.second[k] as usize);
        let gap = (p.pos[i] - p.pos[j]).norm() - p.radius[i] - p.radius[j];
        let far = crate::pairs::grid::is_far(&p.pos, &p.radius, i, j, far_gap);
        // The squared test agrees with the gap (up to rounding at the threshold).
        assert!(far == (gap >= far_gap) || (gap - far_gap).abs() < 1e-12);
        far
    };
    let mut far = 0;
    for q in 0..PAIR_PARTS {
        let r = q * m / PAIR_PARTS..(q + 1) * m / PAIR_PARTS;
        let is_far: Vec<bool> = r.clone().map(far_at).collect();
        assert!(is_far.windows(2).all(|f| f[0] <= f[1]), "part {q}");
        far += is_far.iter().filter(|&&f| f).count();
    }
    assert!(far * 10 > m, "{far} far pairs of {m}");
    // The same list in CSR order, with the same springs.
    let mut plain = w.clone();
    plain.nl.first = csr.first.clone();
    plain.nl.second = csr.second.clone();
    plain.nl.spring = stored.iter().map(|&k| w.nl.spring[k]).collect();
    plain.pairs_prepared_for = None;
    for w in [&mut w, &mut plain] {
        for _ in 0..3 {
            w.pair_forces();
            w.particle_loop(false);
        }
    }
    let bits = |v: &[Vector]| {
        v.iter()
            .map(|f| (f.x.to_bits(), f.y.to_bits()))
            .collect::<Vec<_>>()
    };
    assert_eq!(bits(&w.particles.force), bits(&plain.particles.force));
    let tbits = |v: &[Real]| v.iter().map(|t| t.to_bits()).collect::<Vec<_>>();
    assert_eq!(tbits(&w.particles.torque), tbits(&plain.particles.torque));
    for (c, &k) in stored.iter().enumerate() {
        assert_eq!(
            w.nl.spring[k].to_bits(),
            plain.nl.spring[c].to_bits(),
            "pair {c}"
        );
    }
    assert!(w.particles.force.iter().any(|f| *f != Vector::zeros()));
}

/// `sum_bands` gives, bit for bit, what adding the parts' bands one after another into
/// zeroed sums gives, for slots covered by no band, one, two and more (with negative
/// zeros among the values, where 0 + x and x differ).
#[test]
fn band_sums_equal_band_by_band_addition() {
    let n = 300;
    let mut rng = crate::math::rng::Rng::new(7);
    let mut acc = vec![PairSum::zero(); PAIR_PARTS * n];
    for (k, s) in acc.iter_mut().enumerate() {
        let mut v = || match k % 7 {
            0 => -0.0,
            _ => rng.uniform() - 0.5,
        };
        s.f = Vector::new(v(), v());
        s.t = v();
    }
    // Overlapping bands, one empty, gaps between some, one spanning three others.
    let bands = [
        0..40,
        30..90,
        85..85,
        100..160,
        150..220,
        155..230,
        120..260,
        270..290,
    ];
    for r in [0..n, 0..64, 64..300, 17..151, 150..151, 290..300] {
        let (mut fo, mut to) = (vec![Vector::zeros(); r.len()], vec![ang_zero(); r.len()]);
        let view = SharedMut::new(&mut acc);
        // SAFETY: nothing else touches `acc` meanwhile.
        unsafe { sum_bands(&view, n, &bands, r.clone(), &mut fo, &mut to, false) };
        // Consuming them gives the same sums and leaves the bands read zero.
        let mut eaten = acc.clone();
        let (mut fo2, mut to2) = (fo.clone(), to.clone());
        let view = SharedMut::new(&mut eaten);
        // SAFETY: nothing else touches `eaten` meanwhile.
        unsafe { sum_bands(&view, n, &bands, r.clone(), &mut fo2, &mut to2, true) };
        assert!(fo2 == fo && to2 == to);
        for (q, b) in bands.iter().enumerate() {
            for k in b.start.max(r.start)..b.end.min(r.end) {
                assert!(eaten[q * n + k] == PairSum::zero(), "part {q}, slot {k}");
            }
        }
        for (m, i) in r.clone().enumerate() {
            let (mut f, mut t) = (Vector::zeros(), ang_zero());
            for (q, b) in bands.iter().enumerate() {
                if b.contains(&i) {
                    f += acc[q * n + i].f;
                    t += acc[q * n + i].t;
                }
            }
            let same = |a: Real, b: Real| a.to_bits() == b.to_bits();
            assert!(
                same(fo[m].x, f.x) && same(fo[m].y, f.y) && same(to[m], t),
                "slot {i} of {r:?}"
            );
        }
    }
    // Slots covered by three bands exist (the general case is exercised).
    assert!((0..n).any(|i| bands.iter().filter(|b| b.contains(&i)).count() == 3));
}
