//! The 3-D slot silo: the paper's 2-D silo given a depth, a flat-walled bin of width W and
//! height H over a symmetric hopper that ends at a slot outlet of width d, between a front and
//! a back wall a depth D apart, like the thin glass-walled silos of lab experiments. It is the
//! bridge between the 2-D paper and 3-D: the same cross-section (the 2-D [`super::silo`]'s, in
//! the x-z plane), with the walls a few bean diameters apart.
//!
//! Coordinates (m), as the round silo's ([`super::silo3d`]): z up, the outlet in the plane
//! z = 0, centred on the z axis: the slot is |x| <= d/2, |y| <= D/2 at z = 0. The silo spans
//! |x| <= W/2 and |y| <= D/2. The hopper planes rise at the hopper angle from the outlet's
//! edges x = -d/2 and x = d/2 to the side walls, h = (W - d)/2 tan(slope) high (the 2-D
//! silo's hopper height).
//!
//! The walls ([`walls`]), all rectangles: "left_wall", "left_hopper", "right_hopper",
//! "right_wall" (as the 2-D silo's, their first edge from the lower end up, so a wall's
//! coordinate `s` grows upwards as the paper counts its segments), "front" (y = -D/2) and
//! "back" (y = D/2) over the whole cross-section (their first edge up, from z = 0 to H), and
//! "gate" (the slot, last, first edge along x: the scene opens the wall named "gate" at t = 0).

use super::silo3d::Silo;
use crate::math::{Real, Vector};
use crate::walls::Wall;

/// Names of the slot silo's walls, in the order [`walls`] returns them.
pub const SLOT_WALLS: [&str; 7] = [
    "left_wall",
    "left_hopper",
    "right_hopper",
    "right_wall",
    "front",
    "back",
    "gate",
];

/// The walls of the slot silo `s` of depth `depth` (m): see the module's description.
pub(super) fn walls(s: &Silo, depth: Real) -> Vec<Wall> {
    let (w, h, hh, o) = (s.span, s.height, s.hopper_height(), s.outlet);
    let (hw, ho, y0) = (0.5 * w, 0.5 * o, -0.5 * depth);
    let across = Vector::new(0.0, depth, 0.0);
    // The hopper's run from the outlet's edge to the side wall, outwards and up.
    let run = 0.5 * (w - o);
    let rect =
        |name: &str, corner: Vector, a: Vector, b: Vector| Wall::rectangle(name, corner, a, b);
    vec![
        rect(
            SLOT_WALLS[0],
            Vector::new(-hw, y0, hh),
            Vector::new(0.0, 0.0, h - hh),
            across,
        ),
        rect(
            SLOT_WALLS[1],
            Vector::new(-ho, y0, 0.0),
            Vector::new(-run, 0.0, hh),
            across,
        ),
        rect(
            SLOT_WALLS[2],
            Vector::new(ho, y0, 0.0),
            Vector::new(run, 0.0, hh),
            across,
        ),
        rect(
            SLOT_WALLS[3],
            Vector::new(hw, y0, hh),
            Vector::new(0.0, 0.0, h - hh),
            across,
        ),
        rect(
            SLOT_WALLS[4],
            Vector::new(-hw, y0, 0.0),
            Vector::new(0.0, 0.0, h),
            Vector::new(w, 0.0, 0.0),
        ),
        rect(
            SLOT_WALLS[5],
            Vector::new(-hw, -y0, 0.0),
            Vector::new(0.0, 0.0, h),
            Vector::new(w, 0.0, 0.0),
        ),
        rect(
            SLOT_WALLS[6],
            Vector::new(-ho, y0, 0.0),
            Vector::new(o, 0.0, 0.0),
            across,
        ),
    ]
}

/// Whether a particle of radius `r` centred at `x` lies inside the closed slot silo `s` of
/// depth `depth` (m) with at least `clearance` (m) between its surface and every wall: within
/// the bin (|x| <= W/2, |y| <= D/2, 0 <= z <= H) by r + clearance, and that far above both
/// hopper planes (z cos(slope) - (|x| - d/2) sin(slope), the distance above the plane through
/// the outlet's edge on that side).
pub(super) fn contains(s: &Silo, depth: Real, x: &Vector, r: Real, clearance: Real) -> bool {
    let c = r + clearance;
    if x.x.abs() > 0.5 * s.span - c || x.y.abs() > 0.5 * depth - c {
        return false;
    }
    if x.z < c || x.z > s.height - c {
        return false;
    }
    let th = s.slope();
    x.z * th.cos() - (x.x.abs() - 0.5 * s.outlet) * th.sin() >= c
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::silo::AngleFrom;
    use crate::walls::{Shape, Walls};

    fn slot(angle: Real) -> Silo {
        Silo {
            span: 0.4,
            height: 1.2,
            hopper_angle_deg: angle,
            angle_from: AngleFrom::Horizontal,
            outlet: 0.06,
            depth: Some(0.03),
        }
    }

    #[test]
    fn the_hopper_planes_rise_at_the_angle_from_the_slot_to_the_side_walls() {
        // 45 degrees: (0.4 - 0.06)/2 = 0.17 m high, as the 2-D silo's hopper.
        let s = slot(45.0);
        assert!((s.hopper_height() - 0.17).abs() < 1e-15);
        let w = s.walls();
        let names: Vec<&str> = w.iter().map(|w| w.name.as_str()).collect();
        assert_eq!(names, SLOT_WALLS);
        let Shape::Rectangle(lh) = &w[1].shape else {
            panic!("a rectangle")
        };
        // From the outlet's left edge up and out at 45 degrees, across the whole depth.
        assert!((lh.corner - Vector::new(-0.03, -0.015, 0.0)).norm() < 1e-15);
        assert!((lh.ua.z.atan2(-lh.ua.x) - 45f64.to_radians()).abs() < 1e-12);
        assert!((lh.len_a - 0.17 * 2f64.sqrt()).abs() < 1e-12 && lh.len_b == 0.03);
        // Its top edge is the side wall's lower edge, the gate's edges its lower one.
        let top = lh.corner + lh.ua * lh.len_a;
        assert!(w[0].closest(&top).dist < 1e-12);
        assert!(w[6].closest(&lh.corner).dist < 1e-12);
        // The front and back walls are the depth apart and cover the cross-section.
        for (k, y) in [(4, -0.015), (5, 0.015)] {
            let Shape::Rectangle(f) = &w[k].shape else {
                panic!("a rectangle")
            };
            assert_eq!(f.n.abs(), Vector::new(0.0, 1.0, 0.0));
            assert_eq!(f.corner.y, y);
            assert!((f.len_a, f.len_b) == (1.2, 0.4));
        }
        let mut walls = Walls::default();
        w.into_iter().for_each(|x| {
            walls.push(x);
        });
        assert_eq!(walls.find("gate"), Some(6));
    }

    #[test]
    fn inside_is_above_both_hopper_planes_between_the_front_and_back_walls() {
        let s = slot(45.0);
        let r = 0.003;
        assert!(s.contains(&Vector::new(0.0, 0.0, 0.5), r, 0.0));
        // At z = 0.1 the hopper's inside is |x| < 0.13; a bean must be r / sin 45 inside it.
        let inner = 0.13 - r * 2f64.sqrt();
        assert!(s.contains(&Vector::new(inner - 1e-6, 0.0, 0.1), r, 0.0));
        assert!(!s.contains(&Vector::new(-inner - 1e-6, 0.0, 0.1), r, 0.0));
        assert!(s.contains(&Vector::new(0.0, 0.015 - r - 1e-6, 0.5), r, 0.0));
        assert!(!s.contains(&Vector::new(0.0, -0.015 + r - 1e-6, 0.5), r, 0.0));
        assert!(!s.contains(&Vector::new(0.0, 0.0, 0.5 * r), r, 0.0));
        assert!(!s.contains(&Vector::new(0.199, 0.0, 0.5), r, 0.0));
        // What it holds touches no wall.
        let x = Vector::new(inner - 1e-6, 0.015 - r - 1e-6, 0.1);
        assert!(s.contains(&x, r, 0.0));
        assert!(s.walls().iter().all(|w| w.closest(&x).dist >= r));
    }
}
