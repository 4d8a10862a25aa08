//! The run guard's scans: the largest overlap and the elastic energy, in fixed parts reduced in
//! order (the same result on any number of threads).

use super::World;
use crate::math::{tangent_norm_squared, Real};
use crate::parallel::SharedMut;
use crate::walls::{WallHit, HITS_PER_WALL};

/// Fixed parts of the guard's scans ([`World::max_overlap_ratio`], [`World::elastic_energy`]):
/// they fix the order of the sums, so the result does not depend on the thread count.
pub(crate) const SCAN_PARTS: usize = 16;

impl World {
    /// Largest overlap divided by the smaller radius, over pairs and wall contacts.
    pub fn max_overlap_ratio(&self) -> Real {
        self.overlap_and_elastic_energy().0
    }

    /// The largest overlap ratio ([`World::max_overlap_ratio`]) and the elastic energy (J,
    /// [`World::elastic_energy`]) in one pass over the pairs and the particles near walls, on
    /// the team: `SCAN_PARTS` fixed parts, each with its own maximum and sum, reduced in part
    /// order (the same result on any number of threads). The run guard calls it every 200 steps.
    pub fn overlap_and_elastic_energy(&self) -> (Real, Real) {
        let p = &self.particles;
        let n = p.len();
        let m = if self.nl.start.len() == n + 1 {
            self.nl.len()
        } else {
            0
        };
        let (pp, pw) = (self.pp, self.pw);
        let (first, second, spring) = (&self.nl.first, &self.nl.second, &self.nl.spring);
        let mut parts = [(0.0, 0.0); SCAN_PARTS];
        let out = SharedMut::new(&mut parts);
        self.team.for_each_index(SCAN_PARTS, |q| {
            let (mut worst, mut e): (Real, Real) = (0.0, 0.0);
            for k in q * m / SCAN_PARTS..(q + 1) * m / SCAN_PARTS {
                let (i, j) = (first[k] as usize, second[k] as usize);
                let sum = p.radius[i] + p.radius[j];
                let d2 = (p.pos[i] - p.pos[j]).norm_squared();
                // Most listed pairs do not touch: no square root for them.
                if d2 < sum * sum {
                    let ov = sum - d2.sqrt();
                    if ov > 0.0 {
                        worst = worst.max(ov / p.radius[i].min(p.radius[j]));
                        e += 0.5 * pp.kn * ov * ov + 0.5 * pp.ks * tangent_norm_squared(spring[k]);
                    }
                }
            }
            // With a current wall mask only its candidates can touch a wall or hold a wall
            // spring (the others' were cleared when the mask was made); else every particle.
            let c = &self.wall_candidates;
            let (near, all) = if self.wall_mask.len() == n {
                (
                    &c[q * c.len() / SCAN_PARTS..(q + 1) * c.len() / SCAN_PARTS],
                    0..0,
                )
            } else {
                (&c[..0], q * n / SCAN_PARTS..(q + 1) * n / SCAN_PARTS)
            };
            let mut hits = [(0, WallHit::none()); HITS_PER_WALL];
            for i in near.iter().map(|&i| i as usize).chain(all) {
                for w in self.walls_near(i) {
                    // (Every contact: a mesh may give several.)
                    let n = w.hits(&p.pos[i], p.radius[i], &mut hits);
                    for (_, h) in &hits[..n] {
                        let ov = p.radius[i] - h.dist;
                        worst = worst.max(ov / p.radius[i]);
                        e += 0.5 * pw.kn * ov * ov;
                    }
                }
                for s in p.wall_springs[i].iter().filter(|s| s.wall != u32::MAX) {
                    e += 0.5 * pw.ks * tangent_norm_squared(s.spring);
                }
            }
            // SAFETY: part q writes entry q alone.
            unsafe { out.range(q..q + 1)[0] = (worst, e) };
        });
        parts
            .iter()
            .fold((0.0, 0.0), |(w, e), &(a, b)| (Real::max(w, a), e + b))
    }

    /// Energy stored in the contact springs (J): 1/2 k_n delta^2 + 1/2 k_s |spring|^2 over pair
    /// and wall contacts (the springs of eq. 6, 8, 13, 14).
    pub fn elastic_energy(&self) -> Real {
        self.overlap_and_elastic_energy().1
    }
}
