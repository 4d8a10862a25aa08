//! Dimension-generic math, in the manner of rapier/parry's `math` module.
//!
//! All physics code is written against these names only: [`Vector`] is `Vector2<f64>` in the
//! 2-D engine and `Vector3<f64>` in the 3-D one (`cfg(dim3)`), [`AngVector`] a scalar about z
//! in 2-D and a 3-vector in 3-D, [`Tangent`] the tangential spring (a signed length along the
//! contact tangent in 2-D, a vector in 3-D), [`Rotation`] an orientation (a unit complex number
//! in 2-D, a unit quaternion in 3-D, turned by [`rotate_by`]). [`UP`] is the up axis,
//! [`project`] gives a point in 3-D coordinates for the snapshots. The `L`-prefixed types and `l_` functions are the same
//! quantities over [`lanes::Lane`]s, several contacts at once, which the contact law is written
//! in once for the scalar and every SIMD path ([`avx2`], [`avx512`]).

/// Floating-point type of the engine. Everything physical is stored in SI units in this type.
pub type Real = f64;

#[cfg(target_arch = "x86_64")]
pub(crate) mod avx2;
#[cfg(target_arch = "x86_64")]
pub(crate) mod avx512;
#[cfg(not(dim3))]
mod dim2;
#[cfg(dim3)]
mod dim3;
pub mod lanes;
pub mod rng;

#[cfg(not(dim3))]
pub use dim2::*;
#[cfg(dim3)]
pub use dim3::*;

/// The vector `x` times the unit vector up ([`UP`]), its other components +0.
pub fn along_up(x: Real) -> Vector {
    let mut v = Vector::zeros();
    v[UP] = x;
    v
}

/// A point or a velocity for a message: its components (two in 2-D, three in 3-D) with
/// `digits` decimals, in parentheses.
pub fn show(v: &Vector, digits: usize) -> String {
    let parts: Vec<String> = v.iter().map(|c| format!("{c:.digits$}")).collect();
    format!("({})", parts.join(", "))
}

/// pi, for the formulas of contact time and particle volume.
pub const PI: Real = std::f64::consts::PI;

#[cfg(test)]
mod tests {
    use super::*;

    /// A constant spin held for n steps turns the orientation by the angle |w| n dt about w,
    /// and a long run keeps a unit rotation.
    #[test]
    fn rotations_follow_a_constant_spin() {
        let (dt, n) = (1e-4, 100_000);
        #[cfg(not(dim3))]
        let w: AngVector = 3.0;
        #[cfg(dim3)]
        let w = AngVector::new(1.0, -2.0, 2.0);
        let mut q = Rotation::identity();
        for _ in 0..n {
            q = rotate_by(&q, w, dt);
        }
        let turn = ang_norm_squared(w).sqrt() * dt * n as Real; // 30 rad
        #[cfg(not(dim3))]
        let expect = Rotation::new(turn);
        #[cfg(dim3)]
        let expect = Rotation::from_axis_angle(&nalgebra::Unit::new_normalize(w), turn);
        assert!(
            q.angle_to(&expect) < 1e-9,
            "off by {} rad",
            q.angle_to(&expect)
        );
        #[cfg(dim3)]
        assert!((q.norm() - 1.0).abs() < 1e-14);
    }

    /// The run's orientation update, in chunks, gives each bean the single-bean turn bit for
    /// bit: spins of a step's turn (series), a few fast enough for the exact turn at several
    /// places in a chunk and in the remainder after the last chunk, and runs with none.
    #[test]
    fn orientations_of_a_run_are_the_single_turns() {
        let mut rng = rng::Rng::new(11);
        let dt = 5e-6;
        for (n, fast) in [
            (0, 11),
            (1, 11),
            (7, 11),
            (9, 11),
            (16, 11),
            (37, 11),
            (24, 0),
        ] {
            let mut u = || 2.0 * rng.uniform() - 1.0;
            let omega: Vec<AngVector> = (0..n)
                .map(|k| {
                    // Every eleventh bean (from the fifth; none where `fast` is 0) spins at 2e4
                    // rad/s: theta^2 = 1e-2, far above the series' 1e-4.
                    #[cfg(not(dim3))]
                    let w: AngVector = u();
                    #[cfg(dim3)]
                    let w = AngVector::new(u(), u(), u());
                    if fast > 0 && k % fast == 5 {
                        w * (2e4 / ang_norm_squared(w).sqrt())
                    } else {
                        w * 300.0
                    }
                })
                .collect();
            let start: Vec<Orientation> = (0..n)
                .map(|k| orientation_turned(orientation_identity(), omega[(k + 1) % n], 0.37))
                .collect();
            let exact = omega
                .iter()
                .filter(|w| ang_norm_squared(**w) * dt * dt >= 1e-4)
                .count();
            assert!(
                n < 8 || (exact > 0) == (fast > 0),
                "{exact} beans of {n} take the exact turn"
            );
            let mut run = start.clone();
            orientations_turned(&mut run, &omega, dt);
            for k in 0..n {
                let one = orientation_turned(start[k], omega[k], dt);
                assert!(
                    run[k] == one,
                    "bean {k} of {n}: {:?} against {:?}",
                    run[k],
                    one
                );
            }
        }
    }
}
