//! What the round walls (3-D: [`super::cylinder`], [`super::cone`], [`super::disc`]) share:
//! a vertical axis (along [`UP`]) through a point of the horizontal plane, the frame of a point
//! about it (radial distance, radial direction, height), their rim circles, where a straight
//! path meets a surface of revolution whose radius is linear in the height, and the outline.
//!
//! A surface of revolution about a vertical axis is closest to a point in the point's own
//! meridian half-plane (the distance to the profile point at radius r >= 0 and azimuth offset
//! dphi is sqrt(rho^2 + r^2 - 2 rho r cos(dphi) + dz^2), least at dphi = 0), so each shape
//! finds its closest point on its profile in that half-plane, in the coordinates (rho, z).

use crate::math::{Real, Vector, UP};

/// Segments per circle in an outline.
pub const CIRCLE_SEGMENTS: usize = 32;

/// Distance within which two rims are one, and a point lies on a rim (m).
const SAME: Real = 1e-9;

/// A point of the horizontal plane on the axis: `x` with its height set to zero (m).
pub fn on_axis(x: Vector) -> Vector {
    let mut a = x;
    a[UP] = 0.0;
    a
}

/// A point in the frame of a vertical axis.
#[derive(Clone, Copy, Debug)]
pub struct Radial {
    /// Distance from the axis (m).
    pub rho: Real,
    /// Unit horizontal direction from the axis to the point (+x for a point on the axis).
    pub e_r: Vector,
    /// Height (m).
    pub z: Real,
}

/// The point `x` in the frame of the vertical axis through `axis` (whose height is zero).
#[inline(always)]
pub fn radial(axis: &Vector, x: &Vector) -> Radial {
    let mut h = x - axis;
    let z = h[UP];
    h[UP] = 0.0;
    let rho = h.norm();
    let e_r = if rho > 0.0 {
        h / rho
    } else {
        let mut e = Vector::zeros();
        e[0] = 1.0;
        e
    };
    Radial { rho, e_r, z }
}

/// The point at radius `r` in the direction `e_r` from the axis, at height `z` (m).
#[inline(always)]
pub fn at(axis: &Vector, e_r: &Vector, r: Real, z: Real) -> Vector {
    let mut p = axis + e_r * r;
    p[UP] = z;
    p
}

/// The unit vector `a e_r + b UP` of the meridian plane of `e_r`.
#[inline(always)]
pub fn meridian(e_r: &Vector, a: Real, b: Real) -> Vector {
    let mut v = e_r * a;
    v[UP] = b;
    v
}

/// A horizontal circle about a vertical axis: a rim of a round wall.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Circle {
    /// A point of the axis at height zero (m).
    pub axis: Vector,
    /// Radius (m), > 0.
    pub r: Real,
    /// Height (m).
    pub z: Real,
}

impl Circle {
    /// Whether the two circles are the same (within a nanometre).
    pub fn same(&self, o: &Circle) -> bool {
        (self.axis - o.axis).norm() < SAME
            && (self.r - o.r).abs() < SAME
            && (self.z - o.z).abs() < SAME
    }

    /// Whether `p` lies on the circle (within a nanometre).
    pub fn holds(&self, p: &Vector) -> bool {
        let q = radial(&self.axis, p);
        (q.rho - self.r).abs() < SAME && (q.z - self.z).abs() < SAME
    }
}

/// Whether the straight path from `from` to `to` goes through the surface of revolution about
/// the axis through `axis` whose radius is `r0 + m (z - z0)` (m), between the heights `z0` and
/// `z1`: the two points lie strictly on either side of it (radially inside and outside), and
/// the path meets it between those heights.
///
/// The path `p(t) = from + t (to - from)` meets the surface where
/// `|p_h(t)|^2 = (a0 + a1 t)^2` (`p_h` its horizontal offset from the axis, `a0 + a1 t` the
/// surface's radius at its height, which must not be negative): a quadratic in t.
pub fn path_meets(
    axis: &Vector,
    from: &Vector,
    to: &Vector,
    (r0, m): (Real, Real),
    (z0, z1): (Real, Real),
) -> bool {
    let radius_at = |z: Real| r0 + m * (z - z0);
    let side = |p: &Vector| {
        let q = radial(axis, p);
        q.rho - radius_at(q.z)
    };
    let (f0, f1) = (side(from), side(to));
    if !(f0 > 0.0 && f1 < 0.0 || f0 < 0.0 && f1 > 0.0) {
        return false;
    }
    let mut ph = from - axis;
    let mut dh = to - from;
    let (zf, dz) = (ph[UP], dh[UP]);
    ph[UP] = 0.0;
    dh[UP] = 0.0;
    let (a0, a1) = (radius_at(zf), m * dz);
    let qa = dh.norm_squared() - a1 * a1;
    let qb = 2.0 * (ph.dot(&dh) - a0 * a1);
    let qc = ph.norm_squared() - a0 * a0;
    let roots = if qa.abs() <= 1e-14 * (qb.abs() + qc.abs()) {
        [-qc / qb, Real::NAN]
    } else {
        let disc = qb * qb - 4.0 * qa * qc;
        if disc < 0.0 {
            return false;
        }
        let sq = disc.sqrt();
        [(-qb - sq) / (2.0 * qa), (-qb + sq) / (2.0 * qa)]
    };
    roots.iter().any(|&t| {
        let z = zf + t * dz;
        (0.0..=1.0).contains(&t) && a0 + a1 * t >= 0.0 && (z0..=z1).contains(&z)
    })
}

/// The outline of the surface of revolution between the circles (radius, height) `a` and `b`
/// about the axis through `axis` (m): circle a, the generator at azimuth 0 up to circle b,
/// circle b, and the generators at 90, 180 and 270 degrees, as one polyline (arcs of the
/// circles walked twice to reach them). A circle of radius zero is its centre.
pub fn outline(axis: &Vector, a: (Real, Real), b: (Real, Real)) -> Vec<Vector> {
    let n = CIRCLE_SEGMENTS;
    let pt = |(r, z): (Real, Real), k: usize| {
        let phi = 2.0 * crate::math::PI * k as Real / n as Real;
        let mut e = Vector::zeros();
        (e[0], e[1]) = (phi.cos(), phi.sin());
        at(axis, &e, r, z)
    };
    let mut v: Vec<Vector> = (0..=n).map(|k| pt(a, k)).collect();
    v.extend((0..=n).map(|k| pt(b, k)));
    // The generators at the quarters: along b to the next quarter, down, along a, up, ...
    let q = n / 4;
    for g in 1..4 {
        let (from, to) = if g % 2 == 1 { (b, a) } else { (a, b) };
        v.extend((q * (g - 1)..=q * g).map(|k| pt(from, k)));
        v.push(pt(to, q * g));
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_of_a_point_and_its_circle() {
        let axis = Vector::new(0.1, -0.2, 0.0);
        let q = radial(&axis, &Vector::new(0.13, -0.16, 0.7));
        assert!((q.rho - 0.05).abs() < 1e-15 && (q.z - 0.7).abs() < 1e-15);
        assert!((q.e_r - Vector::new(0.6, 0.8, 0.0)).norm() < 1e-14);
        let c = Circle {
            axis,
            r: 0.05,
            z: 0.7,
        };
        assert!(c.holds(&Vector::new(0.13, -0.16, 0.7)));
        assert!(!c.holds(&Vector::new(0.13, -0.16, 0.71)));
        // On the axis the radial direction is +x.
        let q = radial(&axis, &Vector::new(0.1, -0.2, 0.3));
        assert_eq!((q.rho, q.e_r), (0.0, Vector::new(1.0, 0.0, 0.0)));
    }

    #[test]
    fn a_path_through_a_cylinder_and_a_cone() {
        let o = Vector::zeros();
        // The cylinder of radius 1 between z = 0 and 1: out through it at mid height, not
        // above it, not inside it.
        let cyl = (1.0, 0.0);
        let z = (0.0, 1.0);
        let (inside, outside) = (Vector::new(0.9, 0.0, 0.5), Vector::new(1.1, 0.1, 0.5));
        assert!(path_meets(&o, &inside, &outside, cyl, z));
        assert!(path_meets(&o, &outside, &inside, cyl, z));
        assert!(!path_meets(
            &o,
            &inside,
            &Vector::new(-0.9, 0.1, 0.5),
            cyl,
            z
        ));
        let up = Vector::new(0.0, 0.0, 1.0);
        assert!(!path_meets(&o, &(inside + up), &(outside + up), cyl, z));
        // The cone r = z (m = 1, r0 = 0 at z0 = 0) up to z = 1: from (0.5, 0, 0.6) inside to
        // (0.7, 0, 0.6) outside through r = 0.6.
        let cone = (0.0, 1.0);
        let (a, b) = (Vector::new(0.5, 0.0, 0.6), Vector::new(0.7, 0.0, 0.6));
        assert!(path_meets(&o, &a, &b, cone, z));
        // Below the apex the cone's radius would be negative: no crossing there.
        let (c, d) = (Vector::new(0.0, 0.0, -0.05), Vector::new(0.2, 0.0, -0.05));
        assert!(!path_meets(&o, &c, &d, cone, (-1.0, 1.0)));
    }

    #[test]
    fn outline_holds_both_circles() {
        let o = Vector::zeros();
        let v = outline(&o, (1.0, 0.0), (2.0, 1.0));
        let bottom = Circle {
            axis: o,
            r: 1.0,
            z: 0.0,
        };
        let top = Circle {
            axis: o,
            r: 2.0,
            z: 1.0,
        };
        assert!(v.iter().all(|p| bottom.holds(p) || top.holds(p)));
        assert_eq!(v.iter().filter(|p| bottom.holds(p)).count(), 33 + 9 + 1 + 1);
    }
}
