//! Open boundaries: where a bean may leave a scene without a wall stopping it, and what happens
//! to it then.
//!
//! - A silo's top is open. A bean that bounces out over the top of its side walls (the paper's
//!   beans rebound with e ~ 0.99 under the gamma reading of Table 1) and lands outside the
//!   silo's footprint can never come back: it is removed, counted in the summary's `lost`, and
//!   a warning event names it, where it went and when. The run goes on.
//! - A scene without a silo (the demos: a floor, an incline) is open on every side that has no
//!   wall: a bean that leaves the box of its walls and starting beans by more than
//!   [`BOX_MARGIN_M`] (or ten of its diameters) is removed the same way. Above the box nothing
//!   is removed while gravity points down: a bean thrown up comes back.
//! - The silo's outlet is open once the gate opens: the discharge process counts and removes the
//!   beans that fall through it ([`crate::scene::outflow::Outflow`]); before that, a bean below the
//!   closed gate went through it and the run stops (see below).
//!
//! A bean that goes through a wall is not a bean leaving through an open boundary but a
//! numerical error (tunnelling, a time step too large for the contacts): the wall contacts find
//! it in the step it happens ([`World::crossing`]) and the run guard stops the run with the
//! dt advice. As a second line, a bean found outside a silo's footprint well below the top of
//! its walls (more than two diameters) can only have gone through a side wall: it is flagged as
//! a crossing too, never removed as lost.
//!
//! The sweep runs at the run guard's steps (deterministic step numbers, so a resumed run removes
//! the same beans at the same steps as the uninterrupted one).

use crate::engine::{Crossing, World};
use crate::math::{Real, Vector, DIM, UP};
use crate::scene::process::RunLog;

/// How far beyond the box of a wall-bounded scene a bean must be to count as gone (m), at least.
pub const BOX_MARGIN_M: Real = 0.1;

/// The open boundaries of a scene.
#[derive(Clone, Debug, PartialEq)]
pub enum OpenBoundaries {
    /// A silo open at the top: its footprint is 0 <= x <= `width_m` (in 3-D the disc of that
    /// diameter about the z axis), its side walls end at `height_m` (m); `side_walls` are their
    /// indices among the world's walls (the cylinder twice in 3-D).
    SiloTop {
        /// Inner width (m).
        width_m: Real,
        /// Height of the side walls' tops above the outlet plane (m).
        height_m: Real,
        /// Wall indices of the left and right side walls.
        side_walls: (usize, usize),
    },
    /// A scene without a silo: the box of its walls and starting beans (m).
    Box {
        /// Lower corner (m).
        lo: Vector,
        /// Upper corner (m).
        hi: Vector,
        /// Nothing is removed above the box (gravity points down).
        open_above: bool,
    },
}

/// Where a bean outside the scene went.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Gone {
    /// Over the top of the silo's side walls.
    OverTheTop,
    /// Out of the scene's box on a side without a wall.
    OutOfTheScene,
}

impl OpenBoundaries {
    /// The open boundaries of a silo whose side walls are walls `side_walls` of the world.
    pub fn silo(width_m: Real, height_m: Real, side_walls: (usize, usize)) -> Self {
        OpenBoundaries::SiloTop {
            width_m,
            height_m,
            side_walls,
        }
    }

    /// The box of a scene without a silo: its walls' ends and its beans' extents.
    pub fn scene_box(w: &World) -> Self {
        let mut lo = Vector::repeat(Real::INFINITY);
        let mut hi = Vector::repeat(Real::NEG_INFINITY);
        for wall in &w.walls.list {
            let (a, b) = wall.bounds();
            (lo, hi) = (lo.inf(&a), hi.sup(&b));
        }
        let p = &w.particles;
        for (x, &r) in p.pos.iter().zip(&p.radius) {
            lo = lo.inf(&x.add_scalar(-r));
            hi = hi.sup(&x.add_scalar(r));
        }
        OpenBoundaries::Box {
            lo,
            hi,
            open_above: w.gravity[UP] < 0.0,
        }
    }

    /// Where the bean at `x` of radius `r` went, if it left, or `Err(wall)` if it can only have
    /// gone through wall `wall`.
    pub fn classify(&self, x: &Vector, r: Real) -> Result<Option<Gone>, usize> {
        match *self {
            OpenBoundaries::SiloTop {
                width_m,
                height_m,
                side_walls,
            } => {
                let (left, right) = outside_footprint(width_m, x, r);
                if !(left || right) {
                    return Ok(None);
                }
                if x[UP] < height_m - 4.0 * r {
                    return Err(if left { side_walls.0 } else { side_walls.1 });
                }
                Ok(Some(Gone::OverTheTop))
            }
            OpenBoundaries::Box { lo, hi, open_above } => {
                let m = BOX_MARGIN_M.max(20.0 * r);
                // Below or beside the box; above it too unless gravity points down.
                let out = (0..DIM)
                    .any(|d| x[d] < lo[d] - m || x[d] > hi[d] + m && (d != UP || !open_above));
                Ok(out.then_some(Gone::OutOfTheScene))
            }
        }
    }

    /// Removes the beans that left through an open boundary, with a warning event each, and
    /// flags any that can only have gone through a wall ([`World::flag_crossing`]). Returns how
    /// many were removed. Beans are left alone once a crossing is flagged: the guard stops the
    /// run on it.
    pub fn sweep(&self, w: &mut World, log: &mut RunLog) -> usize {
        if w.crossing().is_some() {
            return 0;
        }
        let mut removed = 0;
        for i in 0..w.particles.len() {
            let p = &w.particles;
            if p.remove[i] {
                continue;
            }
            let (x, r, v, id) = (p.pos[i], p.radius[i], p.vel[i], p.id[i]);
            match self.classify(&x, r) {
                Ok(None) => {}
                Ok(Some(gone)) => {
                    let (t, lost) = (w.time, log.lost + 1);
                    let place = match gone {
                        Gone::OverTheTop => "over the top of the silo's side walls",
                        Gone::OutOfTheScene => "out of the scene (no wall on that side)",
                    };
                    log.warn(
                        t,
                        format!(
                            "bean {id} left {place}: at {} m moving at {} m/s, t = {t:.4} s; removed ({lost} lost so far, the summary's `lost`)",
                            crate::math::show(&x, 4),
                            crate::math::show(&v, 3)
                        ),
                    );
                    log.lost = lost;
                    w.remove_particle(i);
                    removed += 1;
                }
                Err(wall) => {
                    w.flag_crossing(Crossing { id, wall });
                    return removed;
                }
            }
        }
        removed
    }
}

/// Whether a bean at `x` of radius `r` lies beyond the left and the right side of a silo of
/// width `width_m` (m): x < 0 or x > W in 2-D; in 3-D beyond the cylinder of diameter
/// `width_m` about the z axis, reported as the left side (the one side wall).
#[inline]
fn outside_footprint(width_m: Real, x: &Vector, r: Real) -> (bool, bool) {
    #[cfg(not(dim3))]
    return (x.x < -r, x.x > width_m + r);
    #[cfg(dim3)]
    (x.x.hypot(x.y) > 0.5 * width_m + r, false)
}

#[cfg(all(test, not(dim3)))]
mod tests {
    use super::*;

    #[test]
    fn silo_beans_go_over_the_top_or_through_a_side_wall() {
        let b = OpenBoundaries::silo(0.4, 1.2, (0, 3));
        let r = 0.003;
        assert_eq!(b.classify(&Vector::new(0.2, 1.5), r), Ok(None));
        assert_eq!(b.classify(&Vector::new(0.401, 1.0), r), Ok(None));
        assert_eq!(
            b.classify(&Vector::new(0.41, 1.21), r),
            Ok(Some(Gone::OverTheTop))
        );
        assert_eq!(
            b.classify(&Vector::new(-0.01, 1.195), r),
            Ok(Some(Gone::OverTheTop))
        );
        assert_eq!(b.classify(&Vector::new(0.41, 0.8), r), Err(3));
        assert_eq!(b.classify(&Vector::new(-0.01, 0.8), r), Err(0));
    }

    #[test]
    fn a_box_is_open_above_only_under_gravity() {
        let lo = Vector::new(-0.05, 0.0);
        let hi = Vector::new(0.05, 0.1);
        let b = OpenBoundaries::Box {
            lo,
            hi,
            open_above: true,
        };
        let r = 0.003;
        assert_eq!(b.classify(&Vector::new(0.0, 5.0), r), Ok(None));
        assert_eq!(b.classify(&Vector::new(0.1, -0.05), r), Ok(None));
        assert_eq!(
            b.classify(&Vector::new(0.0, -0.2), r),
            Ok(Some(Gone::OutOfTheScene))
        );
        assert_eq!(
            b.classify(&Vector::new(0.2, 0.05), r),
            Ok(Some(Gone::OutOfTheScene))
        );
        let closed = OpenBoundaries::Box {
            lo,
            hi,
            open_above: false,
        };
        assert_eq!(
            closed.classify(&Vector::new(0.0, 5.0), r),
            Ok(Some(Gone::OutOfTheScene))
        );
    }
}
