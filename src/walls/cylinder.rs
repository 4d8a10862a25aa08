//! A vertical cylinder wall (3-D): the side wall of a round silo, radius R about a vertical
//! axis from height z0 to z1, the beans inside it.
//!
//! The closest point to a centre at radial distance rho and height z is on the generator in
//! its meridian half-plane ([`super::round`]): at (R, z) on the face when z0 <= z <= z1, with
//! the distance |R - rho| (R - rho inside) and the normal towards the axis inside (away from
//! it outside: the wall is touched on either side, as a rectangle is); beyond the ends, the
//! closest point is on the rim circle at z0 or z1 (a rim hit, normal from it to the centre).
//! The wall coordinate is the height above the lower end, z - z0.

use super::round::{at, outline, path_meets, radial, Circle};
use super::{WallHit, WallPart};
use crate::math::{Real, Vector, UP};

/// A cylinder of radius `radius` about the vertical axis through `axis`, from `z0` to `z1`.
#[derive(Clone, Debug, PartialEq)]
pub struct Cylinder {
    /// A point of the axis at height zero (m).
    pub axis: Vector,
    /// Radius R (m).
    pub radius: Real,
    /// Height of the lower end (m).
    pub z0: Real,
    /// Height of the upper end (m), above `z0`.
    pub z1: Real,
}

impl Cylinder {
    /// The cylinder of radius `radius` (m) about the vertical axis through `axis` (its height
    /// is not used), from `z0` up to `z1` (m); the scenario reader checks that the radius is
    /// positive and z1 > z0.
    pub fn new(axis: Vector, radius: Real, z0: Real, z1: Real) -> Self {
        Cylinder {
            axis: super::round::on_axis(axis),
            radius,
            z0,
            z1,
        }
    }

    /// The closest point of the cylinder to `x`.
    #[inline(always)]
    pub fn closest(&self, x: &Vector) -> WallHit {
        let q = radial(&self.axis, x);
        let zc = q.z.clamp(self.z0, self.z1);
        if zc == q.z {
            let h = self.radius - q.rho;
            return WallHit {
                n: if h >= 0.0 { -q.e_r } else { q.e_r },
                dist: h.abs(),
                s: zc - self.z0,
                part: WallPart::Face,
            };
        }
        let d = x - at(&self.axis, &q.e_r, self.radius, zc);
        let dist = d.norm();
        WallHit {
            n: if dist > 0.0 { d / dist } else { -q.e_r },
            dist,
            s: zc - self.z0,
            part: WallPart::Rim(if zc == self.z0 { 0 } else { 1 }),
        }
    }

    /// Whether the straight path from `from` to `to` goes through the cylinder between its
    /// ends: one point inside, the other outside, the path meeting it between z0 and z1.
    pub fn crossed(&self, from: &Vector, to: &Vector) -> bool {
        path_meets(&self.axis, from, to, (self.radius, 0.0), (self.z0, self.z1))
    }

    /// Rim `k`: 0 at the lower end, 1 at the upper end.
    pub fn rim(&self, k: usize) -> Option<Circle> {
        let z = [self.z0, self.z1].get(k).copied()?;
        Some(Circle {
            axis: self.axis,
            r: self.radius,
            z,
        })
    }

    /// The axis-aligned box that holds it: lower and upper corners (m).
    pub fn bounds(&self) -> (Vector, Vector) {
        let (mut lo, mut hi) = (
            self.axis.add_scalar(-self.radius),
            self.axis.add_scalar(self.radius),
        );
        (lo[UP], hi[UP]) = (self.z0, self.z1);
        (lo, hi)
    }

    /// The point at height `s` above the lower end on the generator at azimuth 0 (+x) (m).
    pub fn point_at(&self, s: Real) -> Vector {
        at(&self.axis, &Vector::x(), self.radius, self.z0 + s)
    }

    /// Rims and four generators, as one polyline.
    pub fn outline(&self) -> Vec<Vector> {
        outline(&self.axis, (self.radius, self.z0), (self.radius, self.z1))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cyl() -> Cylinder {
        // R = 0.05 m about the axis through (0.1, 0.2), from z = 0.1 to 0.3 m.
        Cylinder::new(Vector::new(0.1, 0.2, 7.0), 0.05, 0.1, 0.3)
    }

    #[test]
    fn inside_the_face_the_normal_points_to_the_axis() {
        let c = cyl();
        // 0.03 m from the axis in the direction (0.6, 0.8): 0.02 m from the wall.
        let x = Vector::new(0.1 + 0.018, 0.2 + 0.024, 0.25);
        let h = c.closest(&x);
        assert_eq!(h.part, WallPart::Face);
        assert!((h.dist - 0.02).abs() < 1e-15, "{h:?}");
        assert!((h.n - Vector::new(-0.6, -0.8, 0.0)).norm() < 1e-14);
        assert!((h.s - 0.15).abs() < 1e-15);
        // The closest point is R from the axis at the centre's height.
        let c_pt = x - h.n * h.dist;
        assert!((radial(&c.axis, &c_pt).rho - 0.05).abs() < 1e-15);
        // Deep inside, on the axis: R away, with some inward normal.
        let h = c.closest(&Vector::new(0.1, 0.2, 0.2));
        assert!((h.dist - 0.05).abs() < 1e-15 && h.n.norm() > 0.99);
    }

    #[test]
    fn outside_the_face_the_normal_points_away() {
        let h = cyl().closest(&Vector::new(0.1, 0.26, 0.2));
        assert_eq!(h.part, WallPart::Face);
        assert!((h.dist - 0.01).abs() < 1e-14);
        assert!((h.n - Vector::new(0.0, 1.0, 0.0)).norm() < 1e-14);
    }

    #[test]
    fn beyond_an_end_the_rim_is_closest() {
        let c = cyl();
        // 0.03 m from the axis along x, 0.04 m above the top: 0.02 m in, 0.04 m up from the
        // rim, so sqrt(0.02^2 + 0.04^2) away, the normal (-0.02, 0, 0.04) / that.
        let h = c.closest(&Vector::new(0.13, 0.2, 0.34));
        assert_eq!(h.part, WallPart::Rim(1));
        let d = (0.02f64.powi(2) + 0.04f64.powi(2)).sqrt();
        assert!((h.dist - d).abs() < 1e-15);
        assert!((h.n - Vector::new(-0.02, 0.0, 0.04) / d).norm() < 1e-14);
        assert!((h.s - 0.2).abs() < 1e-15);
        let h = c.closest(&Vector::new(0.1, 0.17, 0.05));
        assert_eq!(h.part, WallPart::Rim(0));
        assert!((h.dist - (0.02f64.powi(2) + 0.05f64.powi(2)).sqrt()).abs() < 1e-15);
        assert_eq!(h.s, 0.0);
        assert!(c
            .rim(0)
            .unwrap()
            .holds(&(Vector::new(0.1, 0.17, 0.05) - h.n * h.dist)));
    }

    #[test]
    fn crossing_the_side_but_not_above_it() {
        let c = cyl();
        let (a, b) = (Vector::new(0.149, 0.2, 0.2), Vector::new(0.151, 0.2, 0.2));
        assert!(c.crossed(&a, &b) && c.crossed(&b, &a));
        // Inside to inside (a chord), and over the top.
        assert!(!c.crossed(&a, &Vector::new(0.06, 0.2, 0.2)));
        let up = Vector::new(0.0, 0.0, 0.2);
        assert!(!c.crossed(&(a + up), &(b + up)));
    }

    #[test]
    fn box_and_coordinate() {
        let c = cyl();
        let (lo, hi) = c.bounds();
        assert!((lo - Vector::new(0.05, 0.15, 0.1)).norm() < 1e-15);
        assert!((hi - Vector::new(0.15, 0.25, 0.3)).norm() < 1e-15);
        assert!((c.point_at(0.05) - Vector::new(0.15, 0.2, 0.15)).norm() < 1e-15);
        assert!(c.outline().iter().all(|p| c.closest(p).dist < 1e-15));
    }
}
