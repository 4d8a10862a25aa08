//! Wall pressure: each measured wall is split into equal segments (10 in the paper, Fig. 2) and
//! the particle-wall contact forces of every step are binned by where they touch (eq. 18:
//! force per unit wall length). A force per length (N/m) becomes a pressure (Pa) by dividing by
//! the thickness of the 2-D slice (`thickness_m`; default the fill's mean particle diameter,
//! the depth a layer of sphere-mass beans occupies). In 3-D a wall's segments are bands of it
//! (of its first edge for a rectangle, of height for a cylinder or a cone, of radius for a
//! disc) and a force becomes a pressure by dividing by the band's area; the thickness is not
//! used. The normal part is what pushes into the wall; the shear part is along it, from its end
//! `a` to `b` (upwards for the silo's walls, along the generator for a round one).
//!
//! [`WallPressure::accumulate`] runs after every step when pressure is recorded (and only
//! then), or [`WallPressure::accumulate_logged`] after steps made in one job, on each of their
//! steps; frame averages go to the recording, window averages to the summary.

use crate::engine::World;
use crate::math::{Real, Vector};
use crate::walls::forces::WallForce;
use serde::Serialize;

// WallPressure is saved with a run's state so a resumed run keeps its averages.

/// One segment's mean pressures over the summary window.
#[derive(Clone, Debug, Serialize)]
pub struct SegmentSummary {
    /// Wall name.
    pub wall: String,
    /// Segment index from the wall's end `a` (the lower end of the silo's walls).
    pub index: usize,
    /// Segment start point (m): (x, y) in 2-D, (x, y, z) in 3-D (a round wall's band at
    /// azimuth 0, a mesh's on its box's vertical centre line).
    pub a_m: Vec<Real>,
    /// Segment end point (m), as `a_m`.
    pub b_m: Vec<Real>,
    /// Mean normal pressure (Pa).
    pub mean_normal_pressure_pa: Real,
    /// Mean shear pressure (Pa).
    pub mean_shear_pressure_pa: Real,
}

/// Average pressures of one wall over a frame interval.
#[derive(Clone, Debug)]
pub struct WallPressureFrame {
    /// Wall name.
    pub wall: String,
    /// Normal pressure per segment (Pa).
    pub normal_pa: Vec<f32>,
    /// Shear pressure per segment (Pa).
    pub shear_pa: Vec<f32>,
}

/// Accumulates binned wall forces.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct WallPressure {
    /// Segments per wall.
    pub segments: usize,
    /// Slice thickness that turns N/m into Pa (m).
    pub thickness: Real,
    /// Indices of the measured walls.
    pub walls: Vec<usize>,
    /// Summary window (s).
    pub window: (Real, Real),
    frame_n: Vec<Real>,
    frame_s: Vec<Real>,
    frame_steps: u64,
    win_n: Vec<Real>,
    win_s: Vec<Real>,
    win_steps: u64,
    slot: Vec<usize>,
}

impl WallPressure {
    /// Measures the walls `walls` of `world`.
    pub fn new(
        world: &World,
        walls: Vec<usize>,
        segments: usize,
        thickness: Real,
        window: (Real, Real),
    ) -> Self {
        let m = walls.len() * segments;
        let mut slot = vec![usize::MAX; world.walls.len()];
        for (k, &w) in walls.iter().enumerate() {
            slot[w] = k;
        }
        WallPressure {
            segments,
            thickness,
            walls,
            window,
            frame_n: vec![0.0; m],
            frame_s: vec![0.0; m],
            frame_steps: 0,
            win_n: vec![0.0; m],
            win_s: vec![0.0; m],
            win_steps: 0,
            slot,
        }
    }

    /// Segment index of a contact at distance `s` (m) along a wall of length `len` (m).
    #[inline]
    pub fn segment_of(&self, s: Real, len: Real) -> usize {
        (((s / len) * self.segments as Real) as usize).min(self.segments - 1)
    }

    /// Bins the wall forces of the step just taken (needs `world.record_wall_forces`).
    pub fn accumulate(&mut self, world: &World) {
        let forces = world.wall_force_records().flat_map(WallForce::live);
        self.bin(world, world.time, forces);
    }

    /// Bins the wall forces of the steps the last [`World::run_deferring`] logged
    /// ([`World::record_wall_forces`]), step by step as [`WallPressure::accumulate`] after each
    /// of them: the same additions in the same order. `t0` (s) is the time before them.
    /// Returns the steps binned.
    pub fn accumulate_logged(&mut self, world: &World, t0: Real) -> usize {
        let mut t = t0;
        for s in 0..world.logged_steps() {
            // The world's own sum of its steps' times.
            t += world.dt;
            self.bin(world, t, world.logged_step(s));
        }
        world.logged_steps()
    }

    /// Bins the wall forces of one step ending at time `t` (s), in the order given.
    fn bin<'a>(&mut self, world: &World, t: Real, forces: impl Iterator<Item = &'a WallForce>) {
        let in_window = t >= self.window.0 && t <= self.window.1;
        for r in forces {
            let k = self.slot[r.wall as usize];
            if k == usize::MAX {
                continue;
            }
            let wall = &world.walls.list[r.wall as usize];
            let q = k * self.segments + self.segment_of(r.s, wall.extent());
            self.frame_n[q] += r.normal;
            self.frame_s[q] += r.shear;
            if in_window {
                self.win_n[q] += r.normal;
                self.win_s[q] += r.shear;
            }
        }
        self.frame_steps += 1;
        if in_window {
            self.win_steps += 1;
        }
    }

    /// The mean pressure (Pa) of segment `i` of measured wall `k` from the sum of its forces
    /// (N) over `steps` steps: per unit length over the slice thickness in 2-D, per unit area
    /// of the segment's band in 3-D ([`crate::walls::Wall::band_area`]; zero where the band
    /// holds none of the wall, an annulus's hole).
    fn to_pa(&self, world: &World, k: usize, i: usize, force_sum: Real, steps: u64) -> Real {
        if steps == 0 {
            return 0.0;
        }
        let wall = &world.walls.list[self.walls[k]];
        let len = wall.extent() / self.segments as Real;
        match wall.band_area(len * i as Real, len * (i + 1) as Real) {
            Some(area) if area > 0.0 => force_sum / steps as Real / area,
            Some(_) => 0.0,
            None => force_sum / steps as Real / len / self.thickness,
        }
    }

    /// Mean pressures since the last call, per wall; resets the frame accumulators.
    pub fn take_frame(&mut self, world: &World) -> Vec<WallPressureFrame> {
        let mut out = Vec::with_capacity(self.walls.len());
        for (k, &w) in self.walls.iter().enumerate() {
            let r = k * self.segments..(k + 1) * self.segments;
            out.push(WallPressureFrame {
                wall: world.walls.list[w].name.clone(),
                normal_pa: self.frame_n[r.clone()]
                    .iter()
                    .enumerate()
                    .map(|(i, &f)| self.to_pa(world, k, i, f, self.frame_steps) as f32)
                    .collect(),
                shear_pa: self.frame_s[r]
                    .iter()
                    .enumerate()
                    .map(|(i, &f)| self.to_pa(world, k, i, f, self.frame_steps) as f32)
                    .collect(),
            });
        }
        self.frame_n.iter_mut().for_each(|x| *x = 0.0);
        self.frame_s.iter_mut().for_each(|x| *x = 0.0);
        self.frame_steps = 0;
        out
    }

    /// Window means per segment.
    pub fn summary(&self, world: &World) -> Vec<SegmentSummary> {
        let mut out = Vec::new();
        for (k, &w) in self.walls.iter().enumerate() {
            let wall = &world.walls.list[w];
            let seg = wall.extent() / self.segments as Real;
            for i in 0..self.segments {
                let a: Vector = wall.point_at(seg * i as Real);
                let b: Vector = wall.point_at(seg * (i + 1) as Real);
                let q = k * self.segments + i;
                out.push(SegmentSummary {
                    wall: wall.name.clone(),
                    index: i,
                    a_m: a.iter().copied().collect(),
                    b_m: b.iter().copied().collect(),
                    mean_normal_pressure_pa: self.to_pa(world, k, i, self.win_n[q], self.win_steps),
                    mean_shear_pressure_pa: self.to_pa(world, k, i, self.win_s[q], self.win_steps),
                });
            }
        }
        out
    }

    /// Steps averaged in the summary window.
    pub fn window_steps(&self) -> u64 {
        self.win_steps
    }
}
