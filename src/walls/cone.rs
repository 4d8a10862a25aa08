//! A cone frustum wall (3-D): a round silo's hopper, radius r0 at height z0 (the outlet) to
//! r1 at z1 (its top) about a vertical axis, the beans inside it.
//!
//! In a centre's meridian half-plane ([`super::round`]), with coordinates (rho, z), the cone
//! is the generator segment from A = (r0, z0) to B = (r1, z1), of length L and unit direction
//! t = (t_r, t_z). The centre P projects onto it at u = (P - A) . t: on the face for
//! 0 <= u <= L, at the distance |h| from the generator line, h = (P - A) . n_in with the
//! inward normal n_in = (-t_z, t_r) (towards the axis, and up for a hopper), the normal n_in
//! on the inside and -n_in outside; beyond an end, the closest point is on that rim circle. The
//! wall coordinate is the height of the closest point above the lower end, z - z0 (not the
//! length along the slant: the hopper's pressure bands are read in height as the cylinder's).

use super::round::{at, meridian, outline, path_meets, radial, Circle};
use super::{WallHit, WallPart};
use crate::math::{Real, Vector, UP};

/// A cone frustum about the vertical axis through `axis`: radius `r0` at `z0`, `r1` at `z1`.
#[derive(Clone, Debug, PartialEq)]
pub struct Cone {
    /// A point of the axis at height zero (m).
    pub axis: Vector,
    /// Radius at the lower end (m), >= 0.
    pub r0: Real,
    /// Height of the lower end (m).
    pub z0: Real,
    /// Radius at the upper end (m), >= 0.
    pub r1: Real,
    /// Height of the upper end (m), above `z0`.
    pub z1: Real,
    /// Length of the generator (slant height) (m).
    pub len: Real,
    /// The generator's unit direction from the lower rim to the upper one, (t_r, t_z).
    pub t: (Real, Real),
}

impl Cone {
    /// The frustum of radius `r0` at `z0` to `r1` at `z1` (m) about the vertical axis through
    /// `axis` (its height is not used); the scenario reader checks z1 > z0 and radii >= 0.
    pub fn new(axis: Vector, (r0, z0): (Real, Real), (r1, z1): (Real, Real)) -> Self {
        let len = (r1 - r0).hypot(z1 - z0);
        Cone {
            axis: super::round::on_axis(axis),
            r0,
            z0,
            r1,
            z1,
            len,
            t: ((r1 - r0) / len, (z1 - z0) / len),
        }
    }

    /// The closest point of the cone to `x`.
    #[inline(always)]
    pub fn closest(&self, x: &Vector) -> WallHit {
        let q = radial(&self.axis, x);
        let (tr, tz) = self.t;
        let (pr, pz) = (q.rho - self.r0, q.z - self.z0);
        let u = pr * tr + pz * tz;
        let uc = u.clamp(0.0, self.len);
        let n_in = meridian(&q.e_r, -tz, tr);
        if uc == u {
            let h = -pr * tz + pz * tr;
            return WallHit {
                n: if h >= 0.0 { n_in } else { -n_in },
                dist: h.abs(),
                s: uc * tz,
                part: WallPart::Face,
            };
        }
        let (k, r, z) = if uc == 0.0 {
            (0, self.r0, self.z0)
        } else {
            (1, self.r1, self.z1)
        };
        let d = x - at(&self.axis, &q.e_r, r, z);
        let dist = d.norm();
        WallHit {
            n: if dist > 0.0 { d / dist } else { n_in },
            dist,
            s: z - self.z0,
            part: WallPart::Rim(k),
        }
    }

    /// Radius at height `z` of the cone's surface, extended beyond its ends (m).
    pub fn radius_at(&self, z: Real) -> Real {
        self.r0 + (self.r1 - self.r0) * (z - self.z0) / (self.z1 - self.z0)
    }

    /// Whether the straight path from `from` to `to` goes through the cone between its ends:
    /// one point inside, the other outside, the path meeting it between z0 and z1.
    pub fn crossed(&self, from: &Vector, to: &Vector) -> bool {
        let m = (self.r1 - self.r0) / (self.z1 - self.z0);
        path_meets(&self.axis, from, to, (self.r0, m), (self.z0, self.z1))
    }

    /// Rim `k` (0 at the lower end, 1 at the upper end), if its radius is not zero.
    pub fn rim(&self, k: usize) -> Option<Circle> {
        let (r, z) = [(self.r0, self.z0), (self.r1, self.z1)].get(k).copied()?;
        (r > 0.0).then_some(Circle {
            axis: self.axis,
            r,
            z,
        })
    }

    /// The axis-aligned box that holds it: lower and upper corners (m).
    pub fn bounds(&self) -> (Vector, Vector) {
        let r = self.r0.max(self.r1);
        let (mut lo, mut hi) = (self.axis.add_scalar(-r), self.axis.add_scalar(r));
        (lo[UP], hi[UP]) = (self.z0, self.z1);
        (lo, hi)
    }

    /// The point at height `s` above the lower end on the generator at azimuth 0 (+x) (m).
    pub fn point_at(&self, s: Real) -> Vector {
        let z = self.z0 + s;
        at(&self.axis, &Vector::x(), self.radius_at(z), z)
    }

    /// The generator's unit direction, upwards, in the meridian plane of `x`.
    pub fn direction_at(&self, x: &Vector) -> Vector {
        meridian(&radial(&self.axis, x).e_r, self.t.0, self.t.1)
    }

    /// Rims and four generators, as one polyline.
    pub fn outline(&self) -> Vec<Vector> {
        outline(&self.axis, (self.r0, self.z0), (self.r1, self.z1))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 45-degree hopper: r = 0.015 m at z = 0 to r = 0.05 m at z = 0.035 m, about the z axis.
    fn hopper() -> Cone {
        Cone::new(Vector::zeros(), (0.015, 0.0), (0.05, 0.035))
    }

    #[test]
    fn inside_the_face_the_normal_points_in_and_up() {
        let c = hopper();
        let s = 0.5f64.sqrt();
        // On the surface at z = 0.02 (r = 0.035), azimuth 90 degrees, moved 0.004 m along the
        // inward normal (0, -s, s): the distance is 0.004 m, the closest point at z = 0.02.
        let x = Vector::new(0.0, 0.035, 0.02) + Vector::new(0.0, -s, s) * 0.004;
        let h = c.closest(&x);
        assert_eq!(h.part, WallPart::Face);
        assert!((h.dist - 0.004).abs() < 1e-15, "{h:?}");
        assert!((h.n - Vector::new(0.0, -s, s)).norm() < 1e-14);
        assert!((h.s - 0.02).abs() < 1e-15);
        // The same from outside: normal out and down.
        let y = Vector::new(0.0, 0.035, 0.02) - Vector::new(0.0, -s, s) * 0.003;
        let h = c.closest(&y);
        assert!((h.dist - 0.003).abs() < 1e-15);
        assert!((h.n - Vector::new(0.0, s, -s)).norm() < 1e-14);
        // A point of the surface is on it; its radius grows as z / tan(45 deg).
        assert!((c.radius_at(0.035) - 0.05).abs() < 1e-15);
        assert!(c.closest(&c.point_at(0.01)).dist < 1e-15);
    }

    #[test]
    fn beyond_an_end_the_rim_is_closest() {
        let c = hopper();
        // Just above the outlet, near the axis: the generator from (0.015, 0) runs up and out,
        // so a centre at (0.005, 0, 0.002) projects below its lower end (u < 0): the lower rim
        // (0.015, 0, 0) is closest.
        let x = Vector::new(0.005, 0.0, 0.002);
        let h = c.closest(&x);
        assert_eq!(h.part, WallPart::Rim(0));
        let d = Vector::new(-0.01, 0.0, 0.002);
        assert!((h.dist - d.norm()).abs() < 1e-15);
        assert!((h.n - d / d.norm()).norm() < 1e-14);
        assert_eq!(h.s, 0.0);
        // Above the top, near the wall: the upper rim.
        let h = c.closest(&Vector::new(-0.045, 0.0, 0.045));
        assert_eq!(h.part, WallPart::Rim(1));
        assert!((h.dist - (0.005f64.hypot(0.01))).abs() < 1e-15);
        assert!((h.s - 0.035).abs() < 1e-15);
    }

    #[test]
    fn crossing_the_slant_but_not_through_the_outlet() {
        let c = hopper();
        let s = 0.5f64.sqrt();
        let on = Vector::new(0.035 * s, 0.035 * s, 0.02);
        let n_in = Vector::new(-0.5, -0.5, s);
        assert!(c.crossed(&(on + n_in * 1e-4), &(on - n_in * 1e-4)));
        assert!(c.crossed(&(on - n_in * 1e-4), &(on + n_in * 1e-4)));
        // Down through the open outlet: no crossing.
        assert!(!c.crossed(
            &Vector::new(0.0, 0.0, 0.001),
            &Vector::new(0.0, 0.0, -0.001)
        ));
        // Along the inside.
        assert!(!c.crossed(&(on + n_in * 1e-3), &(on + n_in * 2e-3)));
    }

    #[test]
    fn box_and_generator() {
        let c = hopper();
        let (lo, hi) = c.bounds();
        assert!((lo - Vector::new(-0.05, -0.05, 0.0)).norm() < 1e-15);
        assert!((hi - Vector::new(0.05, 0.05, 0.035)).norm() < 1e-15);
        let s = 0.5f64.sqrt();
        let t = c.direction_at(&Vector::new(0.0, -0.03, 0.01));
        assert!((t - Vector::new(0.0, -s, s)).norm() < 1e-14);
        assert!(c.outline().iter().all(|p| c.closest(p).dist < 1e-15));
    }
}
