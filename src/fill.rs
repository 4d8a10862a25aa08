//! Initial fills: particles placed on a hexagonal lattice inside a region, sizes shuffled with
//! a seeded generator, never overlapping. The fill then settles under gravity with the outlet
//! closed (see [`crate::driver`]); this mirrors the LAMMPS peer's preparation.

use crate::math::{Real, Vector};
use crate::particles::ParticleInit;
use crate::silo::Silo;

/// A small deterministic generator (SplitMix64), so fills do not depend on a crate's version.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Rng(u64);

impl Rng {
    /// Seeded generator.
    pub fn new(seed: u64) -> Self {
        Rng(seed ^ 0x9E37_79B9_7F4A_7C15)
    }

    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> Real {
        (self.next_u64() >> 11) as Real / (1u64 << 53) as Real
    }

    /// Fisher-Yates shuffle.
    pub fn shuffle<T>(&mut self, v: &mut [T]) {
        for i in (1..v.len()).rev() {
            let j = (self.next_u64() % (i as u64 + 1)) as usize;
            v.swap(i, j);
        }
    }
}

/// One size class of a fill: diameter (m) and count.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SizeClass {
    /// Diameter (m).
    pub diameter: Real,
    /// Number of particles.
    pub count: usize,
}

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
            let p = Vector::new(x, y);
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
            omega: 0.0,
            class: k,
        })
        .collect())
}
