//! A horizontal disc or annulus wall (3-D): inner radius ri >= 0 to outer radius ro about a
//! vertical axis at height z, touched on either side. A round outlet's gate is a disc
//! (ri = 0); a flat silo bottom with a round outlet an annulus.
//!
//! The closest point to a centre at radial distance rho and height h above the plane is at the
//! radius clamp(rho, ri, ro) in its meridian half-plane ([`super::round`]): on the face for
//! ri <= rho <= ro (distance |h|, normal up above it and down below), else on the inner or
//! outer rim circle. The wall coordinate is the radius of the closest point (0..ro).

use super::round::{at, outline, radial, Circle};
use super::{WallHit, WallPart};
use crate::math::{along_up, Real, Vector, UP};

/// An annulus between the radii `ri` and `ro` about the vertical axis through `axis`, at
/// height `z`.
#[derive(Clone, Debug, PartialEq)]
pub struct Disc {
    /// A point of the axis at height zero (m).
    pub axis: Vector,
    /// Height of its plane (m).
    pub z: Real,
    /// Inner radius (m), >= 0 (0 for a full disc).
    pub ri: Real,
    /// Outer radius (m), above `ri`.
    pub ro: Real,
}

impl Disc {
    /// The annulus between `ri` and `ro` (m) about the vertical axis through `axis` (its
    /// height is not used) at height `z` (m); the reader checks 0 <= ri < ro.
    pub fn new(axis: Vector, z: Real, ri: Real, ro: Real) -> Self {
        Disc {
            axis: super::round::on_axis(axis),
            z,
            ri,
            ro,
        }
    }

    /// The closest point of the disc to `x`.
    #[inline(always)]
    pub fn closest(&self, x: &Vector) -> WallHit {
        let q = radial(&self.axis, x);
        let rc = q.rho.clamp(self.ri, self.ro);
        let h = q.z - self.z;
        let up = along_up(if h >= 0.0 { 1.0 } else { -1.0 });
        if rc == q.rho {
            return WallHit {
                n: up,
                dist: h.abs(),
                s: rc,
                part: WallPart::Face,
            };
        }
        let d = x - at(&self.axis, &q.e_r, rc, self.z);
        let dist = d.norm();
        WallHit {
            n: if dist > 0.0 { d / dist } else { up },
            dist,
            s: rc,
            part: WallPart::Rim(if rc == self.ri { 0 } else { 1 }),
        }
    }

    /// Whether the straight path from `from` to `to` goes through the disc: the two points lie
    /// strictly on either side of its plane and the path meets the plane between ri and ro.
    pub fn crossed(&self, from: &Vector, to: &Vector) -> bool {
        let (h0, h1) = (from[UP] - self.z, to[UP] - self.z);
        if !(h0 > 0.0 && h1 < 0.0 || h0 < 0.0 && h1 > 0.0) {
            return false;
        }
        let at = from + (to - from) * (h0 / (h0 - h1));
        (self.ri..=self.ro).contains(&radial(&self.axis, &at).rho)
    }

    /// Rim `k` (0 the inner, 1 the outer), if its radius is not zero.
    pub fn rim(&self, k: usize) -> Option<Circle> {
        let r = *[self.ri, self.ro].get(k)?;
        (r > 0.0).then_some(Circle {
            axis: self.axis,
            r,
            z: self.z,
        })
    }

    /// The axis-aligned box that holds it: lower and upper corners (m).
    pub fn bounds(&self) -> (Vector, Vector) {
        let (mut lo, mut hi) = (
            self.axis.add_scalar(-self.ro),
            self.axis.add_scalar(self.ro),
        );
        (lo[UP], hi[UP]) = (self.z, self.z);
        (lo, hi)
    }

    /// The point at radius `s` on the radius at azimuth 0 (+x) (m).
    pub fn point_at(&self, s: Real) -> Vector {
        at(&self.axis, &Vector::x(), s, self.z)
    }

    /// The radial direction, outwards, at `x`.
    pub fn direction_at(&self, x: &Vector) -> Vector {
        radial(&self.axis, x).e_r
    }

    /// Rims and four radii, as one polyline.
    pub fn outline(&self) -> Vec<Vector> {
        outline(&self.axis, (self.ri, self.z), (self.ro, self.z))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An annulus from r = 0.01 to 0.05 m about the axis through (0.2, 0.1), at z = 0.3 m.
    fn ring() -> Disc {
        Disc::new(Vector::new(0.2, 0.1, 0.0), 0.3, 0.01, 0.05)
    }

    #[test]
    fn either_face_is_touched() {
        let d = ring();
        let h = d.closest(&Vector::new(0.23, 0.1, 0.304));
        assert_eq!(h.part, WallPart::Face);
        assert!((h.dist - 0.004).abs() < 1e-15);
        assert_eq!(h.n, Vector::new(0.0, 0.0, 1.0));
        assert!((h.s - 0.03).abs() < 1e-15);
        let h = d.closest(&Vector::new(0.2, 0.12, 0.297));
        assert!((h.dist - 0.003).abs() < 1e-15);
        assert_eq!(h.n, Vector::new(0.0, 0.0, -1.0));
        assert!((h.s - 0.02).abs() < 1e-15);
    }

    #[test]
    fn the_hole_and_beyond_the_edge_touch_the_rims() {
        let d = ring();
        // Over the hole, 0.006 m from the axis and 0.008 m up: 0.004 m in from the inner rim.
        let h = d.closest(&Vector::new(0.2, 0.106, 0.308));
        assert_eq!(h.part, WallPart::Rim(0));
        assert!((h.dist - 0.004f64.hypot(0.008)).abs() < 1e-15);
        assert!((h.n - Vector::new(0.0, -0.004, 0.008) / 0.004f64.hypot(0.008)).norm() < 1e-14);
        assert!((h.s - 0.01).abs() < 1e-15);
        // Level with the plane beyond the outer edge.
        let h = d.closest(&Vector::new(0.2 - 0.053, 0.1, 0.3));
        assert_eq!(h.part, WallPart::Rim(1));
        assert!((h.dist - 0.003).abs() < 1e-15);
        assert!((h.n - Vector::new(-1.0, 0.0, 0.0)).norm() < 1e-14);
        // A full disc has no inner rim: on its axis a centre is over the face.
        let gate = Disc::new(Vector::zeros(), 0.0, 0.0, 0.015);
        assert_eq!(
            gate.closest(&Vector::new(0.0, 0.0, 0.003)).part,
            WallPart::Face
        );
        assert!(gate.rim(0).is_none() && gate.rim(1).is_some());
    }

    #[test]
    fn crossing_the_ring_but_not_the_hole() {
        let d = ring();
        let (a, b) = (Vector::new(0.23, 0.1, 0.301), Vector::new(0.23, 0.1, 0.299));
        assert!(d.crossed(&a, &b) && d.crossed(&b, &a));
        let (a, b) = (
            Vector::new(0.205, 0.1, 0.301),
            Vector::new(0.205, 0.1, 0.299),
        );
        assert!(!d.crossed(&a, &b));
        assert!(!d.crossed(
            &Vector::new(0.23, 0.1, 0.301),
            &Vector::new(0.24, 0.1, 0.302)
        ));
    }

    #[test]
    fn box_and_coordinate() {
        let d = ring();
        let (lo, hi) = d.bounds();
        assert!((lo - Vector::new(0.15, 0.05, 0.3)).norm() < 1e-15);
        assert!((hi - Vector::new(0.25, 0.15, 0.3)).norm() < 1e-15);
        assert!((d.point_at(0.02) - Vector::new(0.22, 0.1, 0.3)).norm() < 1e-15);
        assert!(d.outline().iter().all(|p| d.closest(p).dist < 1e-15));
    }
}
