//! Building a scenario's scene: its walls (the silo's, then the extra ones), its starting beans
//! (the lattice fill, then the bodies) and the world that holds them.

use crate::config::silo::SIDE_WALLS;
use crate::config::{Fill, FillMethod, Scenario};
use crate::engine::particles::Particles;
use crate::engine::World;
use crate::math::along_up;
use crate::scene::fill::lattice_fill;
use crate::walls::Walls;

impl Scenario {
    /// All walls of the scene: the silo's (gate last among them) but those a mesh replaces,
    /// and then the extra ones. The side walls slide upwards at [`Scenario::wall_slide`] (a surface velocity: they stay put).
    pub fn all_walls(&self) -> Walls {
        let mut w = Walls::default();
        if let Some(s) = &self.silo {
            for mut wall in s.walls() {
                if self.replaced_walls.iter().any(|(o, _)| *o == wall.name) {
                    continue;
                }
                if self.wall_slide != 0.0 && [SIDE_WALLS.0, SIDE_WALLS.1].contains(&&*wall.name) {
                    wall.vel = along_up(self.wall_slide);
                }
                w.push(wall);
            }
        }
        for wall in &self.walls {
            w.push(wall.clone());
        }
        w
    }

    /// The name of the wall that stands where the silo's wall `name` stood: the mesh that
    /// replaces it, or that wall itself.
    pub fn stand_in<'a>(&'a self, name: &'a str) -> &'a str {
        self.replaced_walls
            .iter()
            .find(|(o, _)| o == name)
            .map_or(name, |(_, m)| m.as_str())
    }

    /// Initial particles: the lattice fill (if any), then the explicit bodies.
    pub fn initial_particles(&self) -> Particles {
        let mut p = Particles::default();
        if let (
            Some(
                fill @ Fill {
                    method: FillMethod::Lattice { .. },
                    ..
                },
            ),
            Some(silo),
        ) = (&self.fill, &self.silo)
        {
            for init in lattice_fill(silo, &fill.classes, fill.seed).expect("validated") {
                p.push(&init, self.density, self.mass_model);
            }
        }
        let nclass = self.fill.as_ref().map_or(0, |f| f.classes.len()) as u16;
        for b in &self.bodies {
            let mut b = b.clone();
            b.class = nclass;
            p.push(&b, self.density, self.mass_model);
        }
        p
    }

    /// The world at the start of the run (before settling).
    pub fn build_world(&self) -> World {
        World::new(
            self.initial_particles(),
            self.all_walls(),
            self.pp,
            self.pw,
            self.gravity,
            self.dt,
            self.integrator,
            self.skin,
        )
    }
}
