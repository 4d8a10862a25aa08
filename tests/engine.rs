//! Engine properties: the grid finds exactly the brute-force pairs; results are bitwise the
//! same on 1 and 2 threads; contact history survives rebuilds and compaction.

extern crate siloflow2d as siloflow;

use siloflow::config::Scenario;
use siloflow::engine::World;
use siloflow::pairs::grid::{brute_force_pairs, NeighbourList};
use siloflow::scene;

const SCENE: &str = r#"
[time]
dt_s = 5.2711e-6
duration_s = 0.0
[silo]
width_m = 0.2
height_m = 0.6
hopper_angle_deg = 30
outlet_width_m = 0.04
[particles]
density_kg_m3 = 1033
seed = 7
classes = [{ diameter_m = 0.006, count = 300 }, { diameter_m = 0.0075, count = 300 }]
[particles.fill]
method = "lattice"
settle_s = 0.02
settle_damping = { restitution = 0.2 }
[materials.particle_particle]
damping = { restitution = 0.5 }
[materials.particle_wall]
damping = { restitution = 0.5 }
"#;

fn settled_world(steps: usize, threads: usize) -> World {
    let scn = Scenario::from_str(SCENE, "engine").unwrap();
    let mut scene = scene::setup(&scn);
    // 600 beans: below the size at which the step goes parallel by default; these tests are
    // about the team's results, so it always shares the loops here.
    scene.world.parallel_min_particles = 0;
    scene.world.set_threads(threads);
    for _ in 0..steps {
        scene.step();
    }
    scene.world
}

#[test]
fn grid_finds_exactly_the_brute_force_pairs() {
    let mut w = settled_world(3000, 1);
    let skin = w.nl.skin;
    let mut nl = NeighbourList::new(skin);
    nl.save_history(&w.particles);
    nl.build(&mut w.particles);
    let mut got: Vec<(u32, u32)> = (0..nl.len()).map(|k| (nl.first[k], nl.second[k])).collect();
    got.sort();
    let want = brute_force_pairs(&w.particles, skin);
    assert!(!want.is_empty());
    assert_eq!(got, want);
}

#[test]
fn one_and_two_threads_give_bitwise_identical_results() {
    let run = |threads| settled_world(15000, threads);
    let (a, b) = (run(1), run(2));
    assert!(a.contact_count() > 100, "the pile should be in contact");
    assert_eq!(a.particles.id, b.particles.id);
    for i in 0..a.particles.len() {
        assert_eq!(a.particles.pos[i], b.particles.pos[i], "particle {i}");
        assert_eq!(a.particles.vel[i], b.particles.vel[i]);
        assert_eq!(a.particles.omega[i], b.particles.omega[i]);
    }
}

#[test]
fn contact_springs_survive_a_rebuild_keyed_by_ids() {
    let mut w = settled_world(15000, 1);
    let before: Vec<(u32, u32, _)> = (0..w.nl.len())
        .filter(|&k| w.nl.spring[k] != siloflow::math::TANGENT_ZERO)
        .map(|k| {
            let (i, j) = (w.nl.first[k] as usize, w.nl.second[k] as usize);
            (w.particles.id[i], w.particles.id[j], w.nl.spring[k])
        })
        .collect();
    assert!(!before.is_empty());
    // Remove one particle so slots shift, then rebuild.
    let removed_id = w.particles.id[0];
    w.remove_particle(0);
    w.rebuild();
    let mut found = 0;
    for (a, b, s) in before
        .iter()
        .filter(|(a, b, _)| *a != removed_id && *b != removed_id)
    {
        let (ia, ib) = (w.nl.slot_of(*a).unwrap(), w.nl.slot_of(*b).unwrap());
        let (lo, hi, s) = if ia < ib {
            (ia, ib, *s)
        } else {
            (ib, ia, siloflow::math::tangent_reversed(*s))
        };
        let k =
            w.nl.pair_index(lo, hi)
                .expect("touching pair must still be listed");
        assert_eq!((w.nl.first[k] as usize, w.nl.second[k] as usize), (lo, hi));
        assert_eq!(w.nl.spring[k], s);
        found += 1;
    }
    assert!(found > 100);
}

#[test]
fn spatial_sort_keeps_every_particle_and_spring() {
    let mut w = settled_world(15000, 1);
    let p = &w.particles;
    let n = p.len();
    let by_id =
        |p: &siloflow::engine::particles::Particles, id: u32, slot_of: &dyn Fn(u32) -> usize| {
            let s = slot_of(id);
            (
                p.pos[s],
                p.vel[s],
                p.omega[s],
                p.radius[s],
                p.wall_springs[s],
            )
        };
    let ids = p.id.clone();
    let before: Vec<_> = ids
        .iter()
        .map(|&id| by_id(p, id, &|id| w.nl.slot_of(id).unwrap()))
        .collect();
    let springs = |w: &World| {
        let mut v: Vec<(u32, u32, u64)> = (0..w.nl.len())
            .filter(|&k| w.nl.spring[k] != siloflow::math::TANGENT_ZERO)
            .map(|k| {
                let (a, b) = (
                    w.particles.id[w.nl.first[k] as usize],
                    w.particles.id[w.nl.second[k] as usize],
                );
                let s = w.nl.spring[k];
                // The same pair either way round: smaller id first, spring seen from it.
                if a < b {
                    (a, b, s.to_bits())
                } else {
                    (b, a, siloflow::math::tangent_reversed(s).to_bits())
                }
            })
            .collect();
        v.sort();
        v
    };
    let springs_before = springs(&w);
    assert!(springs_before.len() > 100);
    // Mix the slots up (as many insertions would), with the history saved first; the next
    // build sorts them back into cell order.
    w.nl.save_history(&w.particles);
    let shuffle: Vec<u32> = (0..n as u64)
        .map(|k| ((k * 7919) % n as u64) as u32)
        .collect();
    let mut spare = siloflow::engine::particles::Particles::default();
    w.particles.permute(&shuffle, &mut spare);
    let spread = |w: &World| {
        (0..w.nl.len())
            .map(|k| (w.nl.second[k] - w.nl.first[k]) as f64)
            .sum::<f64>()
            / w.nl.len() as f64
    };
    w.nl.build(&mut w.particles);
    // Every particle kept its state, and every contact its spring.
    for (k, &id) in ids.iter().enumerate() {
        let now = by_id(&w.particles, id, &|id| w.nl.slot_of(id).unwrap());
        assert!(now == before[k], "particle id {id}");
    }
    assert_eq!(springs(&w), springs_before);
    // The list is exact, and neighbours sit in nearby slots again (the shuffle put them about
    // n / 3 apart).
    let mut got: Vec<(u32, u32)> = (0..w.nl.len())
        .map(|k| (w.nl.first[k], w.nl.second[k]))
        .collect();
    got.sort();
    assert_eq!(got, brute_force_pairs(&w.particles, w.nl.skin));
    assert!(
        spread(&w) < 0.1 * n as f64,
        "mean slot distance {}",
        spread(&w)
    );
}

#[test]
fn settled_pile_is_static_and_supported() {
    // Static equilibrium: after settling with the gate closed, the walls carry the weight.
    let scn = Scenario::from_str(
        &SCENE.replace("settle_s = 0.02", "settle_s = 0.6"),
        "engine",
    )
    .unwrap();
    let mut w = scene::setup(&scn).world; // no processes: the gate stays closed, settling damping on
    w.record_wall_forces = true;
    let steps = (0.6 / w.dt) as usize;
    for _ in 0..steps {
        w.step();
    }
    let weight: f64 = w.particles.mass.iter().sum::<f64>() * 9.81;
    let mut fy = 0.0;
    for rec in &w.wall_forces {
        for r in rec.iter().filter(|r| r.wall != u32::MAX) {
            fy += r.force.y;
        }
    }
    // Force of the particles on the walls, downwards, equals their weight.
    assert!(
        (-fy - weight).abs() / weight < 0.02,
        "walls carry {} N of {} N",
        -fy,
        weight
    );
    let ke = w.particles.kinetic_energy();
    let pe_scale = weight * 0.006;
    assert!(ke < 1e-3 * pe_scale, "kinetic energy {ke} J is not at rest");
}

#[test]
fn guard_scan_matches_a_brute_force_sum_on_any_thread_count() {
    // The guard's overlap and elastic energy, taken on the team over fixed parts, against a
    // direct O(N^2) sum over every pair of particles and every wall (springs from the list).
    let mut w = settled_world(15000, 1);
    w.rebuild();
    let p = &w.particles;
    let (pp, pw) = (w.pp, w.pw);
    let (mut worst, mut e) = (0.0f64, 0.0f64);
    let mut touching = 0;
    for i in 0..p.len() {
        for j in i + 1..p.len() {
            let ov = p.radius[i] + p.radius[j] - (p.pos[i] - p.pos[j]).norm();
            if ov > 0.0 {
                touching += 1;
                let k = (0..w.nl.len())
                    .find(|&k| {
                        let (a, b) = (w.nl.first[k] as usize, w.nl.second[k] as usize);
                        (a, b) == (i, j) || (a, b) == (j, i)
                    })
                    .expect("a touching pair is listed");
                worst = worst.max(ov / p.radius[i].min(p.radius[j]));
                e += 0.5 * pp.kn * ov * ov + 0.5 * pp.ks * w.nl.spring[k].powi(2);
            }
        }
        for wall in w.walls.list.iter().filter(|wl| wl.active) {
            let h = wall.closest(&p.pos[i]);
            if h.dist < p.radius[i] {
                let ov = p.radius[i] - h.dist;
                worst = worst.max(ov / p.radius[i]);
                e += 0.5 * pw.kn * ov * ov;
            }
        }
        for s in p.wall_springs[i].iter().filter(|s| s.wall != u32::MAX) {
            e += 0.5 * pw.ks * s.spring.powi(2);
        }
    }
    assert!(touching > 300 && worst > 0.0, "{touching} contacts");
    let (ov1, e1) = w.overlap_and_elastic_energy();
    assert_eq!(ov1, worst);
    assert!(
        (e1 - e).abs() <= 1e-12 * e,
        "scan {e1} J, brute force {e} J"
    );
    assert_eq!((w.max_overlap_ratio(), w.elastic_energy()), (ov1, e1));
    w.set_threads(2);
    assert_eq!(w.overlap_and_elastic_energy(), (ov1, e1), "2 threads");
}

#[test]
fn permute_on_a_team_moves_every_field_like_a_plain_gather() {
    let w = settled_world(2000, 1);
    let n = w.particles.len();
    let order: Vec<u32> = (0..n as u64)
        .map(|k| ((k * 389) % n as u64) as u32)
        .collect();
    let mut want = w.particles.clone();
    macro_rules! gather {
        ($($f:ident),*) => {$(
            want.$f = order.iter().map(|&i| w.particles.$f[i as usize]).collect();
        )*};
    }
    gather!(
        id,
        class,
        stratum,
        radius,
        mass,
        inv_mass,
        inv_inertia,
        pos,
        vel,
        rot,
        omega,
        force,
        torque,
        prev_pos,
        prev_vel,
        prev_rot,
        prev_omega,
        pos_at_build,
        remove,
        wall_springs
    );
    let team = siloflow::parallel::Team::new(2);
    let mut spare = siloflow::engine::particles::Particles::default();
    for round in 0..2 {
        // Twice: the second time the spare buffers are the first call's.
        let mut got = w.particles.clone();
        got.permute_on(&order, &mut spare, &team);
        assert_eq!(format!("{got:?}"), format!("{want:?}"), "round {round}");
    }
}

#[test]
fn kept_pair_forces_cover_the_list_after_a_rebuild() {
    // The force network's per-pair forces: sized with the list when kept, non-zero exactly for
    // the touching pairs, and repulsive along the line of centres for most of them.
    let mut w = settled_world(15000, 2);
    w.record_pair_forces = true;
    w.rebuild();
    w.step();
    let p = &w.particles;
    assert_eq!(w.nl.force.len(), w.nl.len());
    let (mut touching, mut pushing) = (0, 0);
    for k in 0..w.nl.len() {
        let (i, j) = (w.nl.first[k] as usize, w.nl.second[k] as usize);
        let d = p.pos[i] - p.pos[j];
        let touch = d.norm() < p.radius[i] + p.radius[j];
        let f = w.nl.force[k];
        assert_eq!(f != siloflow::math::Vector::zeros(), touch, "pair {k}");
        touching += touch as usize;
        pushing += (f.dot(&d) > 0.0) as usize;
    }
    assert!(
        touching > 300 && pushing * 10 > touching * 9,
        "{pushing} of {touching}"
    );
}
