//! Initial fills: particles placed on a hexagonal lattice inside a region, sizes shuffled with
//! a seeded generator, never overlapping. The fill then settles under gravity with the outlet
//! closed (see [`crate::scene`]); this mirrors the LAMMPS peer's preparation.

use crate::config::silo::Silo;
use crate::config::SizeClass;
use crate::engine::particles::ParticleInit;
use crate::math::rng::Rng;
use crate::math::{ang_zero, Real, Vector};

/// Places all particles of `classes` on a lattice in the silo, bottom-up, with lattice spacing
/// 1.04 x the largest diameter, a site wherever such a bean fits ([`Silo::contains`], with a
/// clearance of 2 % of that diameter): hexagonal in 2-D, hexagonal close-packed (layers of
/// triangular lattices, [`sites`]) in 3-D; the classes are interleaved at random. Returns an
/// error message when they do not fit below the top of the silo.
pub fn lattice_fill(
    silo: &Silo,
    classes: &[SizeClass],
    seed: u64,
) -> Result<Vec<ParticleInit>, String> {
    let total: usize = classes.iter().map(|c| c.count).sum();
    let dmax = classes.iter().map(|c| c.diameter).fold(0.0, Real::max);
    let a = 1.04 * dmax;
    let sites = sites(silo, total, a, 0.5 * dmax, 0.02 * dmax).map_err(|held| {
        format!(
            "{} particles do not fit in the silo: the lattice (spacing {:.4} m) holds {} below the top at {} m",
            total, a, held, silo.height
        )
    })?;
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

/// The first `total` sites, bottom-up, of the hexagonal lattice of spacing `a` (m) in the 2-D
/// silo where a bean of radius `rmax` fits with `clear` (m) to spare; or how many fit below
/// the top.
#[cfg(not(dim3))]
fn sites(
    silo: &Silo,
    total: usize,
    a: Real,
    rmax: Real,
    clear: Real,
) -> Result<Vec<Vector>, usize> {
    let mut sites = Vec::with_capacity(total);
    let mut row = 0usize;
    while sites.len() < total {
        let y = rmax + clear + row as Real * a * (3.0f64).sqrt() / 2.0;
        if y > silo.height - rmax {
            return Err(sites.len());
        }
        let mut x = rmax + clear + if row % 2 == 1 { 0.5 * a } else { 0.0 };
        while x <= silo.width - rmax && sites.len() < total {
            let p = crate::math::in_plane(x, y);
            if silo.contains(&p, rmax, clear) {
                sites.push(p);
            }
            x += a;
        }
        row += 1;
    }
    Ok(sites)
}

/// The first `total` sites, bottom-up, of the hexagonal close-packed lattice of spacing `a`
/// (m) in the 3-D silo where a bean of radius `rmax` fits with `clear` (m) to spare; or how
/// many fit below the top. Each layer is a triangular lattice (rows a sqrt(3)/2 apart, every
/// other one shifted by a/2); the layers are a sqrt(2/3) apart, every other one shifted by
/// (a/2, a/(2 sqrt 3)) over the hollows of the one below (ABAB stacking), so every site has
/// its nearest neighbours a away. Within a layer the sites are taken from the axis outwards,
/// so a layer left part-filled at the top is a disc about the axis.
#[cfg(dim3)]
fn sites(
    silo: &Silo,
    total: usize,
    a: Real,
    rmax: Real,
    clear: Real,
) -> Result<Vec<Vector>, usize> {
    let (dz, dy) = (a * (2.0f64 / 3.0).sqrt(), a * 3f64.sqrt() / 2.0);
    let n = (silo.radius() / dy).ceil() as i64 + 1;
    let mut sites = Vec::with_capacity(total);
    for layer in 0usize.. {
        let z = rmax + clear + layer as Real * dz;
        if z > silo.height - rmax {
            return Err(sites.len());
        }
        let (ox, oy) = if layer % 2 == 1 {
            (0.5 * a, a / (2.0 * 3f64.sqrt()))
        } else {
            (0.0, 0.0)
        };
        let mut here: Vec<Vector> = Vec::new();
        for j in -n..=n {
            let y = oy + j as Real * dy;
            let shift = if j.rem_euclid(2) == 1 { 0.5 * a } else { 0.0 };
            for i in -n - 1..=n + 1 {
                let p = Vector::new(ox + shift + i as Real * a, y, z);
                if silo.contains(&p, rmax, clear) {
                    here.push(p);
                }
            }
        }
        here.sort_by(|p, q| p.xy().norm_squared().total_cmp(&q.xy().norm_squared()));
        here.truncate(total - sites.len());
        sites.extend(here);
        if sites.len() == total {
            break;
        }
    }
    Ok(sites)
}
