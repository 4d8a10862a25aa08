//! Initial fills: particles placed on a hexagonal lattice inside a region, sizes shuffled with
//! a seeded generator, never overlapping. The fill then settles under gravity with the outlet
//! closed (see [`crate::scene`]); this mirrors the LAMMPS peer's preparation.

use crate::config::silo::Silo;
use crate::config::SizeClass;
use crate::engine::particles::ParticleInit;
use crate::math::rng::Rng;
use crate::math::{ang_zero, in_plane, Real, Vector};

/// Places all particles of `classes` on a hexagonal lattice in the silo, bottom-up, with
/// lattice spacing 1.04 x the largest diameter; the classes are interleaved at random.
/// Returns an error message when they do not fit below the top of the silo.
pub fn lattice_fill(
    silo: &Silo,
    classes: &[SizeClass],
    seed: u64,
) -> Result<Vec<ParticleInit>, String> {
    let total: usize = classes.iter().map(|c| c.count).sum();
    let dmax = classes.iter().map(|c| c.diameter).fold(0.0, Real::max);
    let a = 1.04 * dmax;
    let clear = 0.02 * dmax;
    let rmax = 0.5 * dmax;
    let mut sites = Vec::with_capacity(total);
    let mut row = 0usize;
    while sites.len() < total {
        let y = rmax + clear + row as Real * a * (3.0f64).sqrt() / 2.0;
        if y > silo.height - rmax {
            return Err(format!(
                "{} particles do not fit in the silo: the lattice (spacing {:.4} m) holds {} below the top at {} m",
                total,
                a,
                sites.len(),
                silo.height
            ));
        }
        let mut x = rmax + clear + if row % 2 == 1 { 0.5 * a } else { 0.0 };
        while x <= silo.width - rmax && sites.len() < total {
            let p = in_plane(x, y);
            if silo.contains(&p, rmax, clear) {
                sites.push(p);
            }
            x += a;
        }
        row += 1;
    }
    let mut kinds: Vec<u16> = Vec::with_capacity(total);
    for (k, c) in classes.iter().enumerate() {
        kinds.extend(std::iter::repeat_n(k as u16, c.count));
    }
    let mut rng = Rng::new(seed);
    rng.shuffle(&mut kinds);
    Ok(sites
        .into_iter()
        .zip(kinds)
        .map(|(pos, k)| ParticleInit {
            radius: 0.5 * classes[k as usize].diameter,
            pos,
            vel: Vector::zeros(),
            omega: ang_zero(),
            class: k,
        })
        .collect())
}
