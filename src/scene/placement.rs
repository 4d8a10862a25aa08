//! Placement checks: a start that cannot be right is refused before the run.
//!
//! A bean that starts overlapping a wall or another bean is launched by the contact spring as
//! soon as the run starts (an overlap of a fifth of a radius stores as much energy as a fall of
//! several metres), so such a start is refused, with the bean, the overlap and what to do.
//!
//! - Beans placed by the scenario ([[bodies]], the lattice fill) may overlap by at most
//!   [`PLACED_TOLERANCE`] of the (smaller) radius: they are meant to touch at most.
//! - A saved state (a state fill, `--resume`, the settled-fill cache) carries the overlaps of
//!   its contacts under load: about 0.4 % of a radius at the bottom of the paper's silo, a few
//!   per cent in a fast impact. One beyond [`STATE_TOLERANCE`] was not saved from a run of
//!   these walls.
//! - Inflow insertions look for spots that overlap no bean and no wall
//!   ([`crate::scene::inflow::find_free_spot`]).

use crate::config::fields::Ctx;
use crate::config::{Scenario, ScenarioError};
use crate::math::{Real, Vector, DIM};
use crate::walls::Walls;
use std::collections::HashMap;

/// Largest overlap of a placed bean, as a fraction of its (smaller) radius.
pub const PLACED_TOLERANCE: Real = 0.01;

/// Largest overlap of a bean of a saved state, as a fraction of its (smaller) radius.
pub const STATE_TOLERANCE: Real = 0.2;

/// What a bean overlaps.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Other {
    /// Wall of this index.
    Wall(usize),
    /// Bean of this index in the list checked.
    Bean(usize),
}

/// The worst overlap found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Overlap {
    /// Index of the bean in the list checked.
    pub bean: usize,
    /// What it overlaps.
    pub other: Other,
    /// Overlap depth (m).
    pub depth_m: Real,
    /// The radius the tolerance is a fraction of (m): the bean's, or the smaller of two.
    pub radius_m: Real,
}

impl Overlap {
    /// The overlap as a fraction of the radius.
    pub fn ratio(&self) -> Real {
        self.depth_m / self.radius_m
    }

    /// "overlaps the wall "floor" by 0.750 mm, 20.0 % of its radius (3.750 mm); at most 1 % is
    /// accepted", with `name(j)` naming bean `j`.
    pub fn describe(
        &self,
        walls: &Walls,
        tolerance: Real,
        name: impl Fn(usize) -> String,
    ) -> String {
        let what = match self.other {
            Other::Wall(w) => format!("the wall \"{}\"", walls.list[w].name),
            Other::Bean(j) => name(j),
        };
        let whose = match self.other {
            Other::Wall(_) => "its radius",
            Other::Bean(_) => "the smaller radius",
        };
        format!(
            "overlaps {what} by {:.3} mm, {:.1} % of {whose} ({:.3} mm); at most {} % is accepted",
            self.depth_m * 1e3,
            100.0 * self.ratio(),
            self.radius_m * 1e3,
            100.0 * tolerance
        )
    }

    /// What to do about a placed bean: how far to move it.
    pub fn advice(&self) -> String {
        match self.other {
            Other::Wall(_) => format!(
                "move its centre {:.3} mm or more away from the wall (it touches the wall when its centre is one radius from it)",
                self.depth_m * 1e3
            ),
            Other::Bean(_) => format!(
                "move the two {:.3} mm or more apart (they touch when their centres are the sum of their radii apart)",
                self.depth_m * 1e3
            ),
        }
    }
}

/// The worst overlap beyond `tolerance` (a fraction of the radius) of the beans at `pos` with
/// radii `radius` with the active walls and with each other, if any.
pub fn worst_overlap(
    pos: &[Vector],
    radius: &[Real],
    walls: &Walls,
    tolerance: Real,
) -> Option<Overlap> {
    let mut worst: Option<Overlap> = None;
    // The deepest by ratio; of equal ones the first in (bean, other) order, whatever the order
    // they are found in.
    let key = |o: &Overlap| {
        let other = match o.other {
            Other::Wall(k) => (0, k),
            Other::Bean(j) => (1, j),
        };
        (o.bean, other)
    };
    let mut consider = |o: Overlap| {
        if o.ratio() > tolerance
            && worst.is_none_or(|w| {
                o.ratio() > w.ratio() || (o.ratio() == w.ratio() && key(&o) < key(&w))
            })
        {
            worst = Some(o);
        }
    };
    for (i, (x, &r)) in pos.iter().zip(radius).enumerate() {
        for (k, w) in walls.list.iter().enumerate().filter(|(_, w)| w.active) {
            let d = w.closest(x).dist;
            if d < r {
                consider(Overlap {
                    bean: i,
                    other: Other::Wall(k),
                    depth_m: r - d,
                    radius_m: r,
                });
            }
        }
    }
    // Bean pairs: beans binned in cubic cells of the largest diameter, each pair seen once from
    // the lower index among the 3^DIM cells round a bean's own (linear in the beans).
    let rmax = radius.iter().copied().fold(0.0, Real::max);
    if rmax > 0.0 {
        let size = 2.0 * rmax;
        let cell = |x: &Vector| {
            let mut c = [0i64; 3];
            for (k, v) in x.iter().enumerate() {
                c[k] = (v / size).floor() as i64;
            }
            c
        };
        let mut cells: HashMap<[i64; 3], Vec<usize>> = HashMap::new();
        for (i, x) in pos.iter().enumerate() {
            cells.entry(cell(x)).or_default().push(i);
        }
        let span = |k: usize| if k < DIM { -1..=1 } else { 0..=0 };
        for (i, x) in pos.iter().enumerate() {
            let c = cell(x);
            for dx in span(0) {
                for dy in span(1) {
                    for dz in span(2) {
                        let Some(list) = cells.get(&[c[0] + dx, c[1] + dy, c[2] + dz]) else {
                            continue;
                        };
                        for &j in list.iter().filter(|&&j| j > i) {
                            let d = (x - pos[j]).norm();
                            let sum = radius[i] + radius[j];
                            if d < sum {
                                consider(Overlap {
                                    bean: j,
                                    other: Other::Bean(i),
                                    depth_m: sum - d,
                                    radius_m: radius[i].min(radius[j]),
                                });
                            }
                        }
                    }
                }
            }
        }
    }
    worst
}

/// Refuses a start whose placed beans (the lattice fill, then the bodies) overlap a wall or
/// each other beyond [`PLACED_TOLERANCE`] (see this module's text).
pub(crate) fn check_placed(cx: &Ctx, scn: &Scenario) -> Result<(), ScenarioError> {
    let p = scn.initial_particles();
    let walls = scn.all_walls();
    let lattice = p.len() - scn.bodies.len();
    let Some(o) = worst_overlap(&p.pos, &p.radius, &walls, PLACED_TOLERANCE) else {
        return Ok(());
    };
    let name = |j: usize| {
        if j >= lattice {
            format!("bodies.{}", j - lattice)
        } else {
            format!("lattice bean {j} at {} m", crate::math::show(&p.pos[j], 4))
        }
    };
    let what = o.describe(&walls, PLACED_TOLERANCE, name);
    if o.bean >= lattice {
        let i = o.bean - lattice;
        return Err(cx.err(
            &format!("bodies.{i}.position_m"),
            format!("body {i} {what}: {}", o.advice()),
        ));
    }
    let fix = match o.other {
        // (The lattice, the outlet and the discharge bands come from `[silo]` still.)
        Other::Wall(k) if !walls.list[k].triangles().is_empty() => "the mesh wall cuts into the lattice fill, which is placed in the `[silo]` of the file: make `[silo]` fit inside the mesh, or scale and shift the mesh (`stl_unit_m`, `offset_m`)",
        Other::Wall(_) => "an extra `[[walls]]` segment crosses the lattice fill: move it out of the silo, or give these beans as `[[bodies]]`",
        Other::Bean(_) => "a body lies in the lattice fill (it fills the silo bottom-up): move the body above the fill or out of the silo",
    };
    Err(cx.err("particles.fill", format!("{} {what}: {fix}", name(o.bean))))
}

#[cfg(all(test, not(dim3)))]
mod tests {
    use super::*;
    use crate::walls::Wall;

    fn floor() -> Walls {
        let mut w = Walls::default();
        w.push(Wall::new(
            "floor",
            Vector::new(-0.1, 0.0),
            Vector::new(0.1, 0.0),
        ));
        w
    }

    #[test]
    fn a_bean_sunk_into_the_floor_is_found_with_its_depth() {
        let r = 0.00375;
        let pos = [Vector::new(0.0, 0.8 * r), Vector::new(0.05, r)];
        let o = worst_overlap(&pos, &[r, r], &floor(), PLACED_TOLERANCE).expect("an overlap");
        assert_eq!((o.bean, o.other), (0, Other::Wall(0)));
        assert!((o.ratio() - 0.2).abs() < 1e-9, "{o:?}");
        let text = o.describe(&floor(), PLACED_TOLERANCE, |j| format!("bean {j}"));
        assert!(
            text.contains("0.750 mm") && text.contains("20.0 %"),
            "{text}"
        );
        // Resting on it (within the tolerance) is fine.
        let touching = [Vector::new(0.0, r * (1.0 - 0.5 * PLACED_TOLERANCE))];
        assert_eq!(
            worst_overlap(&touching, &[r], &floor(), PLACED_TOLERANCE),
            None
        );
    }

    #[test]
    fn the_cell_search_finds_the_same_worst_pair_as_every_pair_checked() {
        // A jumbled pile of 400 beans of two sizes: the cells give the brute force's answer.
        let mut rng = crate::math::rng::Rng::new(7);
        let r = |rng: &mut crate::math::rng::Rng| if rng.uniform() < 0.5 { 0.003 } else { 0.00375 };
        let radius: Vec<Real> = (0..400).map(|_| r(&mut rng)).collect();
        let pos: Vec<Vector> = (0..400)
            .map(|_| Vector::new(0.12 * rng.uniform() - 0.06, 0.12 * rng.uniform()))
            .collect();
        let mut brute: Option<(Real, usize, usize)> = None;
        for i in 0..pos.len() {
            for j in i + 1..pos.len() {
                let depth = radius[i] + radius[j] - (pos[i] - pos[j]).norm();
                let ratio = depth / radius[i].min(radius[j]);
                if ratio > PLACED_TOLERANCE && brute.is_none_or(|b| ratio > b.0) {
                    brute = Some((ratio, j, i));
                }
            }
        }
        let (ratio, b, a) = brute.expect("overlaps in a jumbled pile");
        let o = worst_overlap(&pos, &radius, &Walls::default(), PLACED_TOLERANCE).unwrap();
        assert_eq!((o.bean, o.other), (b, Other::Bean(a)));
        assert_eq!(o.ratio(), ratio);
    }

    #[test]
    fn the_worst_of_several_bean_pairs_is_reported() {
        let r = 0.003;
        let pos = [
            Vector::new(0.0, 0.1),
            Vector::new(0.0059, 0.1),
            Vector::new(0.02, 0.1),
            Vector::new(0.0254, 0.1),
        ];
        let o = worst_overlap(&pos, &[r; 4], &Walls::default(), PLACED_TOLERANCE).unwrap();
        assert_eq!((o.bean, o.other), (3, Other::Bean(2)));
        assert!((o.depth_m - 0.0006).abs() < 1e-12);
    }
}
