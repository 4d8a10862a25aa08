//! A wall segment (2-D): the paper's particle-wall geometry (eq. 12-17), with its three contact
//! cases: beyond either end (a vertex hit) or along the middle (a face hit).

use super::{WallHit, WallPart};
use crate::math::{Real, Vector};

/// A segment from `a` to `b`.
#[derive(Clone, Debug, PartialEq)]
pub struct Segment {
    /// First end point (m).
    pub a: Vector,
    /// Second end point (m).
    pub b: Vector,
    /// Unit vector from a to b.
    pub t: Vector,
    /// Length L (m).
    pub len: Real,
}

impl Segment {
    /// The segment from `a` to `b`.
    pub fn new(a: Vector, b: Vector) -> Self {
        let d = b - a;
        let len = d.norm();
        Segment {
            a,
            b,
            t: d / len,
            len,
        }
    }

    /// Closest point of the segment to `x` (paper eq. 12: local wall coordinates
    /// y_n = (x - a) . t along the wall and x_n across it; cases (i) y_n > L, (ii) y_n < 0,
    /// (iii) along the middle).
    #[inline(always)]
    pub fn closest(&self, x: &Vector) -> WallHit {
        let rel = x - self.a;
        let yn = rel.dot(&self.t);
        let (c, s, part) = if yn <= 0.0 {
            (self.a, 0.0, WallPart::Vertex(0))
        } else if yn >= self.len {
            (self.b, self.len, WallPart::Vertex(1))
        } else {
            (self.a + self.t * yn, yn, WallPart::Face)
        };
        let d = x - c;
        let dist = d.norm();
        let n = if dist > 0.0 {
            d / dist
        } else {
            // Centre exactly on the wall: push along the left-hand normal.
            Vector::new(-self.t.y, self.t.x)
        };
        WallHit { n, dist, s, part }
    }

    /// Whether the straight path from `from` to `to` goes through the segment between its
    /// ends: the two points lie strictly on either side of its line and the path meets the
    /// line within 0..L (a particle centre that did so between two steps tunnelled).
    pub fn crossed(&self, from: &Vector, to: &Vector) -> bool {
        let side = |p: &Vector| {
            let r = p - self.a;
            self.t.x * r.y - self.t.y * r.x
        };
        let (s0, s1) = (side(from), side(to));
        if !(s0 > 0.0 && s1 < 0.0 || s0 < 0.0 && s1 > 0.0) {
            return false;
        }
        let u = s0 / (s0 - s1);
        let at = (from + (to - from) * u - self.a).dot(&self.t);
        (0.0..=self.len).contains(&at)
    }

    /// The end points.
    pub fn vertices(&self) -> [Vector; 2] {
        [self.a, self.b]
    }
}

#[cfg(all(test, not(dim3)))]
mod tests {
    use super::*;

    #[test]
    fn three_cases() {
        let w = Segment::new(Vector::new(0.0, 0.0), Vector::new(1.0, 0.0));
        let h = w.closest(&Vector::new(0.5, 0.1));
        assert_eq!(h.part, WallPart::Face);
        assert!((h.dist - 0.1).abs() < 1e-15 && (h.s - 0.5).abs() < 1e-15);
        assert!((h.n - Vector::new(0.0, 1.0)).norm() < 1e-15);
        let h = w.closest(&Vector::new(-0.3, 0.4));
        assert_eq!(h.part, WallPart::Vertex(0));
        assert!((h.dist - 0.5).abs() < 1e-15);
        let h = w.closest(&Vector::new(1.3, -0.4));
        assert_eq!(h.part, WallPart::Vertex(1));
        assert!((h.dist - 0.5).abs() < 1e-15);
        assert!((h.n - Vector::new(0.6, -0.8)).norm() < 1e-15);
    }

    #[test]
    fn a_path_crosses_only_through_the_middle() {
        let w = Segment::new(Vector::new(0.0, 0.0), Vector::new(1.0, 0.0));
        let (up, down) = (Vector::new(0.5, 0.1), Vector::new(0.5, -0.1));
        assert!(w.crossed(&up, &down) && w.crossed(&down, &up));
        // Beyond an end, on one side, or ending on the line: no crossing.
        assert!(!w.crossed(&Vector::new(1.2, 0.1), &Vector::new(1.2, -0.1)));
        assert!(!w.crossed(&up, &Vector::new(0.7, 0.05)));
        assert!(!w.crossed(&up, &Vector::new(0.5, 0.0)));
        // A slanted path that meets the line inside the segment.
        assert!(w.crossed(&Vector::new(-0.05, 0.1), &Vector::new(0.15, -0.1)));
    }
}
