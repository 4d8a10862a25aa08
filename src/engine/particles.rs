//! Particle storage: a struct of arrays, one slot per live particle.
//!
//! Each particle has a stable `id` (its index in the scenario's initial list, or the id it was
//! given when inserted) that survives compaction when particles leave the domain; contact
//! history is keyed by ids, never by slots. In a step the integrator reads and writes `pos`,
//! `vel`, `rot`, `omega`; the contact loops write `force` and `torque`.

use crate::math::{
    ang_zero, orientation_identity, AngVector, Orientation, Real, Tangent, Vector, PI, TANGENT_ZERO,
};
use crate::parallel::{SharedMut, Team};

/// Most walls one particle can touch at once (a corner touches two).
pub const MAX_WALL_CONTACTS: usize = 4;

/// Tangential spring of one particle-wall contact (paper eq. 17, accumulated).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct WallSpring {
    /// The contact's key ([`crate::walls::contact_key`]: the wall index, with a mesh's triangle),
    /// or `u32::MAX` for an empty entry.
    pub wall: u32,
    /// Spring (m), along the contact tangent (see [`crate::math::Tangent`]).
    pub spring: Tangent,
}

impl WallSpring {
    /// An empty entry.
    pub const NONE: WallSpring = WallSpring {
        wall: u32::MAX,
        spring: TANGENT_ZERO,
    };
}

/// How a 2-D disk gets its mass and moment of inertia (the paper leaves this open).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum MassModel {
    /// Sphere of the disk's radius: m = 4/3 pi r^3 rho, I = 2/5 m r^2. LAMMPS's choice for
    /// 2-D granular runs; the paper's dt = t_c/27 only fits this reading (notes/physics.md).
    Sphere,
    /// Cylinder of the given thickness (m) along z: m = pi r^2 t rho, I = 1/2 m r^2.
    Disk {
        /// Thickness of the disk (m).
        thickness_m: Real,
    },
}

impl MassModel {
    /// Mass (kg) of a particle of radius `r` (m) and density `rho` (kg/m^3).
    pub fn mass(&self, r: Real, rho: Real) -> Real {
        match *self {
            MassModel::Sphere => 4.0 / 3.0 * PI * r.powi(3) * rho,
            MassModel::Disk { thickness_m } => PI * r * r * thickness_m * rho,
        }
    }

    /// Moment of inertia (kg m^2) about the disk axis for mass `m` (kg) and radius `r` (m).
    pub fn inertia(&self, m: Real, r: Real) -> Real {
        match *self {
            MassModel::Sphere => 0.4 * m * r * r,
            MassModel::Disk { .. } => 0.5 * m * r * r,
        }
    }

    /// Volume (m^3) the mass model assigns to a particle of radius `r` (m).
    pub fn volume(&self, r: Real) -> Real {
        self.mass(r, 1.0)
    }
}

/// Initial state of one particle, as a scenario lists it or a generator makes it.
#[derive(Clone, Debug)]
pub struct ParticleInit {
    /// Radius (m).
    pub radius: Real,
    /// Centre position (m).
    pub pos: Vector,
    /// Velocity (m/s).
    pub vel: Vector,
    /// Angular velocity (rad/s).
    pub omega: AngVector,
    /// Size class index (used for colouring and statistics).
    pub class: u16,
}

/// All live particles, struct of arrays. Slot `i` of every array is the same particle.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct Particles {
    /// Stable id of the particle in each slot.
    pub id: Vec<u32>,
    /// Size class index.
    pub class: Vec<u16>,
    /// Stratum (colour layer) assigned when the discharge starts: 0 none, 1 or 2 alternating.
    pub stratum: Vec<u8>,
    /// Radius (m).
    pub radius: Vec<Real>,
    /// Mass (kg).
    pub mass: Vec<Real>,
    /// 1 / mass (1/kg).
    pub inv_mass: Vec<Real>,
    /// 1 / moment of inertia (1/(kg m^2)).
    pub inv_inertia: Vec<Real>,
    /// Centre position (m).
    pub pos: Vec<Vector>,
    /// Velocity (m/s).
    pub vel: Vec<Vector>,
    /// Orientation, integrated from omega: the paper's rotation theta (rad) in 2-D, a unit
    /// quaternion (body to world) in 3-D.
    pub rot: Vec<Orientation>,
    /// Angular velocity (rad/s).
    pub omega: Vec<AngVector>,
    /// Total force of the current step (N).
    pub force: Vec<Vector>,
    /// Total torque of the current step (N m).
    pub torque: Vec<AngVector>,
    /// Previous-step position (m), used by the two-step schemes (paper eq. 25-26).
    pub prev_pos: Vec<Vector>,
    /// Previous-step velocity (m/s), two-step schemes only.
    pub prev_vel: Vec<Vector>,
    /// Previous-step orientation, two-step schemes only.
    pub prev_rot: Vec<Orientation>,
    /// Previous-step angular velocity (rad/s), two-step schemes only.
    pub prev_omega: Vec<AngVector>,
    /// Position at the last neighbour-list build (m), for the Verlet-skin test.
    pub pos_at_build: Vec<Vector>,
    /// Tangential springs of the particle's wall contacts, keyed by wall index.
    pub wall_springs: Vec<[WallSpring; MAX_WALL_CONTACTS]>,
    /// Rolling springs of the particle's wall contacts (N m), entry k that of the contact of
    /// `wall_springs[k]`, while the particle-wall law has rolling resistance
    /// ([`Particles::set_wall_rolling`]); else empty (and left out of saved states).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub wall_rolls: Vec<[AngVector; MAX_WALL_CONTACTS]>,
    /// Set when the particle has left the domain and is removed at the next compaction.
    pub remove: Vec<bool>,
    /// Next id handed to an inserted particle.
    pub next_id: u32,
}

impl Particles {
    /// Number of live particles.
    pub fn len(&self) -> usize {
        self.id.len()
    }

    /// True when there is no particle.
    pub fn is_empty(&self) -> bool {
        self.id.is_empty()
    }

    /// Appends a particle with a fresh id and returns that id.
    pub fn push(&mut self, p: &ParticleInit, rho: Real, model: MassModel) -> u32 {
        let id = self.next_id;
        self.next_id += 1;
        let m = model.mass(p.radius, rho);
        let inertia = model.inertia(m, p.radius);
        self.id.push(id);
        self.class.push(p.class);
        self.stratum.push(0);
        self.radius.push(p.radius);
        self.mass.push(m);
        self.inv_mass.push(1.0 / m);
        self.inv_inertia.push(1.0 / inertia);
        self.pos.push(p.pos);
        self.vel.push(p.vel);
        self.rot.push(orientation_identity());
        self.omega.push(p.omega);
        self.force.push(Vector::zeros());
        self.torque.push(ang_zero());
        self.prev_pos.push(p.pos);
        self.prev_vel.push(p.vel);
        self.prev_rot.push(orientation_identity());
        self.prev_omega.push(p.omega);
        self.pos_at_build.push(p.pos);
        self.remove.push(false);
        self.wall_springs
            .push([WallSpring::NONE; MAX_WALL_CONTACTS]);
        if !self.wall_rolls.is_empty() {
            self.wall_rolls.push([ang_zero(); MAX_WALL_CONTACTS]);
        }
        id
    }

    /// Keeps the wall contacts' rolling springs (the particle-wall law has rolling
    /// resistance), or none: turned on, every wall contact starts from zero torque.
    pub fn set_wall_rolling(&mut self, on: bool) {
        let n = if on { self.len() } else { 0 };
        if self.wall_rolls.len() != n {
            self.wall_rolls.clear();
            self.wall_rolls.resize(n, [ang_zero(); MAX_WALL_CONTACTS]);
        }
    }

    /// Removes every particle flagged in `remove`, keeping the order of the others.
    /// Returns how many were removed. Called only at neighbour-list rebuilds.
    pub fn compact(&mut self) -> usize {
        let n = self.len();
        let mut w = 0;
        for r in 0..n {
            if self.remove[r] {
                continue;
            }
            if w != r {
                self.id[w] = self.id[r];
                self.class[w] = self.class[r];
                self.stratum[w] = self.stratum[r];
                self.radius[w] = self.radius[r];
                self.mass[w] = self.mass[r];
                self.inv_mass[w] = self.inv_mass[r];
                self.inv_inertia[w] = self.inv_inertia[r];
                self.pos[w] = self.pos[r];
                self.vel[w] = self.vel[r];
                self.rot[w] = self.rot[r];
                self.omega[w] = self.omega[r];
                self.force[w] = self.force[r];
                self.torque[w] = self.torque[r];
                self.prev_pos[w] = self.prev_pos[r];
                self.prev_vel[w] = self.prev_vel[r];
                self.prev_rot[w] = self.prev_rot[r];
                self.prev_omega[w] = self.prev_omega[r];
                self.pos_at_build[w] = self.pos_at_build[r];
                self.remove[w] = false;
                self.wall_springs[w] = self.wall_springs[r];
                if !self.wall_rolls.is_empty() {
                    self.wall_rolls[w] = self.wall_rolls[r];
                }
            }
            w += 1;
        }
        let removed = n - w;
        self.id.truncate(w);
        self.class.truncate(w);
        self.stratum.truncate(w);
        self.radius.truncate(w);
        self.mass.truncate(w);
        self.inv_mass.truncate(w);
        self.inv_inertia.truncate(w);
        self.pos.truncate(w);
        self.vel.truncate(w);
        self.rot.truncate(w);
        self.omega.truncate(w);
        self.force.truncate(w);
        self.torque.truncate(w);
        self.prev_pos.truncate(w);
        self.prev_vel.truncate(w);
        self.prev_rot.truncate(w);
        self.prev_omega.truncate(w);
        self.pos_at_build.truncate(w);
        self.remove.truncate(w);
        self.wall_springs.truncate(w);
        if !self.wall_rolls.is_empty() {
            self.wall_rolls.truncate(w);
        }
        removed
    }

    /// Reorders the particles: slot k takes the particle now in slot `order[k]` (`order` is a
    /// permutation of the slots). Every per-particle field moves, the wall springs with it;
    /// `spare` lends its buffers (kept between calls, so a warm reorder allocates nothing).
    pub fn permute(&mut self, order: &[u32], spare: &mut Particles) {
        self.permute_on(order, spare, &Team::new(1));
    }

    /// [`Particles::permute`] on a team: one parallel loop moves every field, chunk by chunk
    /// (the neighbour-list build's spatial sort, a cost that grows with the particles).
    pub fn permute_on(&mut self, order: &[u32], spare: &mut Particles, team: &Team) {
        let n = self.len();
        assert_eq!(order.len(), n, "a permutation of every slot");
        assert!(
            order.iter().all(|&i| (i as usize) < n),
            "slots below the count"
        );
        if n == 0 {
            return;
        }
        // The spare buffers hold the previous order's fields (same length) after the first
        // call: they are resized only when the count changed.
        fn fit<T: Copy>(spare: &mut Vec<T>, v: &[T]) {
            if spare.len() != v.len() {
                spare.clear();
                spare.resize(v.len(), v[0]);
            }
        }
        // Every per-particle field, once. The pattern below names all of them, so a field
        // added to `Particles` does not compile here until it is listed.
        // (`wall_rolls`, which may be empty, moves after them.)
        macro_rules! check_all {
            ($($f:ident),*) => {
                let Particles { $($f: _,)* wall_rolls: _, next_id: _ } = self;
            };
        }
        macro_rules! fields {
            ($m:ident) => {
                $m!(
                    id,
                    class,
                    stratum,
                    radius,
                    mass,
                    inv_mass,
                    inv_inertia,
                    pos,
                    vel,
                    rot,
                    omega,
                    force,
                    torque,
                    prev_pos,
                    prev_vel,
                    prev_rot,
                    prev_omega,
                    pos_at_build,
                    remove,
                    wall_springs
                )
            };
        }
        fields!(check_all);
        macro_rules! fit_all {
            ($($f:ident),*) => { $(fit(&mut spare.$f, &self.$f);)* };
        }
        fields!(fit_all);
        macro_rules! moved {
            ($($f:ident),*) => {{
                let this = &*self;
                $(let $f = SharedMut::new(&mut spare.$f);)*
                team.for_each_chunk(n, |_, r| {
                    $(
                        // SAFETY: chunk ranges are disjoint; every buffer has n entries.
                        let dst = unsafe { $f.range(r.clone()) };
                        for (d, &i) in dst.iter_mut().zip(&order[r.clone()]) {
                            *d = this.$f[i as usize];
                        }
                    )*
                });
            }};
        }
        fields!(moved);
        macro_rules! swap_all {
            ($($f:ident),*) => { $(std::mem::swap(&mut self.$f, &mut spare.$f);)* };
        }
        fields!(swap_all);
        if !self.wall_rolls.is_empty() {
            fit(&mut spare.wall_rolls, &self.wall_rolls);
            let (this, dst) = (&*self, SharedMut::new(&mut spare.wall_rolls));
            team.for_each_chunk(n, |_, r| {
                // SAFETY: chunk ranges are disjoint; the buffer has n entries.
                let dst = unsafe { dst.range(r.clone()) };
                for (d, &i) in dst.iter_mut().zip(&order[r]) {
                    *d = this.wall_rolls[i as usize];
                }
            });
            std::mem::swap(&mut self.wall_rolls, &mut spare.wall_rolls);
        }
    }

    /// Translational plus rotational kinetic energy (J).
    pub fn kinetic_energy(&self) -> Real {
        let mut e = 0.0;
        for i in 0..self.len() {
            e += 0.5 * self.mass[i] * self.vel[i].norm_squared();
            e += 0.5 * crate::math::ang_norm_squared(self.omega[i]) / self.inv_inertia[i];
        }
        e
    }

    /// Total linear momentum (kg m/s).
    pub fn momentum(&self) -> Vector {
        let mut p = Vector::zeros();
        for i in 0..self.len() {
            p += self.vel[i] * self.mass[i];
        }
        p
    }

    /// Largest radius (m), 0 when empty.
    pub fn max_radius(&self) -> Real {
        self.radius.iter().cloned().fold(0.0, Real::max)
    }
}
