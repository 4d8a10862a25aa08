//! The pair contact kernel: the contact force of every listed pair (paper eq. 4-10) and its
//! sums per particle, the hot loop of a step.
//!
//! One source: the kernel is written once over [`Lane`]s ([`lanes`], with the blocks of
//! [`super::block`] and the law of [`crate::contact::force`]), and made for each CPU path at
//! its lane width: one lane (the scalar path), four AVX2 lanes and eight AVX-512 lanes on x86-64
//! CPUs that have them, chosen at run time (eight in 3-D, four in 2-D, see [`named`]);
//! `SILOFLOW_SIMD=off` forces the scalar one. The same arithmetic in
//! every lane, operation for operation (no fused multiply-add, the same order), gives the same
//! values on every path (tested: `lanes_agree_with_the_scalar_kernel`).
//!
//! Sums: each touching pair adds its force and torques to its two particles' sums as it comes,
//! in list order, on every path, so that they add the same sums in the same order for a list
//! in any order. Each part of the list (see [`PAIR_PARTS`]) has its own sums, so the result does
//! not depend on which thread ran which part. A particle's sums are one [`PairSum`] record,
//! (f_x, f_y, t, 0) in 2-D: a lane path adds a pair to a sum with one 32-byte vector addition
//! (the same additions, component by component); (f, t, 0, 0) in 3-D, two such additions.

use super::block::{self, Ctx, Pending};
use crate::contact::{ContactLaw, Kinematics};
#[cfg(target_arch = "x86_64")]
use crate::math::avx2::F64x4;
#[cfg(target_arch = "x86_64")]
use crate::math::avx512::F64x8;
use crate::math::lanes::Lane;
use crate::math::{
    ang_zero, l_ang_keep, l_ang_of_scalar, l_ang_scalar, l_ang_zero, l_gather_ang,
    l_gather_tangents, l_load_angs, l_load_tangents, l_scatter_angs, l_scatter_tangents,
    l_store_angs, l_store_tangents, l_tangent_keep, l_tangent_of_scalar, l_tangent_scalar,
    l_tangent_zero, AngVector, LVector, Real, Tangent, Vector,
};

/// What the pair kernel reads.
pub(crate) struct PairInput<'a> {
    /// Particle-particle contact law.
    pub law: ContactLaw,
    /// Time step (s).
    pub dt: Real,
    /// Particle positions (m).
    pub pos: &'a [Vector],
    /// Particle velocities (m/s).
    pub vel: &'a [Vector],
    /// Particle angular velocities (rad/s).
    pub omega: &'a [AngVector],
    /// Particle radii (m).
    pub radius: &'a [Real],
    /// Per pair of the lists given to the kernel, `(r_i + r_j)^2` (m^2), computed as the
    /// kernels compute it, or empty. The AVX2 kernel's far-pair test reads it instead of the
    /// two radii (fewer loads per block; the same comparison).
    pub reach2: &'a [Real],
}

/// `(r_i + r_j)^2` (m^2), as the kernels compute it before comparing it with the squared
/// distance.
#[inline(always)]
pub(crate) fn reach2(ri: Real, rj: Real) -> Real {
    let sum = ri + rj;
    sum * sum
}

/// One particle's sums of pair forces and torques, in one record: in 2-D (f_x, f_y, t, 0),
/// one 32-byte vector, so the lane kernel adds a pair to a sum with one vector addition; in 3-D
/// (f_x, f_y, f_z, t_x | t_y, t_z, 0, 0), two, on one 64-byte cache line (its alignment), so
/// that a second particle's record is one line to fetch.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(not(dim3), repr(C, align(32)))]
#[cfg_attr(dim3, repr(C, align(64)))]
pub struct PairSum {
    /// Force (N).
    pub f: Vector,
    /// Torque (N m).
    pub t: AngVector,
    /// Fills the record to its vector size; always zero.
    #[cfg(not(dim3))]
    pad: Real,
    #[cfg(dim3)]
    pad: [Real; 2],
}

impl PairSum {
    /// No force, no torque.
    pub fn zero() -> Self {
        PairSum {
            f: Vector::zeros(),
            t: ang_zero(),
            pad: Default::default(),
        }
    }
}

/// What the pair kernel writes: per pair of its part the springs and the force, and per
/// particle the part's sums of force and torque.
pub(crate) struct PairOutput<'a> {
    /// Tangential spring per pair (m).
    pub spring: &'a mut [Tangent],
    /// Rolling spring torque per pair on its first particle (N m), with rolling resistance
    /// (the law's `mu_r > 0`); else empty.
    pub roll: &'a mut [AngVector],
    /// Force on the first particle per pair (N), when kept (the force network).
    pub force: Option<&'a mut [Vector]>,
    /// Sums of pair forces and torques per particle, from slot `slot0` on.
    pub acc: &'a mut [PairSum],
    /// Slot of the first entry of `acc`.
    pub slot0: usize,
}

/// Fixed parts the pair list is cut into, each with its own per-particle sums over the slots
/// its pairs touch (a narrow band when particles are stored in spatial order). The cut, not the
/// thread count, fixes the order of the sums; thread t of T runs the parts t P / T .. (t + 1) P / T.
pub const PAIR_PARTS: usize = 8;

/// A pair kernel: inputs, first and second slots of the pairs, their dashpot coefficients
/// (N s/m), outputs, and where the pairs that mostly do not touch begin (`far_from`: a hint
/// for the lane kernel, see [`crate::pairs::grid`]'s near and far pairs; the results are the same for
/// any value).
///
/// A kernel is made with rolling resistance or without ([`named`]): one without ignores the
/// law's `mu_r`, one with needs the outputs' rolling springs (checked).
///
/// # Safety
/// Every slot in `first` and `second` must index the input arrays, and minus `slot0` the
/// output sums; [`check_slots`] checks it (the world does at each rebuild).
pub(crate) type PairKernel = unsafe fn(&PairInput, &[u32], &[u32], &[Real], PairOutput, usize);

/// Whether every slot of `first` and `second` is below `n_part` and at or above `slot0` with
/// `slot - slot0 < n_acc`: the kernels' precondition, checked once per neighbour-list build
/// rather than at every load.
pub(crate) fn check_slots(
    first: &[u32],
    second: &[u32],
    n_part: usize,
    slot0: usize,
    n_acc: usize,
) -> bool {
    first
        .iter()
        .chain(second)
        .all(|&i| (i as usize) < n_part && (i as usize).wrapping_sub(slot0) < n_acc)
}

/// The lengths every kernel checks (cheap), `roll` whether it makes rolling resistance;
/// returns the number of pairs.
fn check_lengths(
    first: &[u32],
    second: &[u32],
    eta: &[Real],
    out: &PairOutput,
    roll: bool,
) -> usize {
    let len = first.len();
    assert!(second.len() == len && eta.len() == len && out.spring.len() == len);
    assert!(!roll || out.roll.len() == len);
    assert!(out.force.as_ref().is_none_or(|f| f.len() == len));
    assert!(first.is_empty() || out.slot0 <= first[0] as usize);
    len
}

/// The kernel, written once over lanes: `L::WIDTH` pairs at a time, the same arithmetic (the
/// law of [`crate::contact::force`]) whatever the width, so every path gives the scalar path's
/// values bit for bit (tested).
///
/// The near pairs (before `far_from`: most touch) are taken in runs of up to [`RUN`] blocks
/// with a touching pair, in two passes: first each block's [`block::Shape`] (positions, radii,
/// velocities and spins loaded; its square roots and divisions, whose long latency the
/// independent blocks overlap; blocks without a touching pair have their springs zeroed and are
/// skipped), then the blocks' forces and sums (the previous block's sums added after this
/// block's arithmetic: software pipelining; the sums keep their order). The far pairs (most do
/// not touch) are only tested, block by block, and their touching ones collected, in list
/// order, into full blocks: a new contact among them costs a lane, not a block. The pairs left
/// over go through the same code one lane wide. Either way the pairs are added in list order,
/// so `far_from` changes the time, not the results.
///
/// `ROLL`: with rolling resistance (the law's `mu_r > 0`), each pair's rolling spring is read
/// and written as its tangential spring is, and its rolling torque added to both particles'
/// sums. Without it none of that is compiled in: the kernel is the one of a law that has no
/// rolling resistance.
///
/// # Safety
/// See [`PairKernel`].
#[inline(always)]
unsafe fn lanes<L: Lane, const ROLL: bool>(
    inp: &PairInput,
    first: &[u32],
    second: &[u32],
    eta: &[Real],
    out: PairOutput,
    far_from: usize,
) {
    let len = check_lengths(first, second, eta, &out, ROLL);
    let (acc, s0) = (out.acc.as_mut_ptr(), out.slot0);
    let sp = out.spring.as_mut_ptr();
    // (Not read or written without ROLL.)
    let rp = out.roll.as_mut_ptr();
    let mut force = out.force;
    let w = L::WIDTH;
    let c = Ctx::<L>::new(inp);
    let list = (first, second);
    let slots = |l: &[u32], k: &dyn Fn(usize) -> usize| L::idx(|q| *l.get_unchecked(k(q)) as usize);
    let keep = |force: &mut Option<&mut [Vector]>, k: &L::Idx, f: &LVector<L>| {
        if let Some(force) = force.as_mut() {
            let v = f.lanes();
            for l in 0..w {
                force[k[l]] = v[l];
            }
        }
    };
    let mut pending = Pending::new();
    let near_end = far_from.min(len) / w * w;
    let mut k = 0;
    let mut shapes = [block::Shape::<L> {
        k: Kinematics {
            n: LVector::zero(),
            overlap: L::zero(),
            vn: L::zero(),
            vt: l_tangent_zero(),
        },
        ri: L::zero(),
        rj: L::zero(),
        mask: L::lt(L::zero(), L::zero()),
        touch: 0,
    }; RUN];
    let mut starts = [0usize; RUN];
    while k < near_end {
        let mut got = 0;
        while got < RUN && k < near_end {
            let b = k;
            k += w;
            let (i, j) = (slots(first, &|l| b + l), slots(second, &|l| b + l));
            let g = block::geometry(&c, &i, &j);
            if g.touch == 0 {
                l_store_tangents::<L>(l_tangent_zero(), sp, b);
                if ROLL {
                    l_store_angs::<L>(l_ang_zero(), rp, b);
                }
                if let Some(force) = force.as_mut() {
                    force[b..b + w].fill(Vector::zeros());
                }
                continue;
            }
            *shapes.get_unchecked_mut(got) = block::shape(&c, (&i, &j), &g);
            *starts.get_unchecked_mut(got) = b;
            // The second particles' sums, which lie up to a layer of cells above the first's,
            // are added a run of blocks later: fetched now, they are in cache by then.
            for l in 0..w {
                crate::math::lanes::prefetch(acc.add(j[l] - s0));
            }
            got += 1;
        }
        for (g, &b) in shapes[..got].iter().zip(&starts[..got]) {
            let e = L::load(eta.as_ptr().add(b));
            let springs = l_load_tangents(sp, b);
            let (f, tq, s_new, m_new) = if ROLL {
                let (i, j) = (slots(first, &|l| b + l), slots(second, &|l| b + l));
                let r = block::rolling(&c, (&i, &j), g, l_load_angs(rp, b));
                block::forces(&c, g, e, springs, Some(&r))
            } else {
                block::forces(&c, g, e, springs, None)
            };
            l_store_tangents(s_new, sp, b);
            if ROLL {
                l_store_angs(m_new, rp, b);
            }
            keep(&mut force, &L::idx(|l| b + l), &f);
            pending.add::<L>(|l| pending.k + l, list, acc, s0);
            pending.fill(&f, tq, ROLL.then_some(m_new), g);
            pending.k = b;
        }
    }
    // The far pairs: each block tested, its touching pairs collected (in list order, in a ring
    // of 16) and computed a block at a time; the springs (and forces) of the others are zeroed.
    // The pending block is added before a collected one, which is added at once.
    let mut got = [0usize; 16];
    let (mut head, mut n_got) = (0usize, 0usize);
    let with_reach2 = inp.reach2.len() == len;
    while k + w <= len {
        let (i, j) = (slots(first, &|l| k + l), slots(second, &|l| k + l));
        let mask = if with_reach2 {
            block::far_test(&c, &i, &j, L::load(inp.reach2.as_ptr().add(k)))
        } else {
            block::geometry(&c, &i, &j).mask
        };
        // The springs of the pairs that do not touch zeroed, the others kept (a select, not a
        // branch per lane).
        l_store_tangents(l_tangent_keep(mask, l_load_tangents::<L>(sp, k)), sp, k);
        if ROLL {
            l_store_angs(l_ang_keep(mask, l_load_angs::<L>(rp, k)), rp, k);
        }
        if let Some(force) = force.as_mut() {
            // (The touching ones are written when they are computed.)
            force[k..k + w].fill(Vector::zeros());
        }
        let mut t = L::bits(mask);
        while t != 0 {
            got[(head + n_got) % 16] = k + t.trailing_zeros() as usize;
            (n_got, t) = (n_got + 1, t & (t - 1));
        }
        k += w;
        if n_got < w {
            continue;
        }
        let idx = L::idx(|l| got[(head + l) % 16]);
        (head, n_got) = ((head + w) % 16, n_got - w);
        let (i, j) = (slots(first, &|l| idx[l]), slots(second, &|l| idx[l]));
        let g = block::shape(&c, (&i, &j), &block::geometry(&c, &i, &j));
        let e = L::gather(eta.as_ptr(), &idx);
        let springs = l_gather_tangents(sp, &idx);
        let (f, tq, s_new, m_new) = if ROLL {
            let r = block::rolling(&c, (&i, &j), &g, l_gather_ang(rp, &idx));
            block::forces(&c, &g, e, springs, Some(&r))
        } else {
            block::forces(&c, &g, e, springs, None)
        };
        l_scatter_tangents(s_new, sp, &idx);
        if ROLL {
            l_scatter_angs(m_new, rp, &idx);
        }
        keep(&mut force, &idx, &f);
        pending.add::<L>(|l| pending.k + l, list, acc, s0);
        pending.fill(&f, tq, ROLL.then_some(m_new), &g);
        pending.add::<L>(|l| idx[l], list, acc, s0);
        pending.touch = 0;
    }
    pending.add::<L>(|l| pending.k + l, list, acc, s0);
    // Left: the collected pairs short of a block, then the tail, one lane wide, in list order.
    let rest = (0..n_got).map(|l| got[(head + l) % 16]).chain(k..len);
    let one = Ctx::<Real>::new(inp);
    let mut single = Pending::new();
    for kc in rest {
        let (i, j) = ([first[kc] as usize], [second[kc] as usize]);
        let g = block::geometry(&one, &i, &j);
        let g = block::shape(&one, (&i, &j), &g);
        let spring = l_tangent_of_scalar(*sp.add(kc));
        let (f, tq, s_new, m_new) = if ROLL {
            let r = block::rolling(&one, (&i, &j), &g, l_ang_of_scalar(*rp.add(kc)));
            block::forces(&one, &g, eta[kc], spring, Some(&r))
        } else {
            block::forces(&one, &g, eta[kc], spring, None)
        };
        *sp.add(kc) = l_tangent_scalar(s_new);
        if ROLL {
            *rp.add(kc) = l_ang_scalar(m_new);
        }
        if let Some(force) = force.as_mut() {
            force[kc] = f.vector();
        }
        single.fill(&f, tq, ROLL.then_some(m_new), &g);
        single.add::<Real>(|_| kc, list, acc, s0);
    }
}

/// Near blocks shaped in a run before their forces are made (runs of 4 to 32 blocks measured
/// alike, 64 slower).
const RUN: usize = 16;

/// The kernel on one lane (the scalar path, `SILOFLOW_SIMD=off` and CPUs without AVX2), for a
/// law without rolling resistance (its `mu_r` is not read).
///
/// # Safety
/// See [`PairKernel`].
unsafe fn scalar(
    inp: &PairInput,
    a: &[u32],
    b: &[u32],
    e: &[Real],
    out: PairOutput,
    far_from: usize,
) {
    lanes::<Real, false>(inp, a, b, e, out, far_from)
}

/// [`scalar`] with rolling resistance.
///
/// # Safety
/// See [`PairKernel`].
unsafe fn scalar_rolling(
    inp: &PairInput,
    a: &[u32],
    b: &[u32],
    e: &[Real],
    out: PairOutput,
    far_from: usize,
) {
    lanes::<Real, true>(inp, a, b, e, out, far_from)
}

/// A SIMD path's two entry points, without and with rolling resistance, compiled with the CPU
/// features `$feat` (which the CPU must have: each is a [`PairKernel`] whose safety contract
/// adds that).
#[cfg(target_arch = "x86_64")]
macro_rules! simd_kernels {
    ($lane:ty, $feat:literal, $plain:ident, $rolling:ident, $what:literal) => {
        #[doc = concat!("The kernel on ", $what, ", for a law without rolling resistance.")]
        ///
        /// # Safety
        #[doc = concat!("See [`PairKernel`]; the CPU must have ", $feat, ".")]
        #[target_feature(enable = $feat)]
        unsafe fn $plain(i: &PairInput, a: &[u32], b: &[u32], e: &[Real], o: PairOutput, f: usize) {
            lanes::<$lane, false>(i, a, b, e, o, f)
        }

        #[doc = concat!("[`", stringify!($plain), "`] with rolling resistance.")]
        ///
        /// # Safety
        #[doc = concat!("See [`PairKernel`]; the CPU must have ", $feat, ".")]
        #[target_feature(enable = $feat)]
        unsafe fn $rolling(
            i: &PairInput,
            a: &[u32],
            b: &[u32],
            e: &[Real],
            o: PairOutput,
            f: usize,
        ) {
            lanes::<$lane, true>(i, a, b, e, o, f)
        }
    };
}
#[cfg(target_arch = "x86_64")]
simd_kernels!(F64x4, "avx2", avx2, avx2_rolling, "four AVX2 lanes");
#[cfg(target_arch = "x86_64")]
simd_kernels!(
    F64x8,
    "avx512f,avx512dq",
    avx512,
    avx512_rolling,
    "eight AVX-512 lanes"
);

/// The kernel this CPU runs best (detected once), or the one `SILOFLOW_SIMD` names, for a law
/// with rolling resistance (`rolling`: `ContactLaw::has_rolling`) or without. The choice is
/// made here, once per pair loop, rather than in the kernel: the kernel without rolling
/// resistance is then compiled exactly as one for a law that never had it.
pub(crate) fn for_this_cpu(rolling: bool) -> PairKernel {
    static K: std::sync::OnceLock<(PairKernel, PairKernel)> = std::sync::OnceLock::new();
    let k = K.get_or_init(|| {
        let name = std::env::var("SILOFLOW_SIMD").unwrap_or_default();
        (named(&name, false), named(&name, true))
    });
    if rolling {
        k.1
    } else {
        k.0
    }
}

/// A kernel by name: "off" (one lane, the scalar path), "avx2" (four lanes), "avx512" (eight
/// lanes), or anything else for the best this CPU has, with rolling resistance or without: in
/// 3-D eight AVX-512 lanes, else four AVX2 lanes, else one; in 2-D four lanes, else one. A name
/// the CPU cannot run falls back to the next narrower path it can. On the Zen 5 CPU measured
/// (`siloflow bench kernels`, docs/performance.md) eight lanes ran the 3-D pair loop about a
/// quarter faster than four and the 2-D one about 15 % slower: a 2-D pair has less arithmetic
/// to share out over its loads and sums.
pub(crate) fn named(name: &str, rolling: bool) -> PairKernel {
    #[cfg(target_arch = "x86_64")]
    if (name == "avx512" || (cfg!(dim3) && !matches!(name, "off" | "avx2")))
        && crate::math::avx512::available()
    {
        // SAFETY (when called): the CPU has AVX-512F and AVX-512DQ.
        return if rolling { avx512_rolling } else { avx512 };
    }
    #[cfg(target_arch = "x86_64")]
    if name != "off" && crate::math::avx2::available() {
        // SAFETY (when called): the CPU has AVX2.
        return if rolling { avx2_rolling } else { avx2 };
    }
    let _ = name;
    if rolling {
        scalar_rolling
    } else {
        scalar
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::contact::Damping;
    use crate::engine::particles::{MassModel, ParticleInit, Particles};
    use crate::math::tangent_norm_squared;
    use crate::pairs::grid::NeighbourList;

    /// A jammed random pile with random spins and springs large enough to slip (also the
    /// world's tests' pile).
    pub(crate) fn pile() -> (Particles, NeighbourList) {
        let mut p = Particles::default();
        let mut rng = crate::math::rng::Rng::new(3);
        let mut u = || rng.uniform() - 0.5;
        #[cfg(not(dim3))]
        let cells = (0..40).flat_map(|i| (0..40).map(move |j| (i, j)));
        #[cfg(dim3)]
        let cells =
            (0..12).flat_map(|i| (0..12).flat_map(move |j| (0..11).map(move |k| (i, j, k))));
        for c in cells {
            #[cfg(not(dim3))]
            let (sum, lattice, jitter, vel, omega) = {
                let (i, j) = c;
                let jitter = Vector::new(u(), u()) * 1e-3;
                (
                    i + j,
                    Vector::new(i as Real, j as Real),
                    jitter,
                    Vector::new(u(), u()),
                    u() * 100.0,
                )
            };
            #[cfg(dim3)]
            let (sum, lattice, jitter, vel, omega) = {
                let (i, j, k) = c;
                let jitter = Vector::new(u(), u(), u()) * 1e-3;
                let lattice = Vector::new(i as Real, j as Real, k as Real);
                (
                    i + j + k,
                    lattice,
                    jitter,
                    Vector::new(u(), u(), u()),
                    Vector::new(u(), u(), u()) * 100.0,
                )
            };
            let r = if sum % 3 == 0 { 0.00375 } else { 0.003 };
            p.push(
                &ParticleInit {
                    radius: r,
                    pos: lattice * 0.0066 + jitter,
                    vel,
                    omega,
                    class: 0,
                },
                1033.0,
                MassModel::Sphere,
            );
        }
        let mut nl = NeighbourList::new(0.0018);
        nl.save_history(&p);
        nl.build(&mut p);
        (p, nl)
    }

    /// A spring to start pair `k` from (any length and direction: the kernel rotates it into
    /// the contact's tangent).
    fn spring0(k: usize) -> Tangent {
        let a = k as Real * 0.37;
        #[cfg(not(dim3))]
        return a.sin() * 1e-4;
        #[cfg(dim3)]
        return Vector::new(a.sin(), a.cos(), (2.0 * a).sin()) * 1e-4;
    }

    /// A rolling spring to start pair `k` from (N m; some beyond the cap of a 0.05 rolling
    /// friction, which the kernel then caps, most below it).
    fn roll0(k: usize) -> AngVector {
        let a = k as Real * 0.61;
        #[cfg(not(dim3))]
        return a.cos() * 4e-3;
        #[cfg(dim3)]
        return Vector::new(a.cos(), (3.0 * a).sin(), a.sin()) * 2.5e-3;
    }

    /// Springs, forces, sums and rolling springs (empty without rolling resistance).
    type Out = (Vec<Tangent>, Vec<Vector>, Vec<PairSum>, Vec<AngVector>);

    /// The kernel's three passes over the list, cut in two halves; `far_from(len)` gives a
    /// half's far start, and `keep` keeps the pair forces (else they are left zero).
    fn run(
        kernel: PairKernel,
        (p, nl): (&Particles, &NeighbourList),
        law: ContactLaw,
        far_from: fn(usize) -> usize,
        keep: bool,
    ) -> Out {
        let m = nl.len();
        let eta: Vec<Real> = (0..m)
            .map(|k| {
                let (mi, mj) = (p.mass[nl.first[k] as usize], p.mass[nl.second[k] as usize]);
                law.eta(mi * mj / (mi + mj))
            })
            .collect();
        let mut spring: Vec<Tangent> = (0..m).map(spring0).collect();
        let mut roll: Vec<AngVector> = if law.has_rolling() {
            (0..m).map(roll0).collect()
        } else {
            Vec::new()
        };
        let mut force = vec![Vector::zeros(); m];
        let n = p.len();
        let mut acc = vec![PairSum::zero(); n];
        let reach: Vec<Real> = (0..m)
            .map(|k| {
                reach2(
                    p.radius[nl.first[k] as usize],
                    p.radius[nl.second[k] as usize],
                )
            })
            .collect();
        // Three passes, so springs carry over; the list is cut in two parts like a step's.
        for _ in 0..3 {
            let h = m / 2;
            let (s1, s2) = spring.split_at_mut(h);
            let (f1, f2) = force.split_at_mut(h);
            let (r1, r2) = roll.split_at_mut(if law.has_rolling() { h } else { 0 });
            for (a, b, s, f, rl) in [(0, h, s1, f1, r1), (h, m, s2, f2, r2)] {
                assert!(check_slots(&nl.first, &nl.second, n, 0, n));
                // The first part without the pairs' reach (the kernels compute it), the second
                // with it.
                let inp = PairInput {
                    law,
                    dt: 5e-6,
                    pos: &p.pos,
                    vel: &p.vel,
                    omega: &p.omega,
                    radius: &p.radius,
                    reach2: if a == 0 { &[] } else { &reach[a..b] },
                };
                // SAFETY: slots checked just above; the kernel matches this CPU.
                unsafe {
                    kernel(
                        &inp,
                        &nl.first[a..b],
                        &nl.second[a..b],
                        &eta[a..b],
                        PairOutput {
                            spring: s,
                            roll: rl,
                            force: keep.then_some(f),
                            acc: &mut acc,
                            slot0: 0,
                        },
                        far_from(b - a),
                    )
                };
            }
        }
        (spring, force, acc, roll)
    }

    #[test]
    fn lanes_agree_with_the_scalar_kernel() {
        #[cfg(target_arch = "x86_64")]
        if !crate::math::avx512::available() {
            eprintln!("no AVX-512 on this CPU: its eight lanes are not checked here");
        }
        let (p, built) = pile();
        // The list as built (a block's first particles mostly within eight slots: the lane
        // kernel's window loads) and the same pairs in reverse order (first particles falling:
        // its gathers).
        let mut reversed = built.clone();
        reversed.first.reverse();
        reversed.second.reverse();
        // The pairs in a scrambled order: a first particle's pairs far apart, touching ones
        // among others.
        let mut scrambled = built.clone();
        let m = built.len();
        for k in 0..m {
            let c = (k * 7919) % m;
            (scrambled.first[k], scrambled.second[k]) = (built.first[c], built.second[c]);
        }
        // The built list on a pile pressed together by 7 %: pairs stored as far (see
        // `crate::pairs::grid::FAR_GAP_OF_SKIN`) now touch, after the near pairs of their part.
        let mut pressed = p.clone();
        for x in pressed.pos.iter_mut() {
            *x *= 0.93;
        }
        let far_touching = (0..m)
            .filter(|&k| {
                let (i, j) = (built.first[k] as usize, built.second[k] as usize);
                let gap0 = (p.pos[i] - p.pos[j]).norm() - p.radius[i] - p.radius[j];
                let gap = (pressed.pos[i] - pressed.pos[j]).norm() - p.radius[i] - p.radius[j];
                gap0 >= crate::pairs::grid::FAR_GAP_OF_SKIN * built.skin && gap < 0.0
            })
            .count();
        assert!(far_touching > 10, "{far_touching} far pairs touch");
        // Touching pairs of one particle on both sides of a block with none touching (which the
        // lane kernel skips, holding the block before it pending): block 0 ends with a touching
        // pair of particle x, block 1 has none touching (other particles), block 2 has x's
        // touching pair again; twice (the helper cuts the list in halves).
        let touches = |k: usize| {
            let (i, j) = (built.first[k] as usize, built.second[k] as usize);
            (p.pos[i] - p.pos[j]).norm() < p.radius[i] + p.radius[j]
        };
        let o = (0..m - 8)
            .find(|&o| touches(o + 7))
            .expect("a touching pair");
        let x = built.first[o + 7];
        let idle: Vec<usize> = (0..m)
            .filter(|&k| !touches(k) && built.first[k] != x)
            .take(8)
            .collect();
        let mut resumed = built.clone();
        let order: Vec<usize> = (o..o + 8).chain(idle).chain([o + 7; 8]).collect();
        let twice: Vec<usize> = order.iter().chain(&order).copied().collect();
        resumed.first = twice.iter().map(|&k| built.first[k]).collect();
        resumed.second = twice.iter().map(|&k| built.second[k]).collect();
        // Each list without and with rolling resistance (mu_r 0.05), and rolling resistance
        // without sliding friction.
        let lists = [
            (&p, &resumed, 0.33),
            (&p, &built, 0.33),
            (&p, &built, 0.0),
            (&p, &reversed, 0.33),
            (&p, &scrambled, 0.33),
            (&pressed, &built, 0.33),
        ];
        let with_rolling = lists
            .iter()
            .flat_map(|&(p, nl, mu)| [(p, nl, mu, 0.0), (p, nl, mu, 0.05)]);
        for (p, nl, mu, mu_r) in with_rolling {
            let law = ContactLaw {
                kn: 2.8322e4,
                ks: 2.574e4,
                mu,
                mu_r,
                damping: Damping::Gamma(8250.0),
            };
            let plain = run(named("off", mu_r > 0.0), (p, nl), law, |len| len, true);
            let touching = plain.1.iter().filter(|f| **f != Vector::zeros()).count();
            // (The short list around the skipped block: a few touching pairs, checked below.)
            let short = nl.len() < 100;
            assert!(
                (touching > 100 || short && touching > 2) && touching < nl.len(),
                "{touching} of {}",
                nl.len()
            );
            let slipping = (0..nl.len())
                .filter(|&k| plain.1[k] != Vector::zeros())
                .filter(|&k| {
                    let fnn = plain.1[k].norm();
                    let fs = tangent_norm_squared(plain.0[k]).sqrt() * law.ks;
                    mu > 0.0 && fs >= 0.999 * mu * fnn / (1.0 + mu)
                })
                .count();
            assert!(
                mu == 0.0 || short || slipping > 10,
                "only {slipping} contacts near the cap"
            );
            if mu_r > 0.0 {
                // Rolling springs at their cap (mu_r R_r |F_n|) and below it, zero where the
                // pair does not touch.
                let (mut capped, mut below) = (0, 0);
                for k in 0..nl.len() {
                    let (i, j) = (nl.first[k] as usize, nl.second[k] as usize);
                    let m = crate::math::ang_norm_squared(plain.3[k]).sqrt();
                    if plain.1[k] == Vector::zeros() {
                        assert!(m == 0.0, "pair {k} does not touch, rolling spring {m}");
                        continue;
                    }
                    let r_r = p.radius[i] * p.radius[j] / (p.radius[i] + p.radius[j]);
                    let cap = mu_r * r_r * (plain.1[k].dot(&(p.pos[i] - p.pos[j]).normalize()));
                    if m >= 0.999 * cap.abs() {
                        capped += 1;
                    } else {
                        below += 1;
                    }
                }
                assert!(
                    short && capped + below > 2 || capped > 10 && below > 10,
                    "{capped} rolling springs at the cap, {below} below"
                );
            }
            // Where the far pairs begin is a hint for the lane kernel: every pair collected
            // (0), a third, none (the whole list, or more).
            let fars: [fn(usize) -> usize; 4] = [|_| 0, |len| len / 3, |len| len, |_| usize::MAX];
            // (Without AVX-512 "avx512" runs the four lanes again: said once below.)
            for name in ["avx2", "avx512", "best"] {
                for (f, far) in fars.iter().enumerate() {
                    assert!(
                        run(named(name, mu_r > 0.0), (p, nl), law, *far, true) == plain,
                        "kernel {name}, mu {mu}, mu_r {mu_r}, far start {f}"
                    );
                }
                // Without the kept forces: the same springs and sums.
                let (spring, _, acc, roll) =
                    run(named(name, mu_r > 0.0), (p, nl), law, |len| len / 3, false);
                assert!(
                    spring == plain.0 && acc == plain.2 && roll == plain.3,
                    "kernel {name}, mu {mu}, mu_r {mu_r}"
                );
            }
        }
    }
}
