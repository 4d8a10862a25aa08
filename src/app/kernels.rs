//! `siloflow bench kernels`: the step's kernels timed one by one on a scenario's settled scene,
//! in 2-D and in 3-D (the same engine source; the 3-D scene's kernels are the 3-D crate's).

use crate::config::Scenario;
use crate::math::Real;
use crate::scene;
use std::time::Instant;

/// One kernel's timing.
#[derive(Clone, Debug)]
pub struct KernelTiming {
    /// Kernel name.
    pub name: &'static str,
    /// Elements it processes per call (particles or pairs).
    pub elements: usize,
    /// What an element is.
    pub unit: &'static str,
    /// Time per call (s): the mean over the fastest of ten batches of calls (the machine's
    /// other load only ever adds time).
    pub seconds: Real,
}

/// The pair kernel's SIMD paths this CPU can run: a row name and the path's name
/// (`World::simd`).
fn simd_paths() -> Vec<(&'static str, &'static str)> {
    let mut paths = vec![(
        "pair + wall contacts, pairs on one lane (SILOFLOW_SIMD=off)",
        "off",
    )];
    #[cfg(target_arch = "x86_64")]
    {
        if crate::math::avx2::available() {
            paths.push((
                "pair + wall contacts, pairs on four AVX2 lanes (avx2)",
                "avx2",
            ));
        }
        if crate::math::avx512::available() {
            paths.push((
                "pair + wall contacts, pairs on eight AVX-512 lanes (avx512)",
                "avx512",
            ));
        }
    }
    paths
}

/// Times the step's kernels on a settled scene with `threads` threads: the neighbour rebuild
/// (binning + pair list), the pair contact loop (with the wall contacts, which it makes) on the
/// path the run takes and on each SIMD path this CPU has (in turn, batch by batch), the
/// particle loop (adding up the pair sums and wall contacts, without the velocity update), the
/// wall contacts alone and the Verlet kick-drift, each in ten batches of `reps / 10` calls.
pub fn kernels(scn: &Scenario, threads: usize, reps: usize) -> Vec<KernelTiming> {
    let mut sc = scene::settled(scn, Some(std::path::Path::new("recordings/cache")));
    sc.world.set_threads(threads);
    {
        let w = &mut sc.world;
        // The production contact laws, which the settling process restores at t = 0: the
        // settled state still carries the settling damping (the wall contacts' coefficient
        // then took a logarithm and a square root per contact).
        (w.pp, w.pw) = (scn.pp, scn.pw);
        w.rebuild();
        let n = w.particles.len();
        let mut out = Vec::new();
        let mut time = |name, elements, unit, f: &mut dyn FnMut()| {
            f();
            let batch = reps.div_ceil(10).max(1);
            let mut best = Real::INFINITY;
            for _ in 0..10 {
                let t = Instant::now();
                for _ in 0..batch {
                    f();
                }
                best = best.min(t.elapsed().as_secs_f64() / batch as Real);
            }
            out.push(KernelTiming {
                name,
                elements,
                unit,
                seconds: best,
            });
        };
        let pairs = w.nl.len();
        time("neighbour rebuild", n, "particles", &mut || {
            w.rebuild();
        });
        time("pair + wall contacts", pairs, "pairs", &mut || {
            w.pair_forces()
        });
        // Each SIMD path this CPU has, batch by batch in turn, so that a shared host's slow
        // spells fall on all of them alike.
        let paths = simd_paths();
        let mut best = vec![Real::INFINITY; paths.len()];
        let batch = reps.div_ceil(10).max(1);
        for _ in 0..10 {
            for (b, &(_, name)) in best.iter_mut().zip(&paths) {
                w.simd = Some(name);
                w.pair_forces();
                let t = Instant::now();
                for _ in 0..batch {
                    w.pair_forces();
                }
                *b = b.min(t.elapsed().as_secs_f64() / batch as Real);
            }
        }
        w.simd = None;
        let by_path: Vec<KernelTiming> = paths
            .iter()
            .zip(best)
            .map(|(&(name, _), seconds)| KernelTiming {
                name,
                elements: pairs,
                unit: "pairs",
                seconds,
            })
            .collect();
        time(
            "particle loop (adding up the forces)",
            n,
            "particles",
            &mut || w.particle_loop(false),
        );
        let candidates = w.wall_candidates().len();
        time(
            "wall contacts",
            candidates,
            "particles near walls",
            &mut || w.wall_contact_pass(),
        );
        w.particle_loop(false);
        time(
            "guard scan (overlap + elastic energy)",
            pairs,
            "pairs",
            &mut || {
                std::hint::black_box(w.overlap_and_elastic_energy());
            },
        );
        let saved = w.particles.clone();
        time("Verlet kick-drift", n, "particles", &mut || w.kick_drift());
        w.particles = saved;
        let mut s2 = scene::settled(scn, Some(std::path::Path::new("recordings/cache")));
        s2.world.set_threads(threads);
        // As the run loop steps between the steps it records: the last pass left to the next.
        time("whole step (scene)", n, "particles", &mut || {
            s2.step_deferring_kick()
        });
        // (After the rebuild and the pair loop as the run takes it.)
        out.splice(2..2, by_path);
        out
    }
}
