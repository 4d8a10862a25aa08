//! A finite plane wall (3-D): a rectangle with a corner and two perpendicular edges, touched on
//! either side. The closest point to a centre is its projection onto the plane clamped to the
//! rectangle: on the face (a face hit, normal along the plane's) or on its border (an edge hit,
//! normal from the border point to the centre).

use super::{WallHit, WallPart};
use crate::math::{Real, Vector};

/// A rectangle `corner + a ua + b ub`, 0 <= a <= `len_a`, 0 <= b <= `len_b`.
#[derive(Clone, Debug, PartialEq)]
pub struct Rectangle {
    /// The corner (m).
    pub corner: Vector,
    /// Unit vector along the first edge.
    pub ua: Vector,
    /// Unit vector along the second edge.
    pub ub: Vector,
    /// Unit normal, ua x ub.
    pub n: Vector,
    /// Length of the first edge (m).
    pub len_a: Real,
    /// Length of the second edge (m).
    pub len_b: Real,
}

impl Rectangle {
    /// The rectangle with a corner at `corner` and the edges `edge_a`, `edge_b` from it (m),
    /// which must be perpendicular and of nonzero length (the scenario reader checks).
    pub fn new(corner: Vector, edge_a: Vector, edge_b: Vector) -> Self {
        let (len_a, len_b) = (edge_a.norm(), edge_b.norm());
        let (ua, ub) = (edge_a / len_a, edge_b / len_b);
        Rectangle {
            corner,
            ua,
            ub,
            n: ua.cross(&ub),
            len_a,
            len_b,
        }
    }

    /// The closest point of the rectangle to `x`.
    #[inline(always)]
    pub fn closest(&self, x: &Vector) -> WallHit {
        let rel = x - self.corner;
        let (a, b) = (rel.dot(&self.ua), rel.dot(&self.ub));
        let (ac, bc) = (a.clamp(0.0, self.len_a), b.clamp(0.0, self.len_b));
        let face = ac == a && bc == b;
        let c = self.corner + self.ua * ac + self.ub * bc;
        let d = x - c;
        let dist = d.norm();
        let n = if face {
            let h = rel.dot(&self.n);
            if h < 0.0 {
                -self.n
            } else {
                self.n
            }
        } else if dist > 0.0 {
            d / dist
        } else {
            self.n
        };
        let part = if face { WallPart::Face } else { WallPart::Edge };
        WallHit {
            n,
            dist,
            s: ac,
            part,
        }
    }

    /// Whether the straight path from `from` to `to` goes through the rectangle: the two points
    /// lie strictly on either side of its plane and the path meets the plane inside it.
    pub fn crossed(&self, from: &Vector, to: &Vector) -> bool {
        let (s0, s1) = (
            (from - self.corner).dot(&self.n),
            (to - self.corner).dot(&self.n),
        );
        if !(s0 > 0.0 && s1 < 0.0 || s0 < 0.0 && s1 > 0.0) {
            return false;
        }
        let at = from + (to - from) * (s0 / (s0 - s1)) - self.corner;
        let (a, b) = (at.dot(&self.ua), at.dot(&self.ub));
        (0.0..=self.len_a).contains(&a) && (0.0..=self.len_b).contains(&b)
    }

    /// The four corners, in order round the border.
    pub fn corners(&self) -> [Vector; 4] {
        let (ea, eb) = (self.ua * self.len_a, self.ub * self.len_b);
        [
            self.corner,
            self.corner + ea,
            self.corner + ea + eb,
            self.corner + eb,
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn face_edge_and_crossing() {
        // The square 0..1 x 0..1 in the plane z = 0.
        let r = Rectangle::new(
            Vector::zeros(),
            Vector::new(1.0, 0.0, 0.0),
            Vector::new(0.0, 1.0, 0.0),
        );
        let h = r.closest(&Vector::new(0.5, 0.5, -0.2));
        assert_eq!(h.part, WallPart::Face);
        assert!((h.dist - 0.2).abs() < 1e-15);
        assert!((h.n - Vector::new(0.0, 0.0, -1.0)).norm() < 1e-15);
        let h = r.closest(&Vector::new(1.3, 0.5, 0.4));
        assert_eq!(h.part, WallPart::Edge);
        assert!((h.dist - 0.5).abs() < 1e-15);
        assert!((h.n - Vector::new(0.6, 0.0, 0.8)).norm() < 1e-15);
        assert!(r.crossed(&Vector::new(0.5, 0.5, 0.1), &Vector::new(0.5, 0.5, -0.1)));
        assert!(!r.crossed(&Vector::new(1.5, 0.5, 0.1), &Vector::new(1.5, 0.5, -0.1)));
    }
}
