//! Particle-wall contacts (paper eq. 11-17): the wall loop's view of the particles, and the
//! contacts of one particle with the walls it may touch.

use crate::contact::{force, ContactForce, ContactLaw, Kinematics, LawLanes, Rolling};
use crate::engine::particles::{WallSpring, MAX_WALL_CONTACTS};
use crate::engine::slots_in;
use crate::integrate::Integrator;
use crate::math::lanes::prefetch;
use crate::math::{
    ang_cross, ang_zero, l_ang_of_scalar, l_ang_scalar, l_tangent_of_scalar, l_tangent_scalar,
    tangent_torque, tangent_zero, AngVector, LVector, Real, Vector,
};
use crate::parallel::SharedMut;
use crate::walls::forces::{WallForce, WallLog};
use crate::walls::{contact_key, WallHit, WallPart, HITS_PER_WALL, KEY_WALL_BITS};
use std::ops::Range;
use std::sync::atomic::{AtomicU64, Ordering};

/// The wall contacts' view: for the particles near a wall in any range of slots, their contacts
/// with the walls (eq. 11-17) into `World::wall_f`, their wall springs and, when recorded,
/// the forces on the walls.
#[derive(Clone, Copy)]
pub(crate) struct WallView {
    /// Positions (m), velocities (m/s), angular velocities (rad/s), radii (m), masses (kg):
    /// read.
    pub(crate) x: SharedMut<Vector>,
    pub(crate) v: SharedMut<Vector>,
    pub(crate) om: SharedMut<AngVector>,
    pub(crate) radius: SharedMut<Real>,
    pub(crate) mass: SharedMut<Real>,
    pub(crate) ws: SharedMut<[WallSpring; MAX_WALL_CONTACTS]>,
    /// The wall contacts' rolling springs (N m), with rolling resistance; else empty.
    pub(crate) wr: SharedMut<[AngVector; MAX_WALL_CONTACTS]>,
    pub(crate) wf: SharedMut<[WallForce; MAX_WALL_CONTACTS]>,
    pub(crate) wall_f: SharedMut<Vector>,
    pub(crate) wall_t: SharedMut<AngVector>,
    pub(crate) walls: SharedMut<crate::walls::Wall>,
    pub(crate) wall_mask: SharedMut<u64>,
    pub(crate) wall_candidates: SharedMut<u32>,
    /// Particle ids, for the crossing report.
    pub(crate) id: SharedMut<u32>,
    /// Where a wall crossing is reported ([`World::crossing`]).
    pub(crate) crossing: SharedMut<AtomicU64>,
    pub(crate) law: ContactLaw,
    pub(crate) integ: Integrator,
    /// Time step (s).
    pub(crate) dt: Real,
    pub(crate) record: bool,
}

impl WallView {
    /// Appends the wall-force records of the candidates among the slots `r`, in slot order and
    /// without the empty ones, to `out` as one more step.
    ///
    /// # Safety
    /// No other thread may write the slots `r` of the records meanwhile.
    pub(crate) unsafe fn log(&self, r: Range<usize>, out: &mut WallLog) {
        for &i in slots_in(self.wall_candidates.all(), r) {
            let i = i as usize;
            out.forces
                .extend(WallForce::live(&self.wf.get(i..i + 1)[0]).copied());
        }
        out.ends.push(out.forces.len());
    }

    /// The wall contacts of the candidates among the slots `r`.
    ///
    /// # Safety
    /// No other thread may touch the slots `r` of the written arrays meanwhile, nor write the
    /// particles' positions, velocities, angular velocities, radii or masses.
    pub(crate) unsafe fn run(&self, r: Range<usize>) {
        if self.law.has_rolling() {
            self.run_rolling(r)
        } else {
            self.run_plain(r)
        }
    }

    /// [`WallView::run`] without rolling resistance (a function of its own, each of the two
    /// loops compiled as if the other did not exist).
    ///
    /// # Safety
    /// As [`WallView::run`].
    #[inline(never)]
    unsafe fn run_plain(&self, r: Range<usize>) {
        self.run_with::<false>(r)
    }

    /// [`WallView::run`] with rolling resistance.
    ///
    /// # Safety
    /// As [`WallView::run`].
    #[inline(never)]
    unsafe fn run_rolling(&self, r: Range<usize>) {
        self.run_with::<true>(r)
    }

    /// [`WallView::run`], with rolling resistance where `ROLL`.
    ///
    /// # Safety
    /// As [`WallView::run`].
    #[inline(always)]
    unsafe fn run_with<const ROLL: bool>(&self, r: Range<usize>) {
        let cand = slots_in(self.wall_candidates.all(), r);
        let (x, v, om) = (self.x.all(), self.v.all(), self.om.all());
        let (radius, mass, walls, mask) = (
            self.radius.all(),
            self.mass.all(),
            self.walls.all(),
            self.wall_mask.all(),
        );
        let lanes = LawLanes::new(&self.law, self.dt);
        for (c, &i) in cand.iter().enumerate() {
            // The candidates are a few scattered slots: each reads and writes a line of nine
            // particle arrays, fetched a few candidates ahead so that their misses overlap.
            if let Some(&a) = cand.get(c + PREFETCH_AHEAD) {
                let a = a as usize;
                prefetch(&x[a]);
                prefetch(&v[a]);
                prefetch(&om[a]);
                prefetch(&radius[a]);
                prefetch(&mass[a]);
                prefetch(&mask[a]);
                // (A particle's wall springs span two or three lines.)
                let springs = self.ws.addr(a) as *const u8;
                let size = std::mem::size_of::<[WallSpring; MAX_WALL_CONTACTS]>();
                for off in [0, size / 2, size - 1] {
                    prefetch(springs.wrapping_add(off));
                }
                prefetch(self.wall_f.addr(a));
                prefetch(self.wall_t.addr(a));
                if ROLL {
                    prefetch(self.wr.addr(a));
                }
            }
            let i = i as usize;
            if mask[i] == 0 {
                // (Its wall springs and forces were cleared when the mask was made.)
                continue;
            }
            let rec = if self.record {
                Some(&mut self.wf.range(i..i + 1)[0])
            } else {
                None
            };
            let rolls = if ROLL {
                Some(&mut self.wr.range(i..i + 1)[0])
            } else {
                None
            };
            let (fw, tw, crossed) = wall_contacts(
                walls,
                mask[i],
                &self.law,
                &lanes,
                &x[i],
                &v[i],
                om[i],
                radius[i],
                mass[i],
                (&mut self.ws.range(i..i + 1)[0], rolls),
                self.dt,
                self.integ,
                rec,
            );
            if let Some(w) = crossed {
                flag_crossing(&self.crossing.all()[0], self.id.all()[i], w);
            }
            self.wall_f.range(i..i + 1)[0] = fw;
            self.wall_t.range(i..i + 1)[0] = tw;
        }
    }
}

/// How many wall candidates ahead [`WallView::run`] fetches a candidate's particle data.
const PREFETCH_AHEAD: usize = 4;

/// Wall contacts of one particle (paper eq. 11-17) with the walls of `mask`. Returns the
/// force on the particle and the torque, updates the particle's wall springs (and, given them,
/// its wall contacts' rolling springs: rolling resistance, [`crate::contact::rolling`], with
/// the particle's radius as the rolling radius), and writes the forces on the walls to `rec`
/// when the pressure is recorded.
///
/// Corner rule: where two walls meet, a particle touching the shared end point of one wall
/// and the middle of the other feels only the middle contact, and two end contacts at the same
/// point count once; otherwise a polyline's joints would push twice. In 3-D the shared ends
/// are also rims: a hopper cone's top rim is the cylinder's lower one, the gate disc's edge
/// the cone's outlet rim.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn wall_contacts(
    walls: &[crate::walls::Wall],
    mask: u64,
    law: &ContactLaw,
    lanes: &LawLanes<Real>,
    x: &Vector,
    v: &Vector,
    omega: AngVector,
    r: Real,
    m: Real,
    (springs, rolls): (
        &mut [WallSpring; MAX_WALL_CONTACTS],
        Option<&mut [AngVector; MAX_WALL_CONTACTS]>,
    ),
    dt: Real,
    integ: Integrator,
    rec: Option<&mut [WallForce; MAX_WALL_CONTACTS]>,
) -> (Vector, AngVector, Option<usize>) {
    // (wall, contact key, hit): a mesh may give several.
    let mut hits = [(0usize, 0u32, None); MAX_WALL_CONTACTS];
    let mut nh = 0;
    let mut one = [(0u32, WallHit::none()); HITS_PER_WALL];
    for (w, wall) in walls.iter().enumerate() {
        if w < 64 && mask & (1 << w) == 0 || !wall.active {
            continue;
        }
        let n = wall.hits(x, r, &mut one);
        for &(part, h) in &one[..n] {
            if nh < MAX_WALL_CONTACTS {
                hits[nh] = (w, contact_key(w, part), Some(h));
                nh += 1;
            }
        }
    }
    let mut f = Vector::zeros();
    let mut t = ang_zero();
    let mut rolls = rolls;
    if nh == 0 {
        if springs[0].wall != u32::MAX {
            *springs = [WallSpring::NONE; MAX_WALL_CONTACTS];
            if let Some(rolls) = rolls {
                *rolls = [ang_zero(); MAX_WALL_CONTACTS];
            }
        }
        if let Some(rec) = rec {
            *rec = [WallForce::NONE; MAX_WALL_CONTACTS];
        }
        return (f, t, None);
    }
    // Tunnelling: with velocity Verlet the centre before this step's drift was x - v dt; a
    // centre that went through the middle of a wall since lies just beyond it now (a hit).
    let mut crossed = None;
    if integ.is_verlet() {
        let before = x - v * dt;
        for &(w, key, h) in &hits[..nh] {
            let part = key >> crate::walls::KEY_WALL_BITS;
            if h.is_some_and(|h| h.part == WallPart::Face) && walls[w].crossed_at(part, &before, x)
            {
                crossed = Some(w);
                break;
            }
        }
    }
    // The old springs, copied whole (stored a step ago), while the new ones are written in
    // place field by field: an array built on the stack and copied whole was read back with
    // wider loads than its stores, which cannot forward (13 % of the wall contacts' time).
    let old = *springs;
    let old_rolls = rolls.as_ref().map(|r| **r);
    let mut rec = rec;
    let mut no = 0;
    // Old entries whose springs a mesh contact on a new triangle took.
    let mut taken = 0u8;
    for a in 0..nh {
        let (w, key, h) = (hits[a].0, hits[a].1, hits[a].2.unwrap());
        let wall = &walls[w];
        if wall.end_is_shared(h.part) {
            let pt = wall.end_point(&h, x).unwrap();
            let mut skip = false;
            for (b, hit) in hits.iter().enumerate().take(nh) {
                if b == a {
                    continue;
                }
                let hb = hit.2.unwrap();
                let other = &walls[hit.0];
                let same_vertex = other
                    .end_point(&hb, x)
                    .is_some_and(|q| (q - pt).norm() < 1e-12);
                // Drop this end if the other wall has a middle contact, or the same vertex
                // was already taken by an earlier hit.
                if hb.part == WallPart::Face && other.has_vertex(&pt) || (same_vertex && b < a) {
                    skip = true;
                    break;
                }
            }
            if skip {
                continue;
            }
        }
        // The same rule for a rectangle's edge (3-D) that lies on another wall, as a hopper
        // plane's lower edge lies on the gate's and its upper one on the side wall's: a bean
        // touching that wall's face near the edge feels the face only (else a flat bottom's
        // joint, or a shallow hopper's, would push twice).
        #[cfg(dim3)]
        if h.part == WallPart::Edge {
            let pt = x - h.n * h.dist;
            let on_a_face = |&(b, _, hb): &(usize, u32, Option<WallHit>)| {
                b != w
                    && hb.is_some_and(|hb| hb.part == WallPart::Face)
                    && walls[b].closest(&pt).dist < 1e-9
            };
            if hits[..nh].iter().any(on_a_face) {
                continue;
            }
        }
        // Where a mesh meets another wall edge to edge (two meshes along a seam, a mesh's
        // edge on a round wall's rim), the point both touch at counts once, as a shared
        // vertex does: an edge, corner or rim hit at the point of an earlier one of another
        // wall is dropped. (Only with a mesh: the built-in walls' joints are shared rims and
        // vertices, above.)
        #[cfg(dim3)]
        if h.part != WallPart::Face {
            let pt = x - h.n * h.dist;
            let same_point = |&(b, _, hb): &(usize, u32, Option<WallHit>)| {
                b != w
                    && (wall.is_mesh() || walls[b].is_mesh())
                    && hb.is_some_and(|hb| {
                        hb.part != WallPart::Face && (x - hb.n * hb.dist - pt).norm() < 1e-9
                    })
            };
            if hits[..a].iter().any(same_point) {
                continue;
            }
        }
        // The contact's springs of the step before: under its key, or, for a mesh contact that
        // has moved over an edge onto the next triangle, those of the mesh's contact that no
        // contact of this step holds (each taken once): a bean resting over a shared edge or
        // corner, whose nearest triangle may change from step to step, keeps its friction.
        let prev = old.iter().position(|s| s.wall == key).or_else(|| {
            let mesh = |k: u32| k != u32::MAX && k >> KEY_WALL_BITS != 0;
            if !mesh(key) {
                return None;
            }
            let q = (0..MAX_WALL_CONTACTS).find(|&q| {
                let k = old[q].wall;
                taken & 1 << q == 0
                    && mesh(k)
                    && k & ((1 << KEY_WALL_BITS) - 1) == w as u32
                    && !hits[..nh].iter().any(|hb| hb.1 == k)
            })?;
            taken |= 1 << q;
            Some(q)
        });
        let mut spring = prev.map_or_else(tangent_zero, |q| old[q].spring);
        // Eq. 15-16: overlap; eq. 17: relative velocity of the contact point.
        let overlap = r - h.dist;
        let vc = v + ang_cross(omega, &(-h.n * r)) - wall.vel;
        let eta = integ.effective_eta(law.eta(m), m, dt);
        let k = Kinematics::new(LVector::of(&h.n), overlap, &LVector::of(&vc));
        // The rolling spring of this wall's contact, if kept (a wall does not turn).
        let roll = old_rolls.map(|o| Rolling {
            w_rel: l_ang_of_scalar(omega),
            radius: r,
            torque: l_ang_of_scalar(prev.map_or(ang_zero(), |q| o[q])),
        });
        let c = force(lanes, &k, eta, l_tangent_of_scalar(spring), roll.as_ref());
        spring = l_tangent_scalar(c.spring);
        let cf = ContactForce {
            force: c.force.vector(),
            fn_: c.fn_,
            ft: l_tangent_scalar(c.ft),
        };
        f += cf.force;
        t += tangent_torque(cf.ft, &h.n) * r;
        springs[no] = WallSpring { wall: key, spring };
        if let Some(rolls) = rolls.as_mut() {
            let m_r = l_ang_scalar(c.roll);
            t += m_r;
            rolls[no] = m_r;
        }
        if let Some(rec) = rec.as_mut() {
            rec[no] = WallForce {
                wall: w as u32,
                s: h.s,
                force: -cf.force,
                normal: cf.force.dot(&h.n),
                shear: -cf.force.dot(&wall.direction_of(&h, x)),
            };
        }
        no += 1;
    }
    for k in no..MAX_WALL_CONTACTS {
        springs[k] = WallSpring::NONE;
        if let Some(rolls) = rolls.as_mut() {
            rolls[k] = ang_zero();
        }
        if let Some(rec) = rec.as_mut() {
            rec[k] = WallForce::NONE;
        }
    }
    (f, t, crossed)
}

/// Records the crossing of wall `wall` by particle `id` in `flag` unless one is recorded.
pub(crate) fn flag_crossing(flag: &AtomicU64, id: u32, wall: usize) {
    let v = (id as u64 + 1) << 32 | wall as u64;
    let _ = flag.compare_exchange(0, v, Ordering::Relaxed, Ordering::Relaxed);
}

#[cfg(all(test, dim3))]
mod tests {
    use super::*;
    use crate::contact::Damping;
    use crate::walls::{Wall, Walls};

    /// A round silo's walls: a 45-degree hopper cone from r = 0.015 m at z = 0 to 0.05 m at
    /// z = 0.035 m, the cylinder above it to z = 0.2 m, the gate disc across the outlet.
    fn silo() -> Walls {
        let o = Vector::zeros();
        let mut w = Walls::default();
        w.push(Wall::cone("hopper", o, (0.015, 0.0), (0.05, 0.035)));
        w.push(Wall::cylinder("wall", o, 0.05, (0.035, 0.2)));
        w.push(Wall::disc("gate", o, 0.0, (0.0, 0.015)));
        w
    }

    /// The force of the walls on a bean of radius `r` at rest at `x`, and its contacts.
    fn push(walls: &Walls, x: Vector, r: Real) -> (Vector, usize) {
        let law = ContactLaw {
            kn: 5.6645e4,
            ks: 4.5314e4,
            mu: 0.35,
            mu_r: 0.0,
            damping: Damping::Gamma(0.0),
        };
        let dt = 1e-6;
        let mut springs = [WallSpring::NONE; MAX_WALL_CONTACTS];
        let (f, _, _) = wall_contacts(
            &walls.list,
            u64::MAX,
            &law,
            &LawLanes::new(&law, dt),
            &x,
            &Vector::zeros(),
            ang_zero(),
            r,
            1e-4,
            (&mut springs, None),
            dt,
            Integrator::VelocityVerlet,
            None,
        );
        (f, springs.iter().filter(|s| s.wall != u32::MAX).count())
    }

    #[test]
    fn the_hopper_rims_are_shared() {
        let w = silo();
        let bits: Vec<u8> = w.list.iter().map(|w| w.shared).collect();
        assert_eq!(bits, [0b11, 0b01, 0b10]);
    }

    #[test]
    fn a_bean_at_the_hopper_top_feels_the_cylinder_alone() {
        // The junction is a concave corner: near it a bean touches both faces, and both push
        // (no rule applies). Beyond the cone's end (past the normal to the slant at its top
        // rim, here 0.9 r from the rim up and slightly in) it touches the cone's top rim, which
        // is the cylinder's lower rim, and the cylinder's face: only the face pushes,
        // horizontally, k_n times the overlap (eq. 13).
        let r = 0.003;
        let dir = Vector::new(-0.3, 0.0, 1.0).normalize();
        let x = Vector::new(0.05, 0.0, 0.035) + dir * 0.9 * r;
        let w = silo();
        let cone = w.list[0].closest(&x);
        assert!(cone.dist < r && cone.part == WallPart::Rim(1), "{cone:?}");
        let (f, n) = push(&w, x, r);
        assert_eq!(n, 1);
        let overlap = r - (0.05 - x.x);
        assert!(
            (f - Vector::new(-5.6645e4 * overlap, 0.0, 0.0)).norm() < 1e-9,
            "{f}"
        );
    }

    #[test]
    fn a_bean_on_the_gate_by_the_outlet_rim_feels_the_gate_alone() {
        // Past the normal to the slant at the outlet rim, 0.9 r from the rim: on the gate
        // (0.4 r above it) and on the cone's lower rim, which is the gate's edge: the gate
        // alone pushes, straight up.
        let r = 0.003;
        let dir = Vector::new(-1.0, 0.0, 0.5).normalize();
        let x = Vector::new(0.015, 0.0, 0.0) + dir * 0.9 * r;
        let w = silo();
        let cone = w.list[0].closest(&x);
        assert!(cone.dist < r && cone.part == WallPart::Rim(0), "{cone:?}");
        let (f, n) = push(&w, x, r);
        assert_eq!(n, 1);
        assert!(
            (f - Vector::new(0.0, 0.0, 5.6645e4 * (r - x.z))).norm() < 1e-9,
            "{f}"
        );
        // With the gate open, the rim is the outlet's lip and pushes along the line from it.
        let mut open = silo();
        open.list[2].active = false;
        let (f, n) = push(&open, x, r);
        assert_eq!(n, 1);
        assert!((f.normalize() - dir).norm() < 1e-12, "{f}");
    }

    #[test]
    fn two_meshes_meeting_at_a_convex_edge_push_once() {
        // The floor z = 0 (y > 0) and the face y = 0 below it (z < 0), two meshes sharing the
        // x axis: a bean round the outside of that edge (y < 0, z > 0) is closest to the edge
        // on both, and feels it once, along the line from it, k_n times the overlap.
        use crate::walls::mesh::Mesh;
        let v = |x: Real, y: Real, z: Real| Vector::new(x, y, z);
        let floor = Mesh::new(
            &[
                [v(-1., 0., 0.), v(1., 0., 0.), v(1., 1., 0.)],
                [v(-1., 0., 0.), v(1., 1., 0.), v(-1., 1., 0.)],
            ],
            0.005,
        )
        .unwrap();
        let face = Mesh::new(
            &[
                [v(-1., 0., 0.), v(1., 0., -1.), v(1., 0., 0.)],
                [v(-1., 0., 0.), v(-1., 0., -1.), v(1., 0., -1.)],
            ],
            0.005,
        )
        .unwrap();
        let mut w = Walls::default();
        w.push(Wall::mesh("floor", floor));
        w.push(Wall::mesh("face", face));
        let r = 0.003;
        let x = v(0.2, -0.0012, 0.0016);
        let (f, n) = push(&w, x, r);
        assert_eq!(n, 1);
        let x_off = Vector::new(0.0, x.y, x.z);
        let expect = x_off.normalize() * 5.6645e4 * (r - x_off.norm());
        assert!((f - expect).norm() < 1e-9, "{f} vs {expect}");
    }
}
