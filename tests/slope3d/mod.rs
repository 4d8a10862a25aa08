//! The 3-D tests' slope: a sphere released on a plane inclined by theta about y (a rectangle in
//! tests/physics3d.rs, a mesh of small triangles in tests/mesh3d.rs), timed as it goes down,
//! against Newton's laws for a sphere on an incline.
#![allow(dead_code)]

use siloflow::engine::World;
use siloflow::math::{Real, Vector};

/// Gravity (m/s^2).
pub const G: Real = 9.81;

/// The slope's unit vectors: down it, and its normal (up, out of the plane).
pub fn axes(theta: Real) -> (Vector, Vector) {
    let (c, s) = (theta.cos(), theta.sin());
    (Vector::new(c, 0.0, -s), Vector::new(s, 0.0, c))
}

/// Bean 0 (radius `r`, m) on the slope of angle `theta`: after 4,000 steps of settling, over the
/// next 40,000, its displacement down the slope (m), its acceleration fitted over them
/// (m/s^2), and at the end its slip ratio |v + w x (-r n)| / |v| (the contact point's speed
/// over the centre's).
pub fn roll(w: &mut World, theta: Real, r: Real) -> (Real, Real, Real) {
    let (down, nrm) = axes(theta);
    for _ in 0..4000 {
        w.step();
    }
    let (s0, v0, t0) = (
        w.particles.pos[0].dot(&down),
        w.particles.vel[0].dot(&down),
        w.time,
    );
    for _ in 0..40000 {
        w.step();
    }
    let t = w.time - t0;
    let ds = w.particles.pos[0].dot(&down) - s0;
    let p = &w.particles;
    let slip = (p.vel[0] + p.omega[0].cross(&(-nrm * r))).norm() / p.vel[0].norm();
    (ds, 2.0 * (ds - v0 * t) / (t * t), slip)
}

/// Below tan(theta) = 7/2 mu a sphere rolls without slipping at 5/7 g sin(theta) (slip ratio
/// under 1 %); above it slides at g (sin(theta) - mu cos(theta)) (slip ratio over 10 %): the
/// acceleration `acc` (m/s^2) within 1 %.
pub fn assert_rolls_or_slides(theta: Real, mu: Real, acc: Real, slip: Real) {
    let rolls = theta.tan() < 3.5 * mu;
    let expect = if rolls {
        5.0 / 7.0 * G * theta.sin()
    } else {
        G * (theta.sin() - mu * theta.cos())
    };
    assert!(
        (acc - expect).abs() / expect < 0.01,
        "a = {acc}, expected {expect}"
    );
    if rolls {
        assert!(slip < 0.01, "slip ratio {slip}");
    } else {
        assert!(slip > 0.1, "it should slip, slip ratio {slip}");
    }
}
