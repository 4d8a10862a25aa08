//! Walls: shapes behind one interface (after MercuryDPM's wall classes and LAMMPS's wall
//! styles), each with its own material (Table 1's particle-wall column) and velocity.
//!
//! A [`Wall`] is a named [`Shape`] that answers, for a particle centre, where it is closest
//! ([`Wall::closest`]: the unit normal from the wall to the centre, the distance, a wall-local
//! coordinate for the pressure bins, and whether the closest point is on a face or at a
//! vertex), whether a straight path went through it ([`Wall::crossed`], tunnelling), its
//! bounding box (the wall masks) and its outline (the recording). The shapes, one file each:
//! the segment (2-D, the paper's walls, [`segment`]) and the rectangle (3-D, [`rectangle`]);
//! cylinders, cones and discs join as further variants of [`Shape`].
//!
//! In a step the wall loop ([`contacts`]) turns a hit into a force with
//! [`crate::contact::contact_force`]; the tangential spring of a particle-wall contact is kept
//! per particle, keyed by wall index. The forces on the walls are recorded for the pressure
//! ([`forces`]).

pub mod contacts;
pub mod forces;
#[cfg(dim3)]
pub mod rectangle;
#[cfg(not(dim3))]
pub mod segment;

use crate::math::{Real, Vector};
#[cfg(dim3)]
use rectangle::Rectangle;
#[cfg(not(dim3))]
use segment::Segment;

/// Which part of a wall a particle is closest to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WallPart {
    /// A face (a segment's middle: the paper's condition (iii)).
    Face,
    /// Vertex `k` of the shape (a segment's ends a and b: conditions (ii) and (i)).
    Vertex(u8),
    /// An edge of a face (3-D shapes).
    Edge,
}

/// Where a particle is closest to a wall.
#[derive(Clone, Copy, Debug)]
pub struct WallHit {
    /// Unit normal from the wall towards the particle centre.
    pub n: Vector,
    /// Distance from the centre to the wall (m).
    pub dist: Real,
    /// The wall-local coordinate of the closest point (m), 0..[`Wall::extent`]: along a
    /// segment from `a` (the paper's y_n, clamped).
    pub s: Real,
    /// Which part of the wall.
    pub part: WallPart,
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
    /// Per vertex (bit k), another wall shares it (for the corner rule of the wall contacts).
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

    /// Where the particle centre `x` is closest to the wall.
    #[inline(always)]
    pub fn closest(&self, x: &Vector) -> WallHit {
        match &self.shape {
            #[cfg(not(dim3))]
            Shape::Segment(s) => s.closest(x),
            #[cfg(dim3)]
            Shape::Rectangle(r) => r.closest(x),
        }
    }

    /// Whether the straight path from `from` to `to` goes through a face of the wall.
    pub fn crossed(&self, from: &Vector, to: &Vector) -> bool {
        match &self.shape {
            #[cfg(not(dim3))]
            Shape::Segment(s) => s.crossed(from, to),
            #[cfg(dim3)]
            Shape::Rectangle(r) => r.crossed(from, to),
        }
    }

    /// Vertex `k` of the shape (a segment's ends, a rectangle's corners), if it has one.
    #[inline(always)]
    pub fn vertex(&self, k: usize) -> Option<Vector> {
        match &self.shape {
            #[cfg(not(dim3))]
            Shape::Segment(s) => s.vertices().get(k).copied(),
            #[cfg(dim3)]
            Shape::Rectangle(r) => r.corners().get(k).copied(),
        }
    }

    /// The vertices of the shape.
    pub fn vertices(&self) -> impl Iterator<Item = Vector> + '_ {
        (0..).map_while(|k| self.vertex(k))
    }

    /// The box that holds the wall: its lower and upper corners (m).
    #[inline(always)]
    pub fn bounds(&self) -> (Vector, Vector) {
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
        }
    }

    /// The point of the wall at coordinate `s` along [`Wall::direction`] (m).
    pub fn point_at(&self, s: Real) -> Vector {
        match &self.shape {
            #[cfg(not(dim3))]
            Shape::Segment(seg) => seg.a + seg.t * s,
            #[cfg(dim3)]
            Shape::Rectangle(r) => r.corner + r.ua * s,
        }
    }

    /// The direction along which the wall coordinate grows and the shear force is counted
    /// (unit): a segment from `a` to `b`.
    #[inline(always)]
    pub fn direction(&self) -> Vector {
        match &self.shape {
            #[cfg(not(dim3))]
            Shape::Segment(s) => s.t,
            #[cfg(dim3)]
            Shape::Rectangle(r) => r.ua,
        }
    }

    /// The outline to draw: a segment's two ends, a rectangle's corners closed.
    pub fn outline(&self) -> Vec<Vector> {
        let mut v: Vec<Vector> = self.vertices().collect();
        if v.len() > 2 {
            v.push(v[0]);
        }
        v
    }

    /// Whether another wall shares the vertex a hit touches (false for any other hit).
    #[inline(always)]
    pub fn end_is_shared(&self, part: WallPart) -> bool {
        match part {
            WallPart::Vertex(k) => self.shared & (1 << k) != 0,
            _ => false,
        }
    }

    /// The vertex a hit touches, if it touches one.
    #[inline(always)]
    pub fn end_point(&self, part: WallPart) -> Option<Vector> {
        match part {
            WallPart::Vertex(k) => self.vertex(k as usize),
            _ => None,
        }
    }

    /// Whether `pt` is one of the wall's vertices (within a picometre).
    pub fn has_vertex(&self, pt: &Vector) -> bool {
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

    /// Recomputes which vertices are shared between walls (for the corner rule).
    pub fn update_shared(&mut self) {
        let eps = 1e-9;
        let verts: Vec<Vec<Vector>> = self.list.iter().map(|w| w.vertices().collect()).collect();
        for (i, wall) in self.list.iter_mut().enumerate() {
            let mut shared = 0u8;
            for (k, v) in verts[i].iter().enumerate() {
                let elsewhere = verts
                    .iter()
                    .enumerate()
                    .any(|(j, vs)| j != i && vs.iter().any(|p| (p - v).norm() < eps));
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
