//! Walls: shapes behind one interface (after MercuryDPM's wall classes and LAMMPS's wall
//! styles), each with its own material (Table 1's particle-wall column) and velocity.
//!
//! A [`Wall`] is a named [`Shape`] that answers, for a particle centre, where it is closest
//! ([`Wall::closest`]: the unit normal from the wall to the centre, the distance, a wall-local
//! coordinate for the pressure bins, and whether the closest point is on a face or at a
//! vertex), whether a straight path went through it ([`Wall::crossed`], tunnelling), its
//! bounding box (the wall masks) and its outline (the recording). The shapes, one file each:
//! the segment (2-D, the paper's walls, [`segment`]); in 3-D the rectangle ([`rectangle`]) and
//! the round walls of a round silo about a vertical axis ([`round`]: what they share): the
//! cylinder ([`cylinder`], touched from inside), the cone frustum of a hopper ([`cone`]) and the
//! disc or annulus of a gate or a flat bottom ([`disc`]), and the triangle mesh read from an STL
//! file ([`mesh`], [`stl`]), which alone may give a bean several contacts.
//!
//! In a step the wall loop ([`contacts`]) turns a hit into a force with
//! [`crate::contact::contact_force`]; the tangential spring of a particle-wall contact is kept
//! per particle, keyed by wall index. The forces on the walls are recorded for the pressure
//! ([`forces`]).

#[cfg(dim3)]
pub mod cone;
pub mod contacts;
#[cfg(dim3)]
pub mod cylinder;
#[cfg(dim3)]
pub mod disc;
#[cfg(dim3)]
pub mod facets;
pub mod forces;
#[cfg(dim3)]
pub mod mesh;
#[cfg(dim3)]
pub mod rectangle;
#[cfg(dim3)]
pub mod round;
#[cfg(not(dim3))]
pub mod segment;
pub mod stl;

use crate::math::{Real, Vector};
#[cfg(dim3)]
use cone::Cone;
#[cfg(dim3)]
use cylinder::Cylinder;
#[cfg(dim3)]
use disc::Disc;
#[cfg(dim3)]
use mesh::Mesh;
#[cfg(dim3)]
use rectangle::Rectangle;
#[cfg(dim3)]
use round::Circle;
#[cfg(not(dim3))]
use segment::Segment;

/// Most contacts one bean has with one wall (a mesh's several, [`Wall::hits`]).
#[cfg(dim3)]
pub const HITS_PER_WALL: usize = mesh::MAX_MESH_HITS;
/// Most contacts one bean has with one wall (one in 2-D).
#[cfg(not(dim3))]
pub const HITS_PER_WALL: usize = 1;

/// Which part of a wall a particle is closest to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WallPart {
    /// A face (a segment's middle: the paper's condition (iii)).
    Face,
    /// Vertex `k` of the shape (a segment's ends a and b: conditions (ii) and (i)).
    Vertex(u8),
    /// An edge of a face (3-D shapes).
    Edge,
    /// Rim circle `k` of a round wall (3-D): a cylinder's or a cone's lower (0) or upper (1)
    /// end, a disc's inner (0) or outer (1) edge.
    Rim(u8),
}

/// Where a particle is closest to a wall.
#[derive(Clone, Copy, Debug)]
pub struct WallHit {
    /// Unit normal from the wall towards the particle centre.
    pub n: Vector,
    /// Distance from the centre to the wall (m).
    pub dist: Real,
    /// The wall-local coordinate of the closest point (m), 0..[`Wall::extent`]: along a
    /// segment from `a` (the paper's y_n, clamped), along a rectangle's first edge, the height
    /// above a cylinder's or a cone's lower end, a disc's radius.
    pub s: Real,
    /// Which part of the wall.
    pub part: WallPart,
}

impl WallHit {
    /// A placeholder (no contact), to fill arrays of hits.
    pub fn none() -> Self {
        WallHit {
            n: Vector::zeros(),
            dist: Real::INFINITY,
            s: 0.0,
            part: WallPart::Face,
        }
    }
}

/// The geometry of a wall.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// A segment (2-D).
    #[cfg(not(dim3))]
    Segment(Segment),
    /// A rectangle (3-D).
    #[cfg(dim3)]
    Rectangle(Rectangle),
    /// A vertical cylinder, touched from inside (3-D).
    #[cfg(dim3)]
    Cylinder(Cylinder),
    /// A cone frustum about a vertical axis, touched from inside (3-D).
    #[cfg(dim3)]
    Cone(Cone),
    /// A horizontal disc or annulus (3-D).
    #[cfg(dim3)]
    Disc(Disc),
    /// A triangle mesh (3-D).
    #[cfg(dim3)]
    Mesh(Mesh),
}

/// Bits of a wall contact's key ([`contact_key`]) that hold the wall's index.
pub const KEY_WALL_BITS: u32 = 10;

/// The key a wall contact's springs are kept under: the wall's index `w` for a wall that gives
/// one contact, and with a mesh's triangle `part` (its index plus one) in the bits above
/// [`KEY_WALL_BITS`] (the reader keeps a mesh's index below 2^10 and its triangles below
/// [`mesh::MAX_TRIANGLES`]).
#[inline(always)]
pub fn contact_key(w: usize, part: u32) -> u32 {
    debug_assert!(
        part == 0 || w < 1 << KEY_WALL_BITS,
        "wall {w} of a mesh scene"
    );
    w as u32 | part << KEY_WALL_BITS
}

/// A wall: a shape with a name, a velocity and an on/off state.
#[derive(Clone, Debug)]
pub struct Wall {
    /// Name, used in the recording and in summaries.
    pub name: String,
    /// Its geometry.
    pub shape: Shape,
    /// Wall velocity v_w (m/s), eq. 13 and 17.
    pub vel: Vector,
    /// Inactive walls (an open gate) take part in no contact.
    pub active: bool,
    /// Per vertex (bit k), or per rim circle of a round wall (bit k for [`WallPart::Rim`]`(k)`),
    /// another wall shares it (for the corner rule of the wall contacts).
    pub shared: u8,
}

impl Wall {
    /// A static, active wall of the given shape.
    pub fn of(name: impl Into<String>, shape: Shape) -> Self {
        Wall {
            name: name.into(),
            shape,
            vel: Vector::zeros(),
            active: true,
            shared: 0,
        }
    }

    /// A static, active segment from `a` to `b` (2-D).
    #[cfg(not(dim3))]
    pub fn new(name: impl Into<String>, a: Vector, b: Vector) -> Self {
        Wall::of(name, Shape::Segment(Segment::new(a, b)))
    }

    /// A static, active rectangle with a corner at `corner` and the perpendicular edges
    /// `edge_a`, `edge_b` from it (m) (3-D).
    #[cfg(dim3)]
    pub fn rectangle(
        name: impl Into<String>,
        corner: Vector,
        edge_a: Vector,
        edge_b: Vector,
    ) -> Self {
        Wall::of(
            name,
            Shape::Rectangle(Rectangle::new(corner, edge_a, edge_b)),
        )
    }

    /// A static, active vertical cylinder of radius `radius` about the axis through `axis`
    /// (its height is not used), from height `z0` up to `z1` (m), touched from inside (3-D).
    #[cfg(dim3)]
    pub fn cylinder(
        name: impl Into<String>,
        axis: Vector,
        radius: Real,
        (z0, z1): (Real, Real),
    ) -> Self {
        Wall::of(name, Shape::Cylinder(Cylinder::new(axis, radius, z0, z1)))
    }

    /// A static, active cone frustum about the vertical axis through `axis`: radius `r0` at
    /// height `z0` to `r1` at `z1` (m), touched from inside (3-D).
    #[cfg(dim3)]
    pub fn cone(
        name: impl Into<String>,
        axis: Vector,
        lower: (Real, Real),
        upper: (Real, Real),
    ) -> Self {
        Wall::of(name, Shape::Cone(Cone::new(axis, lower, upper)))
    }

    /// A static, active triangle-mesh wall (3-D).
    #[cfg(dim3)]
    pub fn mesh(name: impl Into<String>, mesh: Mesh) -> Self {
        Wall::of(name, Shape::Mesh(mesh))
    }

    /// Whether the wall is a triangle mesh (which may give a bean several contacts).
    #[inline(always)]
    pub fn is_mesh(&self) -> bool {
        #[cfg(dim3)]
        if let Shape::Mesh(_) = &self.shape {
            return true;
        }
        false
    }

    /// The triangles to draw (m): a mesh's, none for any other shape.
    pub fn triangles(&self) -> Vec<[Vector; 3]> {
        match &self.shape {
            #[cfg(dim3)]
            Shape::Mesh(m) => m.triangles().collect(),
            _ => Vec::new(),
        }
    }

    /// A static, active horizontal annulus between the radii `ri` (0 for a full disc) and `ro`
    /// about the vertical axis through `axis`, at height `z` (m) (3-D).
    #[cfg(dim3)]
    pub fn disc(name: impl Into<String>, axis: Vector, z: Real, (ri, ro): (Real, Real)) -> Self {
        Wall::of(name, Shape::Disc(Disc::new(axis, z, ri, ro)))
    }

    /// Where the particle centre `x` is closest to the wall.
    #[inline(always)]
    pub fn closest(&self, x: &Vector) -> WallHit {
        match &self.shape {
            #[cfg(not(dim3))]
            Shape::Segment(s) => s.closest(x),
            #[cfg(dim3)]
            Shape::Rectangle(r) => r.closest(x),
            #[cfg(dim3)]
            Shape::Cylinder(c) => c.closest(x),
            #[cfg(dim3)]
            Shape::Cone(c) => c.closest(x),
            #[cfg(dim3)]
            Shape::Disc(d) => d.closest(x),
            #[cfg(dim3)]
            Shape::Mesh(m) => m.closest(x),
        }
    }

    /// The contacts of a bean of radius `r` centred at `x` with the wall: each with the part
    /// of its [`contact_key`] (0 for a wall that gives one contact, a mesh's triangle plus
    /// one) and its hit, into `out`; returns how many (a mesh's several, else 0 or 1).
    #[inline(always)]
    pub fn hits(&self, x: &Vector, r: Real, out: &mut [(u32, WallHit); HITS_PER_WALL]) -> usize {
        #[cfg(dim3)]
        if let Shape::Mesh(m) = &self.shape {
            let n = m.hits(x, r, out);
            for o in &mut out[..n] {
                o.0 += 1;
            }
            return n;
        }
        let h = self.closest(x);
        out[0] = (0, h);
        (h.dist < r) as usize
    }

    /// Whether the straight path from `from` to `to` goes through a face of the wall.
    pub fn crossed(&self, from: &Vector, to: &Vector) -> bool {
        match &self.shape {
            #[cfg(not(dim3))]
            Shape::Segment(s) => s.crossed(from, to),
            #[cfg(dim3)]
            Shape::Rectangle(r) => r.crossed(from, to),
            #[cfg(dim3)]
            Shape::Cylinder(c) => c.crossed(from, to),
            #[cfg(dim3)]
            Shape::Cone(c) => c.crossed(from, to),
            #[cfg(dim3)]
            Shape::Disc(d) => d.crossed(from, to),
            #[cfg(dim3)]
            Shape::Mesh(m) => m.crossed(from, to),
        }
    }

    /// [`Wall::crossed`] for the contact of key part `part` ([`Wall::hits`]): a mesh's
    /// triangle alone (the one now touched), any other wall whole.
    #[inline(always)]
    pub fn crossed_at(&self, part: u32, from: &Vector, to: &Vector) -> bool {
        #[cfg(dim3)]
        if let (Shape::Mesh(m), true) = (&self.shape, part > 0) {
            return m.crossed_triangle(part as usize - 1, from, to);
        }
        let _ = part;
        self.crossed(from, to)
    }

    /// Vertex `k` of the shape (a segment's ends, a rectangle's corners), if it has one (a
    /// round wall has none: its ends are rims, [`Wall::rim`]).
    #[inline(always)]
    pub fn vertex(&self, k: usize) -> Option<Vector> {
        match &self.shape {
            #[cfg(not(dim3))]
            Shape::Segment(s) => s.vertices().get(k).copied(),
            #[cfg(dim3)]
            Shape::Rectangle(r) => r.corners().get(k).copied(),
            #[cfg(dim3)]
            Shape::Cylinder(_) | Shape::Cone(_) | Shape::Disc(_) | Shape::Mesh(_) => None,
        }
    }

    /// Rim circle `k` of a round wall ([`WallPart::Rim`]), if it has one of nonzero radius.
    #[cfg(dim3)]
    pub fn rim(&self, k: usize) -> Option<Circle> {
        match &self.shape {
            Shape::Rectangle(_) | Shape::Mesh(_) => None,
            Shape::Cylinder(c) => c.rim(k),
            Shape::Cone(c) => c.rim(k),
            Shape::Disc(d) => d.rim(k),
        }
    }

    /// The rim circles, by index (empty for a shape without them).
    #[cfg(dim3)]
    fn rims(&self) -> [Option<Circle>; 2] {
        [self.rim(0), self.rim(1)]
    }

    /// The vertices of the shape.
    pub fn vertices(&self) -> impl Iterator<Item = Vector> + '_ {
        (0..).map_while(|k| self.vertex(k))
    }

    /// The box that holds the wall: its lower and upper corners (m).
    #[inline(always)]
    pub fn bounds(&self) -> (Vector, Vector) {
        match &self.shape {
            #[cfg(dim3)]
            Shape::Cylinder(c) => return c.bounds(),
            #[cfg(dim3)]
            Shape::Cone(c) => return c.bounds(),
            #[cfg(dim3)]
            Shape::Disc(d) => return d.bounds(),
            #[cfg(dim3)]
            Shape::Mesh(m) => return m.bounds(),
            _ => {}
        }
        self.vertices().fold(
            (
                Vector::repeat(Real::INFINITY),
                Vector::repeat(Real::NEG_INFINITY),
            ),
            |(lo, hi), v| (lo.inf(&v), hi.sup(&v)),
        )
    }

    /// The range of the wall-local coordinate [`WallHit::s`]: 0..extent (m).
    pub fn extent(&self) -> Real {
        match &self.shape {
            #[cfg(not(dim3))]
            Shape::Segment(s) => s.len,
            #[cfg(dim3)]
            Shape::Rectangle(r) => r.len_a,
            #[cfg(dim3)]
            Shape::Cylinder(c) => c.z1 - c.z0,
            #[cfg(dim3)]
            Shape::Cone(c) => c.z1 - c.z0,
            #[cfg(dim3)]
            Shape::Disc(d) => d.ro,
            #[cfg(dim3)]
            Shape::Mesh(m) => m.extent(),
        }
    }

    /// The area of the wall between the coordinates `s0` and `s1` (m^2), in 3-D: a band of a
    /// rectangle across its second edge, of a cylinder 2 pi R (s1 - s0), of a cone between
    /// those heights pi (r(s0) + r(s1)) times its slant length, of a disc the annulus between
    /// those radii (within ri..ro). None for a 2-D segment, whose pressure needs the slice
    /// thickness.
    pub fn band_area(&self, s0: Real, s1: Real) -> Option<Real> {
        let _ = (s0, s1);
        match &self.shape {
            #[cfg(not(dim3))]
            Shape::Segment(_) => None,
            #[cfg(dim3)]
            Shape::Rectangle(r) => Some(r.len_b * (s1 - s0)),
            #[cfg(dim3)]
            Shape::Cylinder(c) => Some(2.0 * crate::math::PI * c.radius * (s1 - s0)),
            #[cfg(dim3)]
            Shape::Cone(c) => {
                let (ra, rb) = (c.radius_at(c.z0 + s0), c.radius_at(c.z0 + s1));
                Some(crate::math::PI * (ra + rb) * (s1 - s0) / c.t.1)
            }
            #[cfg(dim3)]
            Shape::Disc(d) => {
                let (a, b) = (s0.max(d.ri), s1.min(d.ro));
                Some(crate::math::PI * (b * b - a * a).max(0.0))
            }
            #[cfg(dim3)]
            Shape::Mesh(m) => Some(m.band_area(s0, s1)),
        }
    }

    /// The point of the wall at coordinate `s` along [`Wall::direction`] (m): on a round
    /// wall, on its generator (a disc's radius) at azimuth 0 (+x).
    pub fn point_at(&self, s: Real) -> Vector {
        match &self.shape {
            #[cfg(not(dim3))]
            Shape::Segment(seg) => seg.a + seg.t * s,
            #[cfg(dim3)]
            Shape::Rectangle(r) => r.corner + r.ua * s,
            #[cfg(dim3)]
            Shape::Cylinder(c) => c.point_at(s),
            #[cfg(dim3)]
            Shape::Cone(c) => c.point_at(s),
            #[cfg(dim3)]
            Shape::Disc(d) => d.point_at(s),
            #[cfg(dim3)]
            Shape::Mesh(m) => m.point_at(s),
        }
    }

    /// The direction along which the wall coordinate grows and the shear force is counted
    /// (unit): a segment from `a` to `b`; on a round wall, at azimuth 0 (+x) (see
    /// [`Wall::direction_at`]).
    #[inline(always)]
    pub fn direction(&self) -> Vector {
        self.direction_at(&self.point_at(0.0))
    }

    /// The direction of [`Wall::direction`] where the centre `x` touches the wall: a round
    /// wall's generator in the meridian plane of `x`, upwards (a disc's radius, outwards).
    #[inline(always)]
    pub fn direction_at(&self, x: &Vector) -> Vector {
        let _ = x;
        match &self.shape {
            #[cfg(not(dim3))]
            Shape::Segment(s) => s.t,
            #[cfg(dim3)]
            Shape::Rectangle(r) => r.ua,
            #[cfg(dim3)]
            Shape::Cylinder(_) => crate::math::along_up(1.0),
            #[cfg(dim3)]
            Shape::Cone(c) => c.direction_at(x),
            #[cfg(dim3)]
            Shape::Disc(d) => d.direction_at(x),
            #[cfg(dim3)]
            Shape::Mesh(_) => Mesh::direction_of(&self.closest(x)),
        }
    }

    /// [`Wall::direction_at`] for the hit `h` of the centre `x`: a mesh's from the hit's
    /// normal (its triangle's upward direction), any other wall's at `x`.
    #[inline(always)]
    pub fn direction_of(&self, h: &WallHit, x: &Vector) -> Vector {
        #[cfg(dim3)]
        if let Shape::Mesh(_) = &self.shape {
            return Mesh::direction_of(h);
        }
        let _ = h;
        self.direction_at(x)
    }

    /// The outline to draw: a segment's two ends, a rectangle's corners closed, a round wall's
    /// rims with four generators (one polyline); none for a mesh, drawn by its triangles.
    pub fn outline(&self) -> Vec<Vector> {
        match &self.shape {
            #[cfg(dim3)]
            Shape::Mesh(_) => return Vec::new(),
            #[cfg(dim3)]
            Shape::Cylinder(c) => return c.outline(),
            #[cfg(dim3)]
            Shape::Cone(c) => return c.outline(),
            #[cfg(dim3)]
            Shape::Disc(d) => return d.outline(),
            _ => {}
        }
        let mut v: Vec<Vector> = self.vertices().collect();
        if v.len() > 2 {
            v.push(v[0]);
        }
        v
    }

    /// Whether another wall shares the vertex or the rim a hit touches (false for any other
    /// hit).
    #[inline(always)]
    pub fn end_is_shared(&self, part: WallPart) -> bool {
        match part {
            WallPart::Vertex(k) | WallPart::Rim(k) => self.shared & (1 << k) != 0,
            _ => false,
        }
    }

    /// The end point the hit `h` of the centre `x` touches, if it touches one: the vertex, or
    /// the closest point of the rim (`x - n dist`).
    #[inline(always)]
    pub fn end_point(&self, h: &WallHit, x: &Vector) -> Option<Vector> {
        match h.part {
            WallPart::Vertex(k) => self.vertex(k as usize),
            WallPart::Rim(_) => Some(x - h.n * h.dist),
            _ => None,
        }
    }

    /// Whether `pt` is one of the wall's vertices (within a picometre), or lies on one of its
    /// rims (within a nanometre).
    pub fn has_vertex(&self, pt: &Vector) -> bool {
        #[cfg(dim3)]
        if self.rims().iter().flatten().any(|c| c.holds(pt)) {
            return true;
        }
        self.vertices().any(|v| (v - pt).norm() < 1e-12)
    }
}

/// All walls of a scene.
#[derive(Clone, Debug, Default)]
pub struct Walls {
    /// The walls, by index.
    pub list: Vec<Wall>,
}

impl Walls {
    /// Adds a wall and returns its index.
    pub fn push(&mut self, w: Wall) -> usize {
        self.list.push(w);
        self.update_shared();
        self.list.len() - 1
    }

    /// Recomputes which vertices (and rims of round walls) are shared between walls (for the
    /// corner rule).
    pub fn update_shared(&mut self) {
        let eps = 1e-9;
        let verts: Vec<Vec<Vector>> = self.list.iter().map(|w| w.vertices().collect()).collect();
        #[cfg(dim3)]
        let rims: Vec<[Option<Circle>; 2]> = self.list.iter().map(|w| w.rims()).collect();
        for (i, wall) in self.list.iter_mut().enumerate() {
            let mut shared = 0u8;
            for (k, v) in verts[i].iter().enumerate() {
                let elsewhere = verts
                    .iter()
                    .enumerate()
                    .any(|(j, vs)| j != i && vs.iter().any(|p| (p - v).norm() < eps));
                shared |= (elsewhere as u8) << k;
            }
            #[cfg(dim3)]
            for (k, c) in rims[i].iter().enumerate() {
                let Some(c) = c else { continue };
                let elsewhere = rims
                    .iter()
                    .enumerate()
                    .any(|(j, cs)| j != i && cs.iter().flatten().any(|o| o.same(c)));
                shared |= (elsewhere as u8) << k;
            }
            wall.shared = shared;
        }
    }

    /// Number of walls.
    pub fn len(&self) -> usize {
        self.list.len()
    }

    /// True when there is no wall.
    pub fn is_empty(&self) -> bool {
        self.list.is_empty()
    }

    /// Index of the wall with this name.
    pub fn find(&self, name: &str) -> Option<usize> {
        self.list.iter().position(|w| w.name == name)
    }
}

#[cfg(all(test, dim3))]
mod tests {
    use super::*;
    use crate::math::PI;

    #[test]
    fn bands_add_up_to_the_surface_area() {
        let o = Vector::zeros();
        // A cylinder 2 pi R H, a frustum pi (r0 + r1) L, an annulus pi (ro^2 - ri^2).
        let walls = [
            (
                Wall::cylinder("c", o, 0.05, (0.1, 0.3)),
                2.0 * PI * 0.05 * 0.2,
            ),
            (
                Wall::cone("k", o, (0.015, 0.0), (0.05, 0.035)),
                PI * 0.065 * 0.035 * 2f64.sqrt(),
            ),
            (
                Wall::disc("d", o, 0.2, (0.01, 0.05)),
                PI * (0.05f64.powi(2) - 0.0001),
            ),
        ];
        for (w, area) in walls {
            let e = w.extent();
            let sum: Real = (0..7)
                .map(|i| {
                    w.band_area(e * i as Real / 7.0, e * (i + 1) as Real / 7.0)
                        .unwrap()
                })
                .sum();
            assert!(
                (sum - area).abs() < 1e-12 * area,
                "{}: {sum} vs {area}",
                w.name
            );
            assert!((w.band_area(0.0, e).unwrap() - area).abs() < 1e-12 * area);
        }
        // The band of a disc over its hole holds none of it.
        let d = Wall::disc("d", o, 0.0, (0.01, 0.05));
        assert_eq!(d.band_area(0.0, 0.005), Some(0.0));
    }
}
