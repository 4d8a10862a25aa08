//! The 3-D silo: a vertical cylinder of diameter D over a conical hopper that ends at a round
//! outlet of diameter d, closed by a gate disc until the discharge starts; or, given a depth,
//! the slot silo of [`super::slot`] (the same fields, read as its width and its outlet's).
//!
//! Coordinates (m): the silo's axis is the z axis (x = y = 0), z up; the outlet is the disc of
//! radius d/2 at z = 0, so z = 0 is the outlet plane, as y = 0 is in 2-D. The height H is
//! measured from the outlet plane to the top of the cylinder. The hopper angle follows the 2-D
//! convention ([`AngleFrom`], from the horizontal by default): the cone's generator rises at
//! that slope from the outlet's rim to the cylinder, so the hopper is
//! h = (D - d)/2 tan(slope) high, and its radius at height z <= h is d/2 + z / tan(slope). A flat
//! bottom (slope 0) is an annulus from d/2 to D/2 at z = 0.
//!
//! The walls ([`Silo::walls`]): "hopper" (the cone, or the flat annulus), "wall" (the cylinder
//! from h to H) and "gate" (the disc over the outlet, last, as in 2-D: the scene opens the wall
//! named "gate" at t = 0). The hopper's top rim is the cylinder's lower rim and the gate's edge
//! the hopper's outlet rim: shared rims, for the corner rule of the wall contacts.

use super::silo::{slope_of, AngleFrom};
use crate::math::{Real, Vector};
use crate::walls::round::radial;
use crate::walls::Wall;

/// The silo's shape.
#[derive(Clone, Debug, PartialEq)]
pub struct Silo {
    /// Inner diameter D of the cylinder, or the slot silo's width W along x (m).
    pub span: Real,
    /// Height H from the outlet plane to the top of the cylinder (m).
    pub height: Real,
    /// Hopper angle as given (degrees).
    pub hopper_angle_deg: Real,
    /// Convention of the angle.
    pub angle_from: AngleFrom,
    /// Outlet diameter d, or the slot's width along x (m).
    pub outlet: Real,
    /// The slot silo's depth between its front and back walls (m); `None` for the round silo.
    pub depth: Option<Real>,
}

/// Names of the silo's walls, in the order [`Silo::walls`] returns them.
pub const SILO_WALLS: [&str; 3] = ["hopper", "wall", "gate"];

/// The side walls a bean outside the silo's footprint below its top went through (both the
/// cylinder in 3-D; the left and right walls in 2-D).
pub const SIDE_WALLS: (&str, &str) = ("wall", "wall");

impl Silo {
    /// Slope of the hopper's generators from the horizontal (radians).
    pub fn slope(&self) -> Real {
        slope_of(self.hopper_angle_deg, self.angle_from)
    }

    /// Height h of the hopper above the outlet plane (m): (D - d)/2 tan(slope).
    pub fn hopper_height(&self) -> Real {
        0.5 * (self.span - self.outlet) * self.slope().tan()
    }

    /// Radius of the cylinder, D/2, or half the slot silo's width (m).
    pub fn radius(&self) -> Real {
        0.5 * self.span
    }

    /// Radius of the outlet, d/2, or half the slot's width (m).
    pub fn outlet_radius(&self) -> Real {
        0.5 * self.outlet
    }

    /// The silo's inside across its axis along x (m): from -D/2 to D/2 (the bands where beans
    /// enter lie in the x-z plane through the axis).
    pub fn across(&self) -> (Real, Real) {
        (-self.radius(), self.radius())
    }

    /// Its width across the axis, D or W (m).
    pub fn span(&self) -> Real {
        self.span
    }

    /// The walls: the hopper (a cone from the outlet's rim to the cylinder, or a flat annulus),
    /// the cylinder above it, and the gate disc over the outlet (last). The cone's and the
    /// cylinder's coordinate `s` is the height above their lower ends; the gate's and an
    /// annulus's the radius. A slot silo's walls are [`super::slot::walls`].
    pub fn walls(&self) -> Vec<Wall> {
        if let Some(depth) = self.depth {
            return super::slot::walls(self, depth);
        }
        let (h, o) = (self.hopper_height(), Vector::zeros());
        let (r0, r) = (self.outlet_radius(), self.radius());
        let hopper = if h > 0.0 {
            Wall::cone(SILO_WALLS[0], o, (r0, 0.0), (r, h))
        } else {
            Wall::disc(SILO_WALLS[0], o, 0.0, (r0, r))
        };
        vec![
            hopper,
            Wall::cylinder(SILO_WALLS[1], o, r, (h, self.height)),
            Wall::disc(SILO_WALLS[2], o, 0.0, (0.0, r0)),
        ]
    }

    /// Whether a particle of radius `r` centred at `x` lies inside the closed silo with at least
    /// `clearance` (m) between its surface and every wall: above the gate and below the top by
    /// r + clearance, that far inside the cylinder, and that far above the hopper's generator
    /// line in its meridian plane (z cos(slope) - (rho - d/2) sin(slope), its distance above
    /// the line, at least r + clearance). A slot silo's inside is [`super::slot::contains`].
    pub fn contains(&self, x: &Vector, r: Real, clearance: Real) -> bool {
        if let Some(depth) = self.depth {
            return super::slot::contains(self, depth, x, r, clearance);
        }
        let c = r + clearance;
        let q = radial(&Vector::zeros(), x);
        if q.z < c || q.z > self.height - c || q.rho > self.radius() - c {
            return false;
        }
        let th = self.slope();
        q.z * th.cos() - (q.rho - self.outlet_radius()) * th.sin() >= c
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::walls::{Shape, Walls};

    fn silo(angle: Real) -> Silo {
        Silo {
            span: 0.1,
            height: 0.2,
            hopper_angle_deg: angle,
            angle_from: AngleFrom::Horizontal,
            outlet: 0.03,
            depth: None,
        }
    }

    #[test]
    fn the_hopper_meets_the_outlet_and_the_cylinder_at_its_angle() {
        // 45 degrees: the hopper rises (0.05 - 0.015) m over as much; 60 degrees: tan 60 times.
        let s = silo(45.0);
        assert!((s.hopper_height() - 0.035).abs() < 1e-15);
        let w = s.walls();
        let names: Vec<&str> = w.iter().map(|w| w.name.as_str()).collect();
        assert_eq!(names, SILO_WALLS);
        let Shape::Cone(c) = &w[0].shape else {
            panic!("the hopper is a cone")
        };
        assert_eq!((c.r0, c.z0), (0.015, 0.0));
        assert!((c.r1 - 0.05).abs() < 1e-15 && (c.z1 - 0.035).abs() < 1e-15);
        // The generator's slope is the hopper angle.
        assert!((c.t.1.atan2(c.t.0) - 45f64.to_radians()).abs() < 1e-12);
        let Shape::Cylinder(cyl) = &w[1].shape else {
            panic!("the side wall is a cylinder")
        };
        assert_eq!((cyl.radius, cyl.z0, cyl.z1), (0.05, c.z1, 0.2));
        let Shape::Disc(g) = &w[2].shape else {
            panic!("the gate is a disc")
        };
        assert_eq!((g.ri, g.ro, g.z), (0.0, 0.015, 0.0));
        let steep = silo(60.0);
        assert!((steep.hopper_height() - 0.035 * 3f64.sqrt()).abs() < 1e-15);
        let v = Silo {
            angle_from: AngleFrom::Vertical,
            hopper_angle_deg: 30.0,
            ..silo(0.0)
        };
        assert!((v.hopper_height() - steep.hopper_height()).abs() < 1e-15);
        // The rims meet: cone top = cylinder bottom, gate edge = outlet rim.
        let mut walls = Walls::default();
        w.into_iter().for_each(|x| {
            walls.push(x);
        });
        let bits: Vec<u8> = walls.list.iter().map(|w| w.shared).collect();
        assert_eq!(bits, [0b11, 0b01, 0b10]);
    }

    #[test]
    fn a_flat_bottom_is_an_annulus() {
        let w = silo(0.0).walls();
        let Shape::Disc(d) = &w[0].shape else {
            panic!("a flat hopper is a disc")
        };
        assert_eq!((d.ri, d.ro, d.z), (0.015, 0.05, 0.0));
    }

    #[test]
    fn inside_is_above_the_hopper_and_within_the_cylinder() {
        let s = silo(45.0);
        let r = 0.003;
        assert!(s.contains(&Vector::new(0.0, 0.0, 0.1), r, 0.0));
        // Low in the hopper: at z = 0.02 its radius is 0.035; a bean there must be r / sin 45
        // inside it, horizontally.
        let inner = 0.035 - r * 2f64.sqrt();
        assert!(s.contains(&Vector::new(0.0, inner - 1e-6, 0.02), r, 0.0));
        assert!(!s.contains(&Vector::new(inner + 1e-6, 0.0, 0.02), r, 0.0));
        assert!(!s.contains(&Vector::new(0.0, 0.0, 0.5 * r), r, 0.0));
        assert!(!s.contains(&Vector::new(0.048, 0.0, 0.1), r, 0.0));
        assert!(!s.contains(&Vector::new(0.0, 0.0, 0.199), r, 0.0));
        // What it holds touches no wall.
        let walls = s.walls();
        let x = Vector::new(0.0, inner - 1e-6, 0.02);
        assert!(walls.iter().all(|w| w.closest(&x).dist >= r));
    }
}
