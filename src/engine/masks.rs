//! Wall masks: per particle, the walls it may touch before the next rebuild, from distances kept
//! between rebuilds (most particles are far from every wall and stay so).

use super::World;
use crate::engine::particles::{WallSpring, MAX_WALL_CONTACTS};
use crate::math::{ang_zero, Real, Vector};
use crate::parallel::SharedMut;
use crate::walls::forces::WallForce;

/// Where a particle's wall mask was last computed, for [`World::update_wall_mask`].
#[derive(Clone, Copy, Debug)]
pub(crate) struct WallRef {
    /// Its position then (m).
    pub(crate) x: Vector,
    /// A lower bound on its centre's distance from the static walls then (m).
    pub(crate) dist: Real,
    /// Its mask was not empty then (it may hold wall springs).
    pub(crate) cand: bool,
}

impl WallRef {
    /// Never computed (a bound no particle passes).
    fn unknown() -> Self {
        WallRef {
            x: Vector::zeros(),
            dist: Real::NEG_INFINITY,
            cand: true,
        }
    }
}

impl World {
    /// Recomputes [`World::wall_mask`] (at rebuilds). With more than 64 walls every particle
    /// checks every wall.
    ///
    /// Most particles are far from every wall, and stay so from one rebuild to the next: each
    /// particle's distance from the static walls when its mask was last computed, and its
    /// position then, are kept (by id, [`WallRef`]); its distance now is at least that minus
    /// how far it moved since, however it got there (the triangle inequality), and where that
    /// is at least its radius plus the reach it can touch no static wall until the next
    /// rebuild: its mask is the moving walls' alone, as the test below would find (bit for bit:
    /// the bound is lowered by a picometre, far more than its rounding). Walls moved, added or
    /// set moving since make every particle's mask computed anew, and so does a state loaded.
    pub fn update_wall_mask(&mut self) {
        let p = &self.particles;
        let walls = &self.walls.list;
        let reach = self.nl.skin;
        self.wall_mask.clear();
        if walls.len() > 64 {
            self.wall_mask.resize(p.len(), u64::MAX);
            self.wall_candidates.clear();
            self.wall_candidates.extend(0..p.len() as u32);
            return;
        }
        let moving: u64 = walls
            .iter()
            .enumerate()
            .filter(|(_, w)| w.vel != Vector::zeros())
            .fold(0, |m, (i, _)| m | 1 << i);
        // The distances hold only for the walls they were computed for.
        let same_walls = self.walls_at_mask.len() == walls.len()
            && walls
                .iter()
                .zip(&self.walls_at_mask)
                .all(|(w, (shape, mv))| w.shape == *shape && (w.vel != Vector::zeros()) == *mv);
        if !same_walls {
            self.wall_refs.clear();
            self.walls_at_mask.clear();
            self.walls_at_mask.extend(
                walls
                    .iter()
                    .map(|w| (w.shape.clone(), w.vel != Vector::zeros())),
            );
        }
        self.wall_refs
            .resize(p.next_id as usize, WallRef::unknown());
        let record = self.record_wall_forces && self.wall_forces.len() == p.len();
        self.wall_mask.resize(p.len(), 0);
        let out = SharedMut::new(&mut self.wall_mask);
        let refs = SharedMut::new(&mut self.wall_refs);
        let springs = SharedMut::new(&mut self.particles.wall_springs);
        let rolls = SharedMut::new(&mut self.particles.wall_rolls);
        let rolling = rolls.len() == self.particles.len() && !rolls.is_empty();
        let forces = SharedMut::new(&mut self.wall_forces);
        let p = &self.particles;
        self.team.for_each_chunk(p.len(), |_, r| {
            // SAFETY: chunk ranges are disjoint, and so are the ids of their particles.
            let out = unsafe { out.range(r.clone()) };
            for (m, i) in out.iter_mut().zip(r) {
                let (x, radius) = (p.pos[i], p.radius[i]);
                let reach_i = radius + reach;
                let rf = unsafe { &mut refs.range(p.id[i] as usize..p.id[i] as usize + 1)[0] };
                let far_off = rf.dist - (x - rf.x).norm() - 1e-12 >= reach_i;
                *m = moving;
                let mut check = rf.cand;
                if !far_off {
                    let mut dist_min = Real::INFINITY;
                    for (k, w) in walls.iter().enumerate() {
                        if moving & 1 << k != 0 {
                            continue;
                        }
                        // Outside the segment's box grown by the reach, it is out of reach (the
                        // common case: a cheap test before the exact one); its distance out of
                        // the box bounds its distance from the wall.
                        let (lo, hi) = w.bounds();
                        let out_of_box = (0..x.len())
                            .map(|d| (lo[d] - x[d]).max(x[d] - hi[d]))
                            .fold(Real::NEG_INFINITY, Real::max);
                        let far =
                            (0..x.len()).any(|d| x[d] < lo[d] - reach_i || x[d] > hi[d] + reach_i);
                        if far {
                            dist_min = dist_min.min(out_of_box);
                            continue;
                        }
                        let dist = w.closest(&x).dist;
                        dist_min = dist_min.min(dist);
                        if dist < reach_i {
                            *m |= 1 << k;
                        }
                    }
                    (rf.x, rf.dist) = (x, dist_min);
                    check = true;
                }
                rf.cand = *m != 0;
                // A particle that can touch no wall until the next rebuild has no wall spring
                // and no wall force (only one that may have had them is looked at); the step
                // then skips it without touching either.
                if *m == 0 {
                    let s = unsafe { &mut springs.range(i..i + 1)[0] };
                    if check && s[0].wall != u32::MAX {
                        *s = [WallSpring::NONE; MAX_WALL_CONTACTS];
                        if rolling {
                            unsafe { rolls.range(i..i + 1)[0] = [ang_zero(); MAX_WALL_CONTACTS] };
                        }
                    }
                    if record {
                        let f = unsafe { &mut forces.range(i..i + 1)[0] };
                        if f[0].wall != u32::MAX {
                            *f = [WallForce::NONE; MAX_WALL_CONTACTS];
                        }
                    }
                }
            }
        });
        self.wall_candidates.clear();
        self.wall_candidates.extend(
            self.wall_mask
                .iter()
                .enumerate()
                .filter(|(_, &m)| m != 0)
                .map(|(i, _)| i as u32),
        );
    }

    /// The active walls particle `i` may touch: those of its [`World::wall_mask`] when the mask
    /// is current, else all of them.
    pub(crate) fn walls_near(&self, i: usize) -> impl Iterator<Item = &crate::walls::Wall> {
        let mask = if self.wall_mask.len() == self.particles.len() {
            self.wall_mask[i]
        } else {
            u64::MAX
        };
        self.walls
            .list
            .iter()
            .enumerate()
            .filter(move |(k, w)| w.active && (*k >= 64 || mask & (1 << k) != 0))
            .map(|(_, w)| w)
    }
}
