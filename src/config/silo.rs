//! Silo geometry: a flat-walled 2-D bin of width W and height H over a symmetric hopper that
//! ends at an outlet of width D, closed by a gate until the discharge starts.
//!
//! Coordinates (m): x to the right, y up; the outlet is the segment from
//! ((W - D)/2, 0) to ((W + D)/2, 0), so y = 0 is the outlet plane. The height H is measured from
//! the outlet plane to the top of the side walls (the paper gives 1.2 m for "the silo"; Fig. 2
//! is not in our copy of the paper).
//!
//! Hopper angle: the paper's "bottom angle" (15-60 degrees) is read from the horizontal by
//! default, so 15 degrees is a nearly flat bottom and 60 a steep hopper; this fits the text
//! (a higher angle discharges faster with a V-shaped interface). The reading from the vertical is
//! reachable with `angle_from = "vertical"`.
//!
//! The 3-D engine's silo, a cylinder over a conical hopper with a round outlet, is
//! [`crate::config::silo3d`]; there `Silo` and its wall names are that one's, with the same
//! methods (`slope`, `hopper_height`, `walls`, `contains`, `across`, `span`).

use crate::math::Real;
#[cfg(not(dim3))]
use crate::math::Vector;
#[cfg(not(dim3))]
use crate::walls::Wall;

#[cfg(dim3)]
pub use super::silo3d::{Silo, SIDE_WALLS, SILO_WALLS};

/// Which direction the hopper angle is measured from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AngleFrom {
    /// From the horizontal (default): the hopper wall's slope angle.
    Horizontal,
    /// From the vertical (the hopper's half-angle).
    Vertical,
}

/// Slope of hopper walls from the horizontal (radians) for a hopper angle of `deg` degrees
/// measured from `from`.
pub fn slope_of(deg: Real, from: AngleFrom) -> Real {
    match from {
        AngleFrom::Horizontal => deg.to_radians(),
        AngleFrom::Vertical => (90.0 - deg).to_radians(),
    }
}

/// The silo's shape.
#[cfg(not(dim3))]
#[derive(Clone, Debug, PartialEq)]
pub struct Silo {
    /// Inner width W (m).
    pub width: Real,
    /// Height H from the outlet plane to the top of the side walls (m).
    pub height: Real,
    /// Hopper angle as given (degrees).
    pub hopper_angle_deg: Real,
    /// Convention of the angle.
    pub angle_from: AngleFrom,
    /// Outlet width D (m).
    pub outlet_width: Real,
}

/// Names of the silo's walls, in the order [`Silo::walls`] returns them.
#[cfg(not(dim3))]
pub const SILO_WALLS: [&str; 5] = [
    "left_wall",
    "left_hopper",
    "right_hopper",
    "right_wall",
    "gate",
];

/// The side walls a bean outside the silo's footprint below its top went through: the left
/// and the right one.
#[cfg(not(dim3))]
pub const SIDE_WALLS: (&str, &str) = ("left_wall", "right_wall");

#[cfg(not(dim3))]
impl Silo {
    /// Slope of the hopper walls from the horizontal (radians).
    pub fn slope(&self) -> Real {
        slope_of(self.hopper_angle_deg, self.angle_from)
    }

    /// The silo's inside across along x (m): from 0 to W.
    pub fn across(&self) -> (Real, Real) {
        (0.0, self.width)
    }

    /// Its width, W (m).
    pub fn span(&self) -> Real {
        self.width
    }

    /// Height of the hopper section above the outlet plane (m).
    pub fn hopper_height(&self) -> Real {
        0.5 * (self.width - self.outlet_width) * self.slope().tan()
    }

    /// x of the outlet's left and right lips (m).
    pub fn outlet_lips(&self) -> (Real, Real) {
        let c = 0.5 * self.width;
        (c - 0.5 * self.outlet_width, c + 0.5 * self.outlet_width)
    }

    /// The walls: side walls, hopper walls, and the gate across the outlet (last).
    /// Each wall runs from its lower end to its upper end (the gate from left to right), so a
    /// wall's coordinate `s` grows upwards, as the paper counts its 10 segments.
    pub fn walls(&self) -> Vec<Wall> {
        let h = self.hopper_height();
        let (xl, xr) = self.outlet_lips();
        let w = self.width;
        vec![
            Wall::new(
                SILO_WALLS[0],
                Vector::new(0.0, h),
                Vector::new(0.0, self.height),
            ),
            Wall::new(SILO_WALLS[1], Vector::new(xl, 0.0), Vector::new(0.0, h)),
            Wall::new(SILO_WALLS[2], Vector::new(xr, 0.0), Vector::new(w, h)),
            Wall::new(
                SILO_WALLS[3],
                Vector::new(w, h),
                Vector::new(w, self.height),
            ),
            Wall::new(SILO_WALLS[4], Vector::new(xl, 0.0), Vector::new(xr, 0.0)),
        ]
    }

    /// Whether a particle of radius `r` centred at `x` lies inside the closed silo with at least
    /// `clearance` (m) between its surface and every wall.
    pub fn contains(&self, x: &Vector, r: Real, clearance: Real) -> bool {
        let c = r + clearance;
        if x.x < c || x.x > self.width - c || x.y < c || x.y > self.height - c {
            return false;
        }
        let th = self.slope();
        let (xl, xr) = self.outlet_lips();
        // Distance above each hopper line (positive inside).
        let dl = (x.y * th.cos() + (x.x - xl) * th.sin()) - 0.0;
        let dr = (x.y * th.cos() - (x.x - xr) * th.sin()) - 0.0;
        dl >= c && dr >= c
    }
}

#[cfg(all(test, not(dim3)))]
mod tests {
    use super::*;

    #[test]
    fn geometry() {
        let s = Silo {
            width: 0.4,
            height: 1.2,
            hopper_angle_deg: 45.0,
            angle_from: AngleFrom::Horizontal,
            outlet_width: 0.06,
        };
        assert!((s.hopper_height() - 0.17).abs() < 1e-12);
        let w = s.walls();
        assert!((w[1].vertex(1).unwrap() - Vector::new(0.0, 0.17)).norm() < 1e-12);
        assert!(s.contains(&Vector::new(0.2, 0.1), 0.003, 0.0));
        assert!(!s.contains(&Vector::new(0.05, 0.05), 0.003, 0.0));
        let v = Silo {
            angle_from: AngleFrom::Vertical,
            hopper_angle_deg: 30.0,
            ..s.clone()
        };
        assert!((v.slope() - 60f64.to_radians()).abs() < 1e-12);
    }
}
