//! The 3-D arch over an outlet: a dome over a round hole, or an arch across a slot.
//!
//! In 2-D an arch is a chain of touching beans from the hopper wall at one lip to the other
//! ([`super::arch`]); every vertical line through the outlet then meets a bean. In 3-D a chain
//! no longer closes the outlet (beans pass beside it), so the dome is read from what it does:
//! beans resting on the outlet's walls, through contacts (centres closer than r_i + r_j + tol,
//! a wall closer than r + tol), that leave no way down for the smallest bean. A sphere of
//! radius r_min falling straight down with its centre at a point p of the outlet plane is
//! stopped by a bean of radius r_i centred above the plane whose centre's horizontal distance
//! from p is below r_i + r_min (its shadow); p is a way down if r_min fits there (a disc of
//! radius R - r_min for a round hole of radius R, the slot shrunk by r_min on each side) and no
//! shadow covers it. The outlet is domed when the shadows of the beans of the wall-anchored
//! clusters cover every such point, sampled on a square grid of r_min / 4 (a way down narrower
//! than that may be missed).
//!
//! As in 2-D, the beans are taken from the lowest up (a union-find with the walls as nodes)
//! until the outlet closes: the height reached is the dome's, and the dome is the anchored
//! beans of its layer (not more than r_min above the bean that closed it) that cover part of
//! the outlet, ordered by their angle about its centre.
//! Its span is the largest horizontal distance between two of its centres; its height that of
//! its highest centre above the outlet plane.

use super::arch::Chain;
use crate::engine::particles::Particles;
use crate::math::{Real, Vector};
use crate::walls::Wall;

/// The shape of the hole in the outlet plane (horizontal, through [`Outlet::centre`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Hole {
    /// A round hole of this radius (m).
    Round {
        /// Radius (m).
        radius: Real,
    },
    /// A rectangular slot, |x| <= `half_x`, |y| <= `half_y` about the centre (m).
    Slot {
        /// Half its width along x (m).
        half_x: Real,
        /// Half its length along y (m).
        half_y: Real,
    },
}

/// The outlet the 3-D detector watches.
#[derive(Clone, Debug)]
pub struct Outlet {
    /// Centre of the hole (m); the outlet plane is horizontal through it.
    pub centre: Vector,
    /// The hole.
    pub hole: Hole,
    /// The walls a dome rests on, each touched by a bean of it: the hopper cone (or annulus)
    /// of a round silo, both hopper planes of a slot.
    pub walls: Vec<Wall>,
}

impl Outlet {
    /// Outlet width (m): the round hole's diameter, the slot's width along x.
    pub fn width(&self) -> Real {
        match self.hole {
            Hole::Round { radius } => 2.0 * radius,
            Hole::Slot { half_x, .. } => 2.0 * half_x,
        }
    }

    /// Whether a particle is in the region watched for arches: within 2.5 outlet widths of the
    /// outlet centre and not below the outlet (by more than half its width), as in 2-D.
    pub(crate) fn near(&self, x: &Vector) -> bool {
        let c = self.centre;
        x.z > c.z - 0.5 * self.width() && (x - c).norm() < 2.5 * self.width()
    }

    /// The points of the outlet plane where a bean of radius `r_min` (m) could pass, on a
    /// square grid of r_min / 4, as offsets (x, y) from the centre (m).
    fn ways_down(&self, r_min: Real) -> Vec<(Real, Real)> {
        let (hx, hy) = match self.hole {
            Hole::Round { radius } => (radius - r_min, radius - r_min),
            Hole::Slot { half_x, half_y } => (half_x - r_min, half_y - r_min),
        };
        if hx <= 0.0 || hy <= 0.0 {
            return Vec::new();
        }
        let h = 0.25 * r_min;
        let (nx, ny) = ((hx / h).ceil() as i64, (hy / h).ceil() as i64);
        let mut pts = Vec::new();
        for i in -nx..=nx {
            for j in -ny..=ny {
                let (x, y) = (
                    (i as Real * h).clamp(-hx, hx),
                    (j as Real * h).clamp(-hy, hy),
                );
                let inside = match self.hole {
                    Hole::Round { .. } => x.hypot(y) <= hx,
                    Hole::Slot { .. } => true,
                };
                if inside {
                    pts.push((x, y));
                }
            }
        }
        pts
    }
}

/// Finds the lowest dome of resting beans over the outlet, by geometry alone (see the module's
/// description), with the contact tolerance `tol` (m).
pub fn find_chain(p: &Particles, outlet: &Outlet, tol: Real) -> Option<Chain> {
    let idx: Vec<usize> = (0..p.len()).filter(|&i| outlet.near(&p.pos[i])).collect();
    let k = idx.len();
    let nw = outlet.walls.len();
    if k == 0 || nw == 0 || nw > 32 {
        return None;
    }
    let r_min = idx
        .iter()
        .map(|&i| p.radius[i])
        .fold(Real::INFINITY, Real::min);
    let ways = outlet.ways_down(r_min);
    if ways.is_empty() {
        return None;
    }
    let c = outlet.centre;
    // Which outlet walls each bean touches (a bit each).
    let walls: Vec<u32> = idx
        .iter()
        .map(|&i| {
            outlet.walls.iter().enumerate().fold(0, |m, (b, w)| {
                m | ((w.closest(&p.pos[i]).dist < p.radius[i] + tol) as u32) << b
            })
        })
        .collect();
    let all = if nw == 32 { u32::MAX } else { (1 << nw) - 1 };
    let adj = super::arch::contact_graph(p, &idx, tol);
    // The ways down each bean's shadow covers (its centre above the outlet plane).
    let shadow = |a: usize| -> Vec<usize> {
        let (x, r) = (p.pos[idx[a]], p.radius[idx[a]]);
        if x.z <= c.z {
            return Vec::new();
        }
        let (dx, dy, cut) = (x.x - c.x, x.y - c.y, r + r_min);
        (0..ways.len())
            .filter(|&q| (ways[q].0 - dx).powi(2) + (ways[q].1 - dy).powi(2) < cut * cut)
            .collect()
    };
    let mut order: Vec<usize> = (0..k).collect();
    order.sort_by(|&a, &b| p.pos[idx[a]].z.total_cmp(&p.pos[idx[b]].z).then(a.cmp(&b)));
    // Union-find over the beans added so far; per root its members and walls touched.
    let mut parent: Vec<usize> = (0..k).collect();
    let mut members: Vec<Vec<usize>> = (0..k).map(|a| vec![a]).collect();
    let mut touched = walls.clone();
    fn find(parent: &mut [usize], mut x: usize) -> usize {
        while parent[x] != x {
            parent[x] = parent[parent[x]];
            x = parent[x];
        }
        x
    }
    let mut added = vec![false; k];
    // Ways down covered by anchored beans, and how many are left; the anchored beans.
    let (mut covered, mut left) = (vec![false; ways.len()], ways.len());
    let mut anchored = vec![false; k];
    let mut level = None;
    for &a in &order {
        // Past the closing bean's layer: done.
        if level.is_some_and(|l| p.pos[idx[a]].z > l + r_min) {
            break;
        }
        added[a] = true;
        let mut root = a;
        for &b in &adj[a] {
            if !added[b] {
                continue;
            }
            let (ra, rb) = (find(&mut parent, root), find(&mut parent, b));
            if ra != rb {
                // The larger cluster keeps its root.
                let (big, small) = if members[ra].len() >= members[rb].len() {
                    (ra, rb)
                } else {
                    (rb, ra)
                };
                parent[small] = big;
                let moved = std::mem::take(&mut members[small]);
                members[big].extend(moved);
                touched[big] |= touched[small];
                root = big;
            }
        }
        let root = find(&mut parent, root);
        if touched[root] == all {
            for &m in &members[root] {
                if !anchored[m] {
                    anchored[m] = true;
                    for q in shadow(m) {
                        if !covered[q] {
                            covered[q] = true;
                            left -= 1;
                        }
                    }
                }
            }
        }
        if left == 0 && level.is_none() {
            level = Some(p.pos[idx[a]].z);
        }
    }
    let level = level?;
    let top = level + r_min;
    let mut dome: Vec<usize> = (0..k)
        .filter(|&a| anchored[a] && p.pos[idx[a]].z <= top && !shadow(a).is_empty())
        .collect();
    let angle = |a: usize| {
        let x = p.pos[idx[a]];
        (x.y - c.y).atan2(x.x - c.x)
    };
    dome.sort_by(|&a, &b| angle(a).total_cmp(&angle(b)).then(a.cmp(&b)));
    let pts: Vec<Vector> = dome.iter().map(|&a| p.pos[idx[a]]).collect();
    let mut span: Real = 0.0;
    for (n, u) in pts.iter().enumerate() {
        for v in &pts[n + 1..] {
            span = span.max((u.xy() - v.xy()).norm());
        }
    }
    Some(Chain {
        ids: dome.iter().map(|&a| p.id[idx[a]]).collect(),
        points: pts.clone(),
        span_m: span,
        height_m: pts
            .iter()
            .map(|q| q.z - c.z)
            .fold(Real::NEG_INFINITY, Real::max),
    })
}
