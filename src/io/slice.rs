//! The mid-plane slice of a 3-D scene: what an experiment shows through a glass wall. The
//! plane is vertical, normal to y, through the middle of the walls' extent in y (the axis of a
//! round silo, the middle of a slot); the beans whose centres lie within one diameter of it
//! are drawn as 2-D disks of their radius, the nearest last (on top), and the walls as their
//! cuts by the plane. Coordinates in the slice: (x, z) (m), z up.

use crate::io::snapshot::WallGeom;

/// Distance (m) within which a wall outline's point counts as lying in the plane.
const IN_PLANE_M: f32 = 1e-6;

/// The slice plane: y = `y` (m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Slice {
    /// The plane's y (m).
    pub y: f32,
}

impl Slice {
    /// The plane through the middle of the walls' extent in y.
    pub fn of_walls(walls: &[WallGeom]) -> Option<Slice> {
        let ys = walls.iter().flat_map(|w| {
            let corners = w.triangles.iter().flatten();
            w.points.iter().chain(corners).map(|p| p[1])
        });
        let (lo, hi) = ys.fold((f32::MAX, f32::MIN), |(a, b), y| (a.min(y), b.max(y)));
        (lo <= hi).then_some(Slice { y: 0.5 * (lo + hi) })
    }

    /// The walls' cuts by the plane, as (x, z) polylines: each outline segment lying in the
    /// plane (a cylinder's or cone's generators there, a rectangle's edge), or for an outline
    /// that only crosses it (a disc's rim), the chord between its extreme points in the plane.
    pub fn walls(&self, walls: &[WallGeom]) -> Vec<Vec<[f32; 2]>> {
        let on = |p: &[f32; 3]| (p[1] - self.y).abs() < IN_PLANE_M;
        let xz = |p: &[f32; 3]| [p[0], p[2]];
        let mut out = Vec::new();
        for w in walls {
            // A mesh: each triangle's cut, the segment between the points where its edges
            // cross the plane.
            for t in &w.triangles {
                let cut: Vec<[f32; 2]> = (0..3)
                    .filter_map(|k| {
                        let (a, b) = (t[k], t[(k + 1) % 3]);
                        let (fa, fb) = (a[1] - self.y, b[1] - self.y);
                        ((fa < 0.0) != (fb < 0.0)).then(|| {
                            let u = fa / (fa - fb);
                            [a[0] + (b[0] - a[0]) * u, a[2] + (b[2] - a[2]) * u]
                        })
                    })
                    .collect();
                if cut.len() == 2 {
                    out.push(cut);
                }
            }
            if w.points.is_empty() {
                continue;
            }
            let before = out.len();
            for s in w.points.windows(2) {
                if on(&s[0]) && on(&s[1]) {
                    out.push(vec![xz(&s[0]), xz(&s[1])]);
                }
            }
            if out.len() == before {
                let pts: Vec<[f32; 2]> = w.points.iter().filter(|p| on(p)).map(xz).collect();
                let lo = pts.iter().min_by(|a, b| a[0].total_cmp(&b[0]));
                let hi = pts.iter().max_by(|a, b| a[0].total_cmp(&b[0]));
                if let (Some(lo), Some(hi)) = (lo, hi) {
                    if lo != hi {
                        out.push(vec![*lo, *hi]);
                    }
                }
            }
        }
        out
    }

    /// The indices of the beans (centres `pos`, radii `radius`, m) within one diameter of the
    /// plane, the farthest first so that the nearest are drawn on top.
    pub fn beans(&self, pos: &[[f32; 3]], radius: &[f32]) -> Vec<usize> {
        let mut near: Vec<(f32, usize)> = pos
            .iter()
            .zip(radius)
            .enumerate()
            .filter_map(|(i, (p, &r))| {
                let d = (p[1] - self.y).abs();
                (d < 2.0 * r).then_some((d, i))
            })
            .collect();
        near.sort_by(|a, b| b.0.total_cmp(&a.0));
        near.into_iter().map(|(_, i)| i).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wall(name: &str, points: Vec<[f32; 3]>) -> WallGeom {
        WallGeom {
            name: name.into(),
            points,
            triangles: Vec::new(),
        }
    }

    #[test]
    fn the_plane_halves_the_walls_and_cuts_their_outlines() {
        // A box wall from y = -0.1 to 0.3 m: the plane is y = 0.1; a rectangle standing in the
        // plane gives its edges; a ring crossing it (a disc's rim at y = 0.1 +- 0.05) gives
        // the chord between its two points in the plane.
        let rect = wall(
            "back",
            vec![
                [0.0, -0.1, 0.0],
                [1.0, -0.1, 0.0],
                [1.0, 0.3, 0.0],
                [0.0, 0.3, 0.0],
            ],
        );
        let s = Slice::of_walls(std::slice::from_ref(&rect)).unwrap();
        assert!((s.y - 0.1).abs() < 1e-7);
        let upright = wall(
            "side",
            vec![[0.2, 0.1, 0.0], [0.2, 0.1, 0.5], [0.4, 0.1, 0.5]],
        );
        let n = 8;
        let rim: Vec<[f32; 3]> = (0..=n)
            .map(|k| {
                let phi = std::f32::consts::TAU * k as f32 / n as f32;
                [0.5 + 0.05 * phi.cos(), 0.1 + 0.05 * phi.sin(), 0.0]
            })
            .collect();
        let cuts = s.walls(&[rect, upright, wall("gate", rim)]);
        assert_eq!(cuts.len(), 3, "{cuts:?}");
        assert_eq!(cuts[0], vec![[0.2, 0.0], [0.2, 0.5]]);
        assert_eq!(cuts[1], vec![[0.2, 0.5], [0.4, 0.5]]);
        let chord = &cuts[2];
        assert!((chord[0][0] - 0.45).abs() < 1e-6 && (chord[1][0] - 0.55).abs() < 1e-6);
    }

    #[test]
    fn beans_within_a_diameter_of_the_plane_nearest_last() {
        let s = Slice { y: 0.0 };
        let pos = [
            [0.0, 0.0, 0.0],
            [0.0, 0.005, 0.0],
            [0.0, -0.0059, 0.0],
            [0.0, 0.0061, 0.0],
        ];
        let radius = [0.003; 4];
        // 2 r = 6 mm: the last bean (6.1 mm away) is out; the others farthest first.
        assert_eq!(s.beans(&pos, &radius), vec![2, 1, 0]);
    }
}
