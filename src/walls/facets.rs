//! A wall as triangles (3-D): what `siloflow mesh` writes to an STL file, so that a silo made
//! from parameters can be taken into CAD and read back as a mesh wall ([`super::mesh`]).
//!
//! A rectangle is two triangles. A round wall's rims are cut into `k` equal arcs, and each
//! band between two rims into `k` quadrilaterals of two triangles (a disc without a hole into
//! `k` triangles round its centre). Each ring's corners lie at r / cos(pi / k), so that every
//! facet touches the round wall along its middle line and lies outside it elsewhere: the
//! faceted cylinder and cone hold everything the round ones hold, and a fill placed for the
//! round silo fits the faceted one (an annulus's faceted hole is that much wider at its
//! corners).

use super::{Shape, Wall, Walls};
use crate::math::{Real, Vector, PI, UP};

/// Fewest facets round a round wall.
pub const MIN_FACETS: usize = 3;

/// What `siloflow mesh` writes: the triangles of every wall but the gate (which the scene
/// opens), round walls in `k` facets round, a mesh wall's own.
pub fn of_walls(walls: &Walls, k: usize) -> Vec<[Vector; 3]> {
    walls
        .list
        .iter()
        .filter(|w| w.name != "gate")
        .flat_map(|w| match &w.shape {
            Shape::Mesh(m) => m.triangles().collect(),
            _ => facets(w, k),
        })
        .collect()
}

/// The triangles of `wall` (m), round walls in `k` facets round (at least [`MIN_FACETS`]);
/// none for a mesh (see [`of_walls`]).
pub fn facets(wall: &Wall, k: usize) -> Vec<[Vector; 3]> {
    assert!(k >= MIN_FACETS, "{k} facets round");
    let grow = 1.0 / (PI / k as Real).cos();
    let ring = |axis: &Vector, r: Real, z: Real, i: usize| {
        let a = 2.0 * PI * (i % k) as Real / k as Real;
        let mut p = axis + Vector::new(a.cos(), a.sin(), 0.0) * (r * grow);
        p[UP] = z;
        p
    };
    // The band between the rings (r0, z0) and (r1, z1), as k quadrilaterals; a ring of radius
    // zero closes the band at its centre.
    let band = |axis: &Vector, (r0, z0): (Real, Real), (r1, z1): (Real, Real)| {
        let mut out = Vec::with_capacity(2 * k);
        for i in 0..k {
            let (p, q) = (ring(axis, r0, z0, i), ring(axis, r0, z0, i + 1));
            let (s, t) = (ring(axis, r1, z1, i), ring(axis, r1, z1, i + 1));
            // (A ring of radius zero is one point: its side of the band has no triangle.)
            if r0 > 0.0 {
                out.push([p, q, t]);
            }
            if r1 > 0.0 {
                out.push([p, t, s]);
            }
        }
        out
    };
    match &wall.shape {
        Shape::Rectangle(r) => {
            let c = r.corners();
            vec![[c[0], c[1], c[2]], [c[0], c[2], c[3]]]
        }
        Shape::Cylinder(c) => band(&c.axis, (c.radius, c.z0), (c.radius, c.z1)),
        Shape::Cone(c) => band(&c.axis, (c.r0, c.z0), (c.r1, c.z1)),
        Shape::Disc(d) => band(&d.axis, (d.ri, d.z), (d.ro, d.z)),
        Shape::Mesh(_) => Vec::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn facets_touch_the_round_walls_along_their_middles_and_lie_outside() {
        let o = Vector::zeros();
        let walls = [
            Wall::cylinder("c", o, 0.05, (0.035, 0.2)),
            Wall::cone("k", o, (0.015, 0.0), (0.05, 0.035)),
            Wall::disc("d", o, 0.0, (0.0, 0.015)),
            Wall::disc("a", o, 0.0, (0.015, 0.05)),
        ];
        for w in &walls {
            let f = facets(w, 48);
            let full = w.rim(0).is_none() || w.rim(1).is_none();
            assert_eq!(f.len(), if full { 48 } else { 96 }, "{}", w.name);
            let rho = |v: &Vector| v.x.hypot(v.y);
            for t in &f {
                // Every corner of the facet off the round wall by less than r (1/cos - 1); the
                // middle of its edge along a ring (a chord of a rim), on the wall.
                let corner = t.iter().map(|v| w.closest(v).dist).fold(0.0, Real::max);
                assert!(corner < 0.05 * 2.2e-3, "{}: {corner}", w.name);
                let chords: Vec<(Vector, Vector)> = (0..3)
                    .map(|k| (t[k], t[(k + 1) % 3]))
                    .filter(|(u, v)| {
                        u != v && (u.z - v.z).abs() < 1e-15 && (rho(u) - rho(v)).abs() < 1e-12
                    })
                    .collect();
                assert!(!chords.is_empty(), "{}: {t:?}", w.name);
                for (u, v) in chords {
                    let gap = w.closest(&(0.5 * (u + v))).dist;
                    assert!(gap < 1e-12, "{}: {gap}", w.name);
                }
            }
        }
    }
}
