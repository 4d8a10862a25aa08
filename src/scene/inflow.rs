//! Inflow: particles entering the silo from the top, for filling at a volume rate (Fig. 3-5)
//! and for the constant mass-flow discharge, where discharged particles re-enter (Fig. 10-11b).
//!
//! A volume rate Q (ml/s) becomes particles per second through the mass model's particle
//! volume: with sphere masses a 6 mm bean is 0.113 ml and a 7.5 mm bean 0.221 ml, so the paper's
//! 32 ml/s is about 188 beans/s and 172 ml/s about 1,010 beans/s for its 3,500/4,000 mix. The
//! inflow owes volume at rate Q and inserts the next bean of a shuffled sequence of the size
//! classes as soon as the owed volume covers it, at a random spot of the inlet band that
//! overlaps no particle (otherwise it retries next step, keeping the debt).

use crate::config::SizeClass;
use crate::engine::particles::{MassModel, ParticleInit, Particles};
use crate::engine::World;
use crate::math::rng::Rng;
use crate::math::{ang_zero, in_plane, Real, Vector, UP};
use crate::scene::process::{Process, RunLog};
use crate::walls::Walls;

/// Attempts at a free spot per particle and step.
const ATTEMPTS: usize = 30;

/// A rectangle where particles are inserted (m): x across and y up in 2-D; in 3-D it lies in
/// the vertical x-z plane through the origin ([`in_plane`]), y its height, unless its
/// [`Cross`] section gives it a depth.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Band {
    /// Left edge (m).
    pub x0: Real,
    /// Right edge (m).
    pub x1: Real,
    /// Bottom (m).
    pub y0: Real,
    /// Top (m).
    pub y1: Real,
    /// Its horizontal section.
    pub cross: Cross,
}

/// The horizontal section of a [`Band`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Cross {
    /// The segment x0..x1 (in 3-D in the x-z plane through the origin, y = 0).
    Plane,
    /// 3-D: the disc about the z axis whose diameter is x0..x1 (a round inlet).
    #[cfg(dim3)]
    Round,
    /// 3-D: the rectangle x0..x1 by |y| <= `half_depth` (m) (a rectangular inlet).
    #[cfg(dim3)]
    Rect {
        /// Half its extent along y (m).
        half_depth: Real,
    },
}

/// A free position for a particle of radius `r` in `band`, if one is found in `ATTEMPTS` tries.
/// A position is free when it overlaps no particle (centres at least r_i + r apart) and no
/// active wall (its centre at least r from it).
pub fn find_free_spot(
    p: &Particles,
    walls: &Walls,
    r: Real,
    band: &Band,
    rng: &mut Rng,
) -> Option<Vector> {
    let rmax = p.max_radius().max(r);
    for _ in 0..ATTEMPTS {
        let x = band.x0 + r + (band.x1 - band.x0 - 2.0 * r) * rng.uniform();
        let y = band.y0 + r + (band.y1 - band.y0 - 2.0 * r).max(0.0) * rng.uniform();
        let c = match band.cross {
            Cross::Plane => in_plane(x, y),
            // A point of the square about the axis, kept inside the disc (r from its rim).
            #[cfg(dim3)]
            Cross::Round => {
                let h = 0.5 * (band.x1 - band.x0) - r;
                let d = h * (2.0 * rng.uniform() - 1.0);
                let x = x - 0.5 * (band.x0 + band.x1);
                if x.hypot(d) > h {
                    continue;
                }
                Vector::new(x + 0.5 * (band.x0 + band.x1), d, y)
            }
            #[cfg(dim3)]
            Cross::Rect { half_depth } => {
                Vector::new(x, (half_depth - r) * (2.0 * rng.uniform() - 1.0), y)
            }
        };
        let free = p.pos.iter().zip(&p.radius).all(|(q, &rq)| {
            let dy = q[UP] - y;
            dy.abs() >= r + rmax || (q - c).norm_squared() >= (r + rq) * (r + rq)
        });
        if free
            && walls
                .list
                .iter()
                .all(|w| !w.active || w.closest(&c).dist >= r)
        {
            return Some(c);
        }
    }
    None
}

/// Filling at a volume rate.
pub struct Inflow {
    /// Volume rate (m^3/s).
    pub rate_m3_s: Real,
    /// Size classes (diameter, count).
    pub classes: Vec<SizeClass>,
    /// Where particles enter.
    pub band: Band,
    /// Velocity given to entering particles (m/s).
    pub inlet_velocity: Vector,
    /// Density (kg/m^3) and mass model of new particles.
    pub density: Real,
    /// Mass model of new particles.
    pub mass_model: MassModel,
    /// Colour strata by insertion time, alternating every this many seconds (none if None).
    pub stratum_period_s: Option<Real>,
    sequence: Vec<u16>,
    next: usize,
    owed: Real,
    rng: Rng,
    warned: bool,
}

impl Inflow {
    /// An inflow of `classes` at `rate_m3_s`, interleaved at random with `seed`.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        rate_m3_s: Real,
        classes: Vec<SizeClass>,
        band: Band,
        inlet_velocity: Vector,
        density: Real,
        mass_model: MassModel,
        stratum_period_s: Option<Real>,
        seed: u64,
    ) -> Self {
        let mut sequence = Vec::new();
        for (k, c) in classes.iter().enumerate() {
            sequence.extend(std::iter::repeat_n(k as u16, c.count));
        }
        let mut rng = Rng::new(seed);
        rng.shuffle(&mut sequence);
        Inflow {
            rate_m3_s,
            classes,
            band,
            inlet_velocity,
            density,
            mass_model,
            stratum_period_s,
            sequence,
            next: 0,
            owed: 0.0,
            rng,
            warned: false,
        }
    }

    /// Particles still to enter.
    pub fn remaining(&self) -> usize {
        self.sequence.len() - self.next
    }

    /// Particles per second this rate gives for the mix (number-weighted mean volume).
    pub fn particles_per_s(&self) -> Real {
        let n: usize = self.classes.iter().map(|c| c.count).sum();
        let v: Real = self
            .classes
            .iter()
            .map(|c| c.count as Real * self.mass_model.volume(0.5 * c.diameter))
            .sum();
        self.rate_m3_s * n as Real / v
    }
}

impl Process for Inflow {
    fn quiet_below(&self, _w: &World) -> Option<Real> {
        (self.next >= self.sequence.len()).then_some(Real::NEG_INFINITY)
    }
    fn before_step(&mut self, w: &mut World, log: &mut RunLog) {
        if self.next >= self.sequence.len() || w.time < 0.0 {
            return;
        }
        self.owed += self.rate_m3_s * w.dt;
        let mut added = false;
        while self.next < self.sequence.len() {
            let class = self.sequence[self.next];
            let r = 0.5 * self.classes[class as usize].diameter;
            let vol = self.mass_model.volume(r);
            if self.owed < vol {
                break;
            }
            let Some(pos) = find_free_spot(&w.particles, &w.walls, r, &self.band, &mut self.rng)
            else {
                log.insert_retries += 1;
                break;
            };
            let slot = w.particles.len();
            w.particles.push(
                &ParticleInit {
                    radius: r,
                    pos,
                    vel: self.inlet_velocity,
                    omega: ang_zero(),
                    class,
                },
                self.density,
                self.mass_model,
            );
            if let Some(p) = self.stratum_period_s {
                w.particles.stratum[slot] = 1 + ((w.time / p).floor() as i64 % 2) as u8;
            }
            self.owed -= vol;
            self.next += 1;
            log.inserted += 1;
            log.inserted_volume += vol;
            added = true;
        }
        if added {
            w.mark_changed();
        }
        // The band cannot take the rate when the debt keeps growing: say so once.
        let vmean = self
            .mass_model
            .volume(0.5 * self.classes.iter().map(|c| c.diameter).fold(0.0, Real::max));
        if !self.warned && self.owed > 20.0 * vmean {
            self.warned = true;
            log.warn(
                w.time,
                format!(
                    "inflow falls behind the requested {:.1} ml/s (no free spot in the inlet band): widen particles.fill.inlet_width_m or raise inlet_speed_m_s",
                    self.rate_m3_s * 1e6
                ),
            );
            eprintln!(
                "warning: t = {:.3} s: the inflow falls behind the requested {:.1} ml/s: widen particles.fill.inlet_width_m or raise inlet_speed_m_s",
                w.time,
                self.rate_m3_s * 1e6
            );
        }
        if self.next == self.sequence.len() && added {
            log.events.push((
                w.time,
                format!("filling complete: {} particles in", log.inserted),
            ));
        }
    }
    fn save(&self) -> serde_json::Value {
        serde_json::json!({ "next": self.next, "owed": self.owed, "rng": self.rng, "warned": self.warned })
    }
    fn load(&mut self, v: &serde_json::Value) -> Result<(), String> {
        self.next = v["next"].as_u64().ok_or("inflow state")? as usize;
        self.owed = v["owed"].as_f64().ok_or("inflow state")?;
        self.rng = serde_json::from_value(v["rng"].clone()).map_err(|e| e.to_string())?;
        self.warned = v["warned"].as_bool().unwrap_or(false);
        Ok(())
    }
}
