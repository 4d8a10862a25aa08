//! A triangle-mesh wall (3-D), as read from an STL file ([`super::stl`]): LIGGGHTS's
//! `mesh/surface`. Each triangle is touched on either side.
//!
//! **Contacts.** A bean may touch several triangles of one mesh at once (two faces in a
//! concave fold, a face and a neighbour's edge), so a mesh gives up to [`MAX_MESH_HITS`] hits
//! ([`Mesh::hits`]), each keyed by its triangle for the tangential spring (which follows a
//! contact onto the next triangle, [`super::contacts`]). The closest point of
//! a triangle is found as in Ericson, *Real-Time Collision Detection* (2005), sec. 5.1.5: on its
//! face (a face hit, along the triangle's normal) or on an edge or corner (an edge hit, along
//! the line from that point to the centre). A bean feels one contact per local minimum of its
//! distance from the mesh, as from a smooth surface: a face hit always is one; an edge hit is
//! dropped where another triangle that holds its point has a nearer point (the bean is over
//! that neighbour, or the edge is inside a flat or concave part of the mesh), and counted once
//! where several triangles share the point as their nearest (a convex fold, a corner). So a
//! flat mesh of small triangles pushes once, a concave fold from both faces, a convex fold
//! once, as the corner rule of the analytic walls does ([`super::contacts`]).
//!
//! **Search.** The triangles are binned once into a grid of cubic cells of R/2 over the mesh's
//! box grown by the mesh's reach R (the largest bean radius plus the neighbour skin: the
//! farthest any query looks): a cell lists every triangle that may come within R of a point in
//! it (its box grown by R overlaps the cell, and it passes within R plus the cell's half
//! diagonal of the cell's centre; cells grow where the box would hold more than 2^22). A query
//! looks in the one cell that holds the centre, and skips a listed triangle whose plane is out
//! of reach before finding its closest point. Beyond R [`Mesh::closest`] gives R as the
//! distance: a lower bound, which is all the wall masks need
//! ([`crate::engine::World::update_wall_mask`]).
//!
//! **Pressure.** The wall coordinate is the height of the closest point above the mesh's
//! lowest point, so the pressure bands of a mesh are height bands, and a band's area is the
//! area of the triangles between its heights (each triangle clipped).

use super::{WallHit, WallPart};
use crate::math::{along_up, Real, Vector, UP};
use std::sync::Arc;

/// Most hits one bean gets from one mesh.
pub const MAX_MESH_HITS: usize = 4;

/// Most cells in a mesh's grid: a mesh whose box would hold more cells of half the reach gets
/// coarser cells (more triangles per cell).
const MAX_CELLS: usize = 1 << 22;

/// The grid's cell edge over the reach: smaller cells list fewer triangles that a query must
/// look at (those within the reach plus the cell's half diagonal), at the cost of more cells.
const CELL_OF_REACH: Real = 0.5;

/// Distance within which two closest points are one, and a point lies on a triangle (m).
const SAME: Real = 1e-9;

/// Most triangles of a mesh: a contact's key holds the triangle ([`super::contact_key`]).
pub const MAX_TRIANGLES: usize = (1 << 22) - 2;

/// One triangle: its corners and unit normal ((b - a) x (c - a), normalised).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Tri {
    a: Vector,
    b: Vector,
    c: Vector,
    n: Vector,
}

/// The closest point of a triangle to a centre, and whether it is on the face (not an edge or
/// a corner).
#[inline(always)]
fn closest_on(t: &Tri, p: &Vector) -> (Vector, bool) {
    // Ericson (2005), sec. 5.1.5: the Voronoi regions of the corners, then the edges, then the
    // face. The edge and corner regions include their borders, so a point over a shared edge
    // is on the edge of both triangles.
    let (ab, ac, ap) = (t.b - t.a, t.c - t.a, p - t.a);
    let (d1, d2) = (ab.dot(&ap), ac.dot(&ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return (t.a, false);
    }
    let bp = p - t.b;
    let (d3, d4) = (ab.dot(&bp), ac.dot(&bp));
    if d3 >= 0.0 && d4 <= d3 {
        return (t.b, false);
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return (t.a + ab * (d1 / (d1 - d3)), false);
    }
    let cp = p - t.c;
    let (d5, d6) = (ab.dot(&cp), ac.dot(&cp));
    if d6 >= 0.0 && d5 <= d6 {
        return (t.c, false);
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return (t.a + ac * (d2 / (d2 - d6)), false);
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0 {
        let u = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (t.b + (t.c - t.b) * u, false);
    }
    // The projection onto the plane: p minus its height over the plane.
    (p - t.n * t.n.dot(&ap), true)
}

/// A triangle mesh with its grid (shared: a mesh is cloned with its scene, not copied).
#[derive(Clone)]
pub struct Mesh {
    d: Arc<Data>,
}

struct Data {
    tris: Vec<Tri>,
    /// The mesh's box (m).
    lo: Vector,
    hi: Vector,
    /// How far a query looks (m).
    reach: Real,
    /// The grid: its lower corner (m), cell edge (m), cells per axis, and per cell the range
    /// `starts[c]..starts[c + 1]` of `items` (triangle indices, ascending).
    origin: Vector,
    cell: Real,
    dims: [usize; 3],
    starts: Vec<u32>,
    items: Vec<u32>,
    /// FNV-1a of the corners and the reach, for the fill cache and equality.
    digest: u64,
    /// Triangles without area left out.
    skipped: usize,
}

impl PartialEq for Mesh {
    fn eq(&self, o: &Mesh) -> bool {
        Arc::ptr_eq(&self.d, &o.d)
            || self.d.digest == o.d.digest && self.d.reach == o.d.reach && self.d.tris == o.d.tris
    }
}

impl std::fmt::Debug for Mesh {
    /// The size and digest, not the triangles (the fill cache's key prints the walls).
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        write!(
            f,
            "Mesh {{ triangles: {}, reach_m: {:e}, digest: {:016x} }}",
            self.d.tris.len(),
            self.d.reach,
            self.d.digest
        )
    }
}

impl Mesh {
    /// The mesh of these triangles (m), for queries within `reach` (m) of it; triangles without
    /// area are left out ([`Mesh::skipped`]). Errors name a corner that is not a number, or a
    /// mesh with no triangle (or none with an area) or too many.
    pub fn new(corners: &[[Vector; 3]], reach: Real) -> Result<Mesh, String> {
        if corners.is_empty() {
            return Err("the mesh has no triangle".into());
        }
        if corners.len() > MAX_TRIANGLES {
            return Err(format!(
                "the mesh has {} triangles, more than the {MAX_TRIANGLES} a mesh wall holds: split it",
                corners.len()
            ));
        }
        let mut tris = Vec::with_capacity(corners.len());
        let (mut lo, mut hi) = (
            Vector::repeat(Real::INFINITY),
            Vector::repeat(Real::NEG_INFINITY),
        );
        let mut digest: u64 = 0xcbf2_9ce4_8422_2325;
        let mut skipped = 0;
        for (k, &[a, b, c]) in corners.iter().enumerate() {
            if [a, b, c].iter().any(|v| v.iter().any(|x| !x.is_finite())) {
                return Err(format!(
                    "triangle {k} (counting from 0) has a corner that is not a finite number"
                ));
            }
            let n = (b - a).cross(&(c - a));
            let scale = (b - a).norm().max((c - a).norm());
            if n.norm() <= 1e-12 * scale * scale {
                // A sliver (CAD exports hold some): no area, no contact; left out and counted.
                skipped += 1;
                continue;
            }
            for v in [a, b, c] {
                (lo, hi) = (lo.inf(&v), hi.sup(&v));
                for x in v.iter() {
                    for byte in x.to_bits().to_le_bytes() {
                        digest = (digest ^ byte as u64).wrapping_mul(0x0100_0000_01b3);
                    }
                }
            }
            tris.push(Tri {
                a,
                b,
                c,
                n: n.normalize(),
            });
        }
        if tris.is_empty() {
            return Err(format!(
                "none of the mesh's {} triangles has an area (their corners lie on lines)",
                corners.len()
            ));
        }
        for byte in reach.to_bits().to_le_bytes() {
            digest = (digest ^ byte as u64).wrapping_mul(0x0100_0000_01b3);
        }
        let origin = lo - Vector::repeat(reach);
        let size = hi - lo + Vector::repeat(2.0 * reach);
        // Cells of the reach, larger where the box would hold more than MAX_CELLS of them.
        let count = |cell: Real| [0, 1, 2].map(|d| ((size[d] / cell).ceil() as usize).max(1));
        let mut cell = CELL_OF_REACH * reach;
        while count(cell).iter().product::<usize>() > MAX_CELLS {
            cell *= 1.25;
        }
        let dims = count(cell);
        let n_cells = dims[0] * dims[1] * dims[2];
        // (cell, triangle) for every triangle that may come within the reach of a cell.
        let mut pairs: Vec<(u32, u32)> = Vec::new();
        let half_diagonal = 0.5 * cell * (3.0 as Real).sqrt();
        for (k, t) in tris.iter().enumerate() {
            let (tlo, thi) = (
                t.a.inf(&t.b).inf(&t.c) - Vector::repeat(reach),
                t.a.sup(&t.b).sup(&t.c) + Vector::repeat(reach),
            );
            let range = |d: usize| {
                let i0 = ((tlo[d] - origin[d]) / cell).floor().max(0.0) as usize;
                let i1 = (((thi[d] - origin[d]) / cell).floor() as usize).min(dims[d] - 1);
                i0..=i1
            };
            for i in range(0) {
                for j in range(1) {
                    for l in range(2) {
                        let centre = origin
                            + Vector::new(i as Real + 0.5, j as Real + 0.5, l as Real + 0.5) * cell;
                        // (A point of the cell is within the reach of the triangle only if
                        // the cell's centre is within the reach plus the half diagonal.)
                        if (closest_on(t, &centre).0 - centre).norm() <= reach + half_diagonal {
                            let c = (l * dims[1] + j) * dims[0] + i;
                            pairs.push((c as u32, k as u32));
                        }
                    }
                }
            }
        }
        if pairs.len() > u32::MAX as usize {
            return Err(format!(
                "the mesh's {} triangles fill its grid {} times over: split the mesh",
                tris.len(),
                pairs.len()
            ));
        }
        // Counting sort by cell, stable: each cell's triangles stay ascending.
        let mut starts = vec![0u32; n_cells + 1];
        for &(c, _) in &pairs {
            starts[c as usize + 1] += 1;
        }
        for c in 0..n_cells {
            starts[c + 1] += starts[c];
        }
        let mut fill = starts.clone();
        let mut items = vec![0u32; pairs.len()];
        for &(c, k) in &pairs {
            items[fill[c as usize] as usize] = k;
            fill[c as usize] += 1;
        }
        Ok(Mesh {
            d: Arc::new(Data {
                tris,
                lo,
                hi,
                reach,
                origin,
                cell,
                dims,
                starts,
                items,
                digest,
                skipped,
            }),
        })
    }

    /// The triangles without area that [`Mesh::new`] left out.
    pub fn skipped(&self) -> usize {
        self.d.skipped
    }

    /// Number of triangles.
    pub fn len(&self) -> usize {
        self.d.tris.len()
    }

    /// Whether it has no triangle (never: [`Mesh::new`] refuses one).
    pub fn is_empty(&self) -> bool {
        self.d.tris.is_empty()
    }

    /// How far a query looks (m).
    pub fn reach(&self) -> Real {
        self.d.reach
    }

    /// The corners of each triangle (m), in order.
    pub fn triangles(&self) -> impl Iterator<Item = [Vector; 3]> + '_ {
        self.d.tris.iter().map(|t| [t.a, t.b, t.c])
    }

    /// The triangles that may come within the reach of `x`: its cell's list (ascending), empty
    /// outside the grid.
    #[inline(always)]
    fn near(&self, x: &Vector) -> &[u32] {
        let d = &*self.d;
        let mut c = 0;
        for k in (0..3).rev() {
            let f = ((x[k] - d.origin[k]) / d.cell).floor();
            if !(f >= 0.0 && f < d.dims[k] as Real) {
                return &[];
            }
            c = c * d.dims[k] + f as usize;
        }
        &d.items[d.starts[c] as usize..d.starts[c + 1] as usize]
    }

    /// The hit of triangle `k` for the centre `x`: normal, distance, height coordinate, part.
    #[inline(always)]
    fn hit_of(&self, k: usize, x: &Vector) -> (WallHit, Vector) {
        let t = &self.d.tris[k];
        let (q, face) = closest_on(t, x);
        let d = x - q;
        let dist = d.norm();
        let side = if t.n.dot(&(x - t.a)) < 0.0 { -t.n } else { t.n };
        let n = if face || dist == 0.0 { side } else { d / dist };
        let hit = WallHit {
            n,
            dist,
            s: (q[UP] - self.d.lo[UP]).clamp(0.0, self.extent()),
            part: if face { WallPart::Face } else { WallPart::Edge },
        };
        (hit, q)
    }

    /// Where the centre `x` is closest to the mesh; beyond the reach, a hit at the reach (a
    /// lower bound on the distance, its normal up).
    #[inline(always)]
    pub fn closest(&self, x: &Vector) -> WallHit {
        let mut best = WallHit {
            n: along_up(1.0),
            dist: self.d.reach,
            s: (x[UP] - self.d.lo[UP]).clamp(0.0, self.extent()),
            part: WallPart::Face,
        };
        for &k in self.near(x) {
            // (A triangle whose plane is no nearer than the best so far is no nearer.)
            let t = &self.d.tris[k as usize];
            if t.n.dot(&(x - t.a)).abs() >= best.dist {
                continue;
            }
            let (h, _) = self.hit_of(k as usize, x);
            if h.dist < best.dist {
                best = h;
            }
        }
        best
    }

    /// The triangles a bean of radius `r` (at most the reach) centred at `x` touches, each as
    /// its index and hit, nearest first (ties by index), keeping only the hits whose point is a
    /// local minimum of the distance over the mesh (this module's text); at most
    /// [`MAX_MESH_HITS`]. Returns how many.
    #[inline(always)]
    pub fn hits(&self, x: &Vector, r: Real, out: &mut [(u32, WallHit); MAX_MESH_HITS]) -> usize {
        // The nearest touching triangles, sorted by (distance, index): a hit's point can only
        // be bettered by a nearer triangle, so keeping the nearest keeps all that decide.
        const FOUND: usize = 16;
        let mut found = [(0u32, None::<WallHit>, Vector::zeros()); FOUND];
        let mut nf = 0;
        for &k in self.near(x) {
            // (A triangle whose plane is a radius away or more is not touched.)
            let t = &self.d.tris[k as usize];
            if t.n.dot(&(x - t.a)).abs() >= r {
                continue;
            }
            let (h, q) = self.hit_of(k as usize, x);
            if h.dist >= r || nf == FOUND && h.dist >= found[FOUND - 1].1.unwrap().dist {
                continue;
            }
            let mut i = nf.min(FOUND - 1);
            while i > 0 && found[i - 1].1.unwrap().dist > h.dist {
                found[i] = found[i - 1];
                i -= 1;
            }
            found[i] = (k, Some(h), q);
            nf = (nf + 1).min(FOUND);
        }
        debug_assert!(
            r <= self.d.reach,
            "a bean of radius {r} beyond the mesh's reach"
        );
        let mut n = 0;
        for a in 0..nf {
            let (k, h, q) = found[a];
            let h = h.unwrap();
            // Two triangles over each other (a face exported twice) push once.
            if h.part == WallPart::Face
                && found[..a].iter().any(|&(_, hb, qb)| {
                    hb.is_some_and(|hb| hb.part == WallPart::Face) && (qb - q).norm() < SAME
                })
            {
                continue;
            }
            // An edge or corner point is no local minimum where a triangle that holds it has a
            // nearer point, and is counted once where several have it as their nearest.
            if h.part == WallPart::Edge {
                let beaten = found[..nf].iter().enumerate().any(|(b, &(kb, _, qb))| {
                    b != a
                        && (closest_on(&self.d.tris[kb as usize], &q).0 - q).norm() < SAME
                        && ((qb - q).norm() >= SAME || b < a)
                });
                if beaten {
                    continue;
                }
            }
            if n < MAX_MESH_HITS {
                out[n] = (k, h);
                n += 1;
            }
        }
        n
    }

    /// Whether the straight path from `from` to `to` (shorter than the reach) goes through a
    /// triangle's face: its ends strictly on either side of the plane, the crossing inside.
    pub fn crossed(&self, from: &Vector, to: &Vector) -> bool {
        self.near(to)
            .iter()
            .any(|&k| self.crossed_triangle(k as usize, from, to))
    }

    /// Whether the straight path from `from` to `to` goes through triangle `k`'s face.
    #[inline(always)]
    pub fn crossed_triangle(&self, k: usize, from: &Vector, to: &Vector) -> bool {
        let t = &self.d.tris[k];
        let (s0, s1) = (t.n.dot(&(from - t.a)), t.n.dot(&(to - t.a)));
        if !(s0 > 0.0 && s1 < 0.0 || s0 < 0.0 && s1 > 0.0) {
            return false;
        }
        let at = from + (to - from) * (s0 / (s0 - s1));
        let (q, face) = closest_on(t, &at);
        face || (q - at).norm() < SAME
    }

    /// The mesh's box: lower and upper corners (m).
    pub fn bounds(&self) -> (Vector, Vector) {
        (self.d.lo, self.d.hi)
    }

    /// The range of the height coordinate: the mesh's height (m).
    pub fn extent(&self) -> Real {
        self.d.hi[UP] - self.d.lo[UP]
    }

    /// The area of the triangles between the heights `s0` and `s1` above the lowest point
    /// (m^2).
    pub fn band_area(&self, s0: Real, s1: Real) -> Real {
        let (za, zb) = (self.d.lo[UP] + s0, self.d.lo[UP] + s1);
        self.d
            .tris
            .iter()
            .map(|t| clipped_area(&[t.a, t.b, t.c], za, zb))
            .sum()
    }

    /// The point at height `s` above the lowest point on the vertical line through the middle
    /// of the mesh's box (m): where a band's summary places it.
    pub fn point_at(&self, s: Real) -> Vector {
        let mut p = 0.5 * (self.d.lo + self.d.hi);
        p[UP] = self.d.lo[UP] + s;
        p
    }

    /// The wall's upward direction at the hit `h`: up projected on the plane normal to
    /// `h.n` (along +x where the mesh is level).
    pub fn direction_of(h: &WallHit) -> Vector {
        let up = along_up(1.0);
        let d = up - h.n * h.n.dot(&up);
        let len = d.norm();
        if len > 1e-9 {
            d / len
        } else {
            Vector::new(1.0, 0.0, 0.0)
        }
    }
}

/// The area of the polygon `poly` (m^2) between the heights `za` and `zb`: clipped by the two
/// planes (Sutherland-Hodgman), then half the norm of the sum of its edges' cross products.
fn clipped_area(poly: &[Vector], za: Real, zb: Real) -> Real {
    let clip = |p: &[Vector], keep: &dyn Fn(&Vector) -> Real| -> Vec<Vector> {
        let mut out = Vec::with_capacity(p.len() + 2);
        for i in 0..p.len() {
            let (a, b) = (p[i], p[(i + 1) % p.len()]);
            let (fa, fb) = (keep(&a), keep(&b));
            if fa >= 0.0 {
                out.push(a);
            }
            if fa >= 0.0 && fb < 0.0 || fa < 0.0 && fb >= 0.0 {
                out.push(a + (b - a) * (fa / (fa - fb)));
            }
        }
        out
    };
    let above = clip(poly, &|v: &Vector| v[UP] - za);
    let band = clip(&above, &|v: &Vector| zb - v[UP]);
    if band.len() < 3 {
        return 0.0;
    }
    let mut s = Vector::zeros();
    for i in 1..band.len() - 1 {
        s += (band[i] - band[0]).cross(&(band[i + 1] - band[0]));
    }
    0.5 * s.norm()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::PI;

    /// The unit square in z = 0 as two triangles sharing the diagonal.
    fn square() -> Mesh {
        let (o, x, y, xy) = (
            Vector::zeros(),
            Vector::new(1.0, 0.0, 0.0),
            Vector::new(0.0, 1.0, 0.0),
            Vector::new(1.0, 1.0, 0.0),
        );
        Mesh::new(&[[o, x, xy], [o, xy, y]], 0.05).unwrap()
    }

    #[test]
    fn closest_points_agree_with_a_dense_sampling() {
        let t = Tri {
            a: Vector::new(0.1, -0.2, 0.3),
            b: Vector::new(1.0, 0.1, -0.2),
            c: Vector::new(0.3, 0.9, 0.4),
            n: Vector::zeros(),
        };
        let t = Tri {
            n: (t.b - t.a).cross(&(t.c - t.a)).normalize(),
            ..t
        };
        let mut rng = crate::math::rng::Rng::new(7);
        let m = 400;
        for _ in 0..200 {
            let p = Vector::new(rng.uniform(), rng.uniform(), rng.uniform()) * 2.0
                - Vector::repeat(0.5);
            let (q, _) = closest_on(&t, &p);
            // The best of a fine barycentric sampling is no nearer (to its spacing).
            let mut best = Real::INFINITY;
            for i in 0..=m {
                for j in 0..=m - i {
                    let (u, v) = (i as Real / m as Real, j as Real / m as Real);
                    let s = t.a + (t.b - t.a) * u + (t.c - t.a) * v;
                    best = best.min((p - s).norm());
                }
            }
            let d = (p - q).norm();
            assert!(d <= best + 1e-12 && d > best - 4e-3, "{d} vs {best}");
        }
    }

    #[test]
    fn a_flat_mesh_pushes_once_over_its_shared_edge() {
        let m = square();
        let r = 0.01;
        let mut out = [(0, m.closest(&Vector::zeros())); MAX_MESH_HITS];
        // Over the middle of one triangle, over the shared diagonal, and over the shared
        // corner at the origin's diagonal end (1, 1): one hit each, straight up, at its height.
        for p in [
            Vector::new(0.7, 0.2, 0.006),
            Vector::new(0.5, 0.5, 0.006),
            Vector::new(0.3, 0.3 + 1e-4, 0.006),
            Vector::new(1.0, 1.0, 0.006),
        ] {
            let n = m.hits(&p, r, &mut out);
            assert_eq!(n, 1, "at {p}");
            assert!((out[0].1.dist - 0.006).abs() < 1e-15);
            assert!((out[0].1.n - Vector::new(0.0, 0.0, 1.0)).norm() < 1e-12);
        }
        // Past the corner (1, 1), outside the square: one edge hit from the corner.
        let p = Vector::new(1.004, 1.003, 0.0);
        assert_eq!(m.hits(&p, r, &mut out), 1);
        assert_eq!(out[0].1.part, WallPart::Edge);
        assert!((out[0].1.dist - 0.005).abs() < 1e-12);
        // Out of reach.
        assert_eq!(m.hits(&Vector::new(0.5, 0.5, 0.02), r, &mut out), 0);
        // A fine flat mesh, squares of a third of the radius: one hit wherever the bean is,
        // though a dozen triangles come within its radius.
        let (a, k) = (r / 3.0, 12);
        let v = |i: usize, j: usize| Vector::new(i as Real * a, j as Real * a, 0.0);
        let fine: Vec<[Vector; 3]> = (0..k * k)
            .flat_map(|q| {
                let (i, j) = (q % k, q / k);
                [
                    [v(i, j), v(i + 1, j), v(i + 1, j + 1)],
                    [v(i, j), v(i + 1, j + 1), v(i, j + 1)],
                ]
            })
            .collect();
        let fine = Mesh::new(&fine, 0.015).unwrap();
        let mut rng = crate::math::rng::Rng::new(5);
        for _ in 0..200 {
            let p = Vector::new(
                (0.3 + 0.4 * rng.uniform()) * k as Real * a,
                (0.3 + 0.4 * rng.uniform()) * k as Real * a,
                0.8 * r,
            );
            assert_eq!(fine.hits(&p, r, &mut out), 1, "at {p}");
            assert!((out[0].1.dist - 0.8 * r).abs() < 1e-15);
        }
        assert_eq!(m.closest(&Vector::new(0.5, 0.5, 0.3)).dist, 0.05);
        assert!((m.closest(&Vector::new(0.5, 0.5, 0.03)).dist - 0.03).abs() < 1e-15);
    }

    #[test]
    fn a_concave_fold_pushes_from_both_faces_a_convex_one_once() {
        // Two unit squares meeting at the x axis at 90 degrees: the floor z = 0 (y > 0) and
        // the wall y = 0 (z > 0), as four triangles.
        let v = |x: Real, y: Real, z: Real| Vector::new(x, y, z);
        let m = Mesh::new(
            &[
                [v(0., 0., 0.), v(1., 0., 0.), v(1., 1., 0.)],
                [v(0., 0., 0.), v(1., 1., 0.), v(0., 1., 0.)],
                [v(0., 0., 0.), v(1., 0., 1.), v(1., 0., 0.)],
                [v(0., 0., 0.), v(0., 0., 1.), v(1., 0., 1.)],
            ],
            0.05,
        )
        .unwrap();
        let mut out = [(0, m.closest(&Vector::zeros())); MAX_MESH_HITS];
        // In the fold (y > 0, z > 0): the floor and the wall, each along its normal.
        let n = m.hits(&v(0.5, 0.004, 0.005), 0.01, &mut out);
        assert_eq!(n, 2);
        let mut normals: Vec<Vector> = out[..n].iter().map(|h| h.1.n).collect();
        normals.sort_by(|a, b| a.z.total_cmp(&b.z));
        assert!((normals[0] - v(0., 1., 0.)).norm() < 1e-12, "{normals:?}");
        assert!((normals[1] - v(0., 0., 1.)).norm() < 1e-12, "{normals:?}");
        // Round the outside of the fold (y < 0, z < 0): the shared edge once, along the line
        // from it.
        let p = v(0.5, -0.003, -0.004);
        assert_eq!(m.hits(&p, 0.01, &mut out), 1);
        assert_eq!(out[0].1.part, WallPart::Edge);
        assert!((out[0].1.n - v(0., -0.6, -0.8)).norm() < 1e-12);
        assert!((out[0].1.dist - 0.005).abs() < 1e-12);
    }

    /// A cone frustum about the z axis from radius r0 at z = 0 to r1 at z = h, `k` facets,
    /// its rings' corners on the circles.
    fn frustum(r0: Real, r1: Real, h: Real, k: usize) -> Vec<[Vector; 3]> {
        let ring = |r: Real, z: Real, i: usize| {
            let a = 2.0 * PI * i as Real / k as Real;
            Vector::new(r * a.cos(), r * a.sin(), z)
        };
        (0..k)
            .flat_map(|i| {
                let (p, q) = (ring(r0, 0.0, i), ring(r0, 0.0, i + 1));
                let (s, t) = (ring(r1, h, i), ring(r1, h, i + 1));
                [[p, q, t], [p, t, s]]
            })
            .collect()
    }

    #[test]
    fn bands_of_a_faceted_cone_add_up_to_its_area() {
        let (r0, r1, h, k) = (0.015, 0.05, 0.035, 48);
        let m = Mesh::new(&frustum(r0, r1, h, k), 0.005).unwrap();
        assert!((m.extent() - h).abs() < 1e-15);
        let total = m.band_area(0.0, h);
        let exact: Real = frustum(r0, r1, h, k)
            .iter()
            .map(|t| 0.5 * (t[1] - t[0]).cross(&(t[2] - t[0])).norm())
            .sum();
        assert!((total - exact).abs() < 1e-12 * exact);
        let sum: Real = (0..10)
            .map(|i| m.band_area(h * i as Real / 10.0, h * (i + 1) as Real / 10.0))
            .sum();
        assert!((sum - exact).abs() < 1e-12 * exact);
        // Against the round cone, pi (r0 + r1) times the slant: within the facets' shortfall.
        let slant = ((r1 - r0).powi(2) + h * h).sqrt();
        let round = PI * (r0 + r1) * slant;
        assert!(total < round && total > 0.99 * round, "{total} vs {round}");
    }

    #[test]
    fn the_grid_finds_what_every_triangle_finds() {
        // A fine faceted cone and points all about it: the grid's nearest within the reach is
        // the nearest of all triangles.
        let tris = frustum(0.015, 0.05, 0.035, 40);
        let reach = 0.0055;
        let m = Mesh::new(&tris, reach).unwrap();
        let mut rng = crate::math::rng::Rng::new(11);
        let (mut inside, mut outside) = (0, 0);
        for _ in 0..3000 {
            let p = Vector::new(
                (rng.uniform() - 0.5) * 0.12,
                (rng.uniform() - 0.5) * 0.12,
                rng.uniform() * 0.05 - 0.008,
            );
            let brute = (0..m.len())
                .map(|k| m.hit_of(k, &p).0.dist)
                .fold(Real::INFINITY, Real::min);
            let got = m.closest(&p).dist;
            if brute < reach {
                assert_eq!(got, brute, "at {p}");
                inside += 1;
            } else {
                assert!(got == reach && brute >= reach, "at {p}: {got} vs {brute}");
                outside += 1;
            }
        }
        assert!(inside > 200 && outside > 200, "{inside} {outside}");
    }

    #[test]
    fn crossings_and_bad_triangles() {
        let m = square();
        assert!(m.crossed(
            &Vector::new(0.5, 0.2, 0.001),
            &Vector::new(0.5, 0.2, -0.001)
        ));
        assert!(!m.crossed(
            &Vector::new(1.5, 0.2, 0.001),
            &Vector::new(1.5, 0.2, -0.001)
        ));
        let o = Vector::zeros();
        let line = [o, Vector::new(1.0, 0.0, 0.0), Vector::new(2.0, 0.0, 0.0)];
        let e = Mesh::new(&[line], 0.01).unwrap_err();
        assert!(
            e.contains("none of the mesh's 1") && e.contains("area"),
            "{e}"
        );
        assert!(Mesh::new(&[], 0.01).unwrap_err().contains("no triangle"));
        // A sliver among good triangles is left out and counted.
        let t = [o, Vector::new(1.0, 0.0, 0.0), Vector::new(0.0, 1.0, 0.0)];
        let m = Mesh::new(&[t, line, t.map(|v| v + Vector::new(0.0, 0.0, 1.0))], 0.01).unwrap();
        assert_eq!((m.len(), m.skipped()), (2, 1));
        let nan = [
            o,
            Vector::new(Real::NAN, 0.0, 0.0),
            Vector::new(0.0, 1.0, 0.0),
        ];
        let e = Mesh::new(&[t, nan], 0.01).unwrap_err();
        assert!(e.contains("triangle 1") && e.contains("finite"), "{e}");
        // The same face twice pushes once; a thin floor of a square kilometre keeps its grid
        // within bounds.
        let m = Mesh::new(&[t, t], 0.01).unwrap();
        let mut out = [(0, m.closest(&o)); MAX_MESH_HITS];
        assert_eq!(m.hits(&Vector::new(0.2, 0.2, 0.005), 0.01, &mut out), 1);
        let km = [
            o,
            Vector::new(1000.0, 0.0, 0.0),
            Vector::new(0.0, 1000.0, 0.0),
        ];
        let m = Mesh::new(&[km], 0.005).unwrap();
        assert_eq!(m.hits(&Vector::new(10.0, 20.0, 0.004), 0.005, &mut out), 1);
        assert!((out[0].1.dist - 0.004).abs() < 1e-12);
    }
}
