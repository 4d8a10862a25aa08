//! The 3-D tests' pile: beans of the paper's two sizes on a jittered lattice inside a
//! cylinder, to be dropped and settled (tests/walls3d.rs on the round walls, tests/mesh3d.rs on
//! their facets).

use siloflow::engine::particles::ParticleInit;
use siloflow::math::{Real, Vector};

/// `n` beans, 6 and 7.5 mm alternately, at rest on a square lattice of 8.2 mm in layers from
/// z = 5 mm, each within 4.5 mm of the inside of a cylinder of radius `radius` (m) about the
/// z axis, jittered by up to 0.1 mm so that the pile does not stand as a lattice.
pub fn cylinder_pile(radius: Real, n: usize) -> Vec<ParticleInit> {
    let mut inits = Vec::new();
    let a = 0.0082;
    let mut k = 0u32;
    'fill: for layer in 0.. {
        for i in -4..=4 {
            for j in -4..=4 {
                let (x, y) = (i as Real * a, j as Real * a);
                if x.hypot(y) > radius - 0.0045 {
                    continue;
                }
                let jitter = ((k * 2654435761u32) % 1000) as Real * 1e-7;
                inits.push(ParticleInit {
                    radius: if k.is_multiple_of(2) { 0.003 } else { 0.00375 },
                    pos: Vector::new(x + jitter, y - jitter, 0.005 + layer as Real * a),
                    vel: Vector::zeros(),
                    omega: Vector::zeros(),
                    class: 0,
                });
                k += 1;
                if inits.len() == n {
                    break 'fill;
                }
            }
        }
    }
    inits
}
