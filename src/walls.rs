//! Walls: finite line segments with their own material (Table 1's particle-wall column) and
//! velocity, and the paper's three particle-wall contact cases (eq. 12-17).
//!
//! In a step, [`Wall::closest`] finds where a particle touches a wall; the wall loop in
//! [`crate::world`] turns that into a force with [`crate::contact::contact_force`]. The
//! tangential spring of a particle-wall contact is kept per particle, keyed by wall index.

use crate::math::{Real, Vector};

/// Which part of the segment a particle touches (paper, conditions (i)-(iii) after eq. 12).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WallPart {
    /// Beyond the far end (b): condition (i), y_n > L.
    EndB,
    /// Beyond the near end (a): condition (ii), y_n < 0.
    EndA,
    /// Along the middle: condition (iii).
    Middle,
}

/// A wall segment from `a` to `b`.
#[derive(Clone, Debug)]
pub struct Wall {
    /// Name, used in the recording and in summaries.
    pub name: String,
    /// First end point (m).
    pub a: Vector,
    /// Second end point (m).
    pub b: Vector,
    /// Wall velocity v_w (m/s), eq. 13 and 17.
    pub vel: Vector,
    /// Inactive walls (an open gate) take part in no contact.
    pub active: bool,
    /// Unit vector from a to b.
    pub t: Vector,
    /// Length L (m).
    pub len: Real,
    /// Another wall shares end point a.
    pub shared_a: bool,
    /// Another wall shares end point b.
    pub shared_b: bool,
}

/// Where a particle is closest to a wall.
#[derive(Clone, Copy, Debug)]
pub struct WallHit {
    /// Unit normal from the wall towards the particle centre.
    pub n: Vector,
    /// Distance from the centre to the wall (m).
    pub dist: Real,
    /// Position along the wall from `a`, 0..L (m) (the paper's y_n, clamped).
    pub s: Real,
    /// Which of the three cases.
    pub part: WallPart,
}

impl Wall {
    /// A static, active wall from `a` to `b`.
    pub fn new(name: impl Into<String>, a: Vector, b: Vector) -> Self {
        let d = b - a;
        let len = d.norm();
        Wall {
            name: name.into(),
            a,
            b,
            vel: Vector::zeros(),
            active: true,
            t: d / len,
            len,
            shared_a: false,
            shared_b: false,
        }
    }

    /// Closest point of the segment to `x` (paper eq. 12: local wall coordinates
    /// y_n = (x - a) . t along the wall and x_n across it; cases (i)-(iii)).
    #[inline(always)]
    pub fn closest(&self, x: &Vector) -> WallHit {
        let rel = x - self.a;
        let yn = rel.dot(&self.t);
        let (c, s, part) = if yn <= 0.0 {
            (self.a, 0.0, WallPart::EndA)
        } else if yn >= self.len {
            (self.b, self.len, WallPart::EndB)
        } else {
            (self.a + self.t * yn, yn, WallPart::Middle)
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

    /// The shared-vertex flag of the end a hit touches (false for a middle hit).
    #[inline(always)]
    pub fn end_is_shared(&self, part: WallPart) -> bool {
        match part {
            WallPart::EndA => self.shared_a,
            WallPart::EndB => self.shared_b,
            WallPart::Middle => false,
        }
    }

    /// The end point a hit touches, if it is an end.
    #[inline(always)]
    pub fn end_point(&self, part: WallPart) -> Option<Vector> {
        match part {
            WallPart::EndA => Some(self.a),
            WallPart::EndB => Some(self.b),
            WallPart::Middle => None,
        }
    }
}

/// All walls of a scene.
#[derive(Clone, Debug, Default)]
pub struct Walls {
    /// The segments.
    pub list: Vec<Wall>,
}

impl Walls {
    /// Adds a wall and returns its index.
    pub fn push(&mut self, w: Wall) -> usize {
        self.list.push(w);
        self.update_shared();
        self.list.len() - 1
    }

    /// Recomputes which end points are shared between walls (for the corner rule).
    pub fn update_shared(&mut self) {
        let eps = 1e-9;
        let n = self.list.len();
        for i in 0..n {
            let (a, b) = (self.list[i].a, self.list[i].b);
            let mut sa = false;
            let mut sb = false;
            for j in 0..n {
                if i == j {
                    continue;
                }
                let w = &self.list[j];
                for p in [w.a, w.b] {
                    sa |= (p - a).norm() < eps;
                    sb |= (p - b).norm() < eps;
                }
            }
            self.list[i].shared_a = sa;
            self.list[i].shared_b = sb;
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn three_cases() {
        let w = Wall::new("w", Vector::new(0.0, 0.0), Vector::new(1.0, 0.0));
        let h = w.closest(&Vector::new(0.5, 0.1));
        assert_eq!(h.part, WallPart::Middle);
        assert!((h.dist - 0.1).abs() < 1e-15 && (h.s - 0.5).abs() < 1e-15);
        assert!((h.n - Vector::new(0.0, 1.0)).norm() < 1e-15);
        let h = w.closest(&Vector::new(-0.3, 0.4));
        assert_eq!(h.part, WallPart::EndA);
        assert!((h.dist - 0.5).abs() < 1e-15);
        let h = w.closest(&Vector::new(1.3, -0.4));
        assert_eq!(h.part, WallPart::EndB);
        assert!((h.dist - 0.5).abs() < 1e-15);
        assert!((h.n - Vector::new(0.6, -0.8)).norm() < 1e-15);
    }

    #[test]
    fn a_path_crosses_only_through_the_middle() {
        let w = Wall::new("w", Vector::new(0.0, 0.0), Vector::new(1.0, 0.0));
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
