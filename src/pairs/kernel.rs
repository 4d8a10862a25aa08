//! The pair contact kernel: the contact force of every listed pair (paper eq. 4-10) and its
//! sums per particle, the hot loop of a step.
//!
//! One source of physics: `generic` is written against the dimension-generic math of
//! [`crate::math`] and [`crate::contact::contact_force`], and serves every build. On x86-64
//! CPUs with AVX-512 the 2-D build also has an explicit eight-lane version of the same
//! arithmetic, operation for operation (no fused multiply-add, same order), and on CPUs with
//! AVX2 but not AVX-512 a four-lane one, so they give the same values as the generic kernel
//! (tested: `lanes_agree_with_the_generic_kernel`); the best is chosen at run time, and
//! `SILOFLOW_SIMD=off` forces the generic one.
//!
//! Sums: each touching pair adds its force and torques to its two particles' sums as it comes,
//! in list order (`add_pair`), in both kernels, so that they add the same sums in the same
//! order for a list in any order (tested). (Summing a first particle's run of pairs in
//! registers and adding it once was 7 % slower: its data-dependent flushes mispredicted.) Each
//! part of the list (see [`PAIR_PARTS`]) has its own sums, so the result does not depend on
//! which thread ran which part. A particle's sums are one [`PairSum`] record, (f_x, f_y, t, 0)
//! in 2-D: the lane kernel adds a pair to a sum with one 32-byte vector addition (the same
//! additions, component by component).

use crate::contact::{contact_force, ContactLaw};
use crate::math::TANGENT_ZERO;
use crate::math::{ang_cross, ang_zero, tangent_torque, AngVector, Real, Tangent, Vector};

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
/// one 32-byte vector, so the lane kernel adds a pair to a sum with one vector addition.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(32))]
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

/// What the pair kernel writes: per pair of its part the spring and the force, and per
/// particle the part's sums of force and torque.
pub(crate) struct PairOutput<'a> {
    /// Tangential spring per pair (m).
    pub spring: &'a mut [Tangent],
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
/// # Safety
/// Every slot in `first` and `second` must index the input arrays, and minus `slot0` the
/// output sums; [`check_slots`] checks it (the world does at each rebuild).
pub(crate) type PairKernel = unsafe fn(&PairInput, &[u32], &[u32], &[Real], PairOutput, usize);

/// Adds one pair's force `f` (on i, minus on j) and torques `ti`, `tj` (N m) to the sums of
/// its two particles, in that order: every pair's addition goes straight to the sums, in list
/// order (no running sum per first particle, whose data-dependent flushes mispredicted).
///
/// # Safety
/// `i - s0` and `j - s0` must index `acc`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
unsafe fn add_pair(
    acc: &mut [PairSum],
    s0: usize,
    i: usize,
    j: usize,
    f: Vector,
    ti: AngVector,
    tj: AngVector,
) {
    let a = acc.get_unchecked_mut(i - s0);
    a.f += f;
    a.t += ti;
    let b = acc.get_unchecked_mut(j - s0);
    b.f -= f;
    b.t += tj;
}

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

/// The lengths every kernel checks (cheap); returns the number of pairs.
fn check_lengths(first: &[u32], second: &[u32], eta: &[Real], out: &PairOutput) -> usize {
    let len = first.len();
    assert!(second.len() == len && eta.len() == len && out.spring.len() == len);
    assert!(out.force.as_ref().is_none_or(|f| f.len() == len));
    assert!(first.is_empty() || out.slot0 <= first[0] as usize);
    len
}

/// One pair's contact (paper eq. 4-10): `None` when it does not touch (eq. 5: the spring is then
/// forgotten), else the force on the first particle and the torque per unit radius.
///
/// # Safety
/// `i` and `j` must index the input arrays.
#[inline(always)]
unsafe fn contact(
    inp: &PairInput,
    i: usize,
    j: usize,
    eta: Real,
    spring: &mut Tangent,
) -> Option<(Vector, AngVector)> {
    let (ri, rj) = (*inp.radius.get_unchecked(i), *inp.radius.get_unchecked(j));
    let d = *inp.pos.get_unchecked(i) - *inp.pos.get_unchecked(j);
    let sum = ri + rj;
    let d2 = d.norm_squared();
    if d2 >= reach2(ri, rj) {
        return None;
    }
    let dist = d2.sqrt();
    let n = d * (1.0 / dist);
    let overlap = sum - dist;
    // Eq. 7: relative velocity of the contact points, v_i + w_i x (-n r_i) minus
    // v_j + w_j x (n r_j), i.e. (v_i - v_j) - (r_i w_i + r_j w_j) x n.
    let w = *inp.omega.get_unchecked(i) * ri + *inp.omega.get_unchecked(j) * rj;
    let v_rel = *inp.vel.get_unchecked(i) - *inp.vel.get_unchecked(j) - ang_cross(w, &n);
    let cf = contact_force(&inp.law, &n, overlap, &v_rel, eta, spring, inp.dt);
    // M = R F_s (paper, after eq. 18): the same torque per unit radius on both.
    Some((cf.force, tangent_torque(cf.ft, &n)))
}

/// Pair `k`: its contact, spring, stored force (when kept) and sums.
///
/// # Safety
/// See [`PairKernel`].
#[inline(always)]
#[allow(clippy::too_many_arguments)]
unsafe fn one_pair(
    inp: &PairInput,
    first: &[u32],
    second: &[u32],
    eta: &[Real],
    k: usize,
    spring: &mut [Tangent],
    force: &mut Option<&mut [Vector]>,
    acc: &mut [PairSum],
    s0: usize,
) {
    let (i, j) = (first[k] as usize, second[k] as usize);
    match contact(inp, i, j, eta[k], &mut spring[k]) {
        None => {
            spring[k] = TANGENT_ZERO;
            if let Some(force) = force.as_mut() {
                force[k] = Vector::zeros();
            }
        }
        Some((f, tq)) => {
            if let Some(force) = force.as_mut() {
                force[k] = f;
            }
            let (ri, rj) = (*inp.radius.get_unchecked(i), *inp.radius.get_unchecked(j));
            add_pair(acc, s0, i, j, f, tq * ri, tq * rj);
        }
    }
}

/// The kernel for every build (see the module text); it takes the pairs in list order, so the
/// far start (the lane kernel's hint) does not concern it.
///
/// # Safety
/// See [`PairKernel`].
#[inline(always)]
unsafe fn generic(
    inp: &PairInput,
    first: &[u32],
    second: &[u32],
    eta: &[Real],
    out: PairOutput,
    _far_from: usize,
) {
    let len = check_lengths(first, second, eta, &out);
    let (acc, s0) = (out.acc, out.slot0);
    let (spring, mut force) = (out.spring, out.force);
    for k in 0..len {
        // SAFETY: slots checked by the caller.
        unsafe { one_pair(inp, first, second, eta, k, spring, &mut force, acc, s0) };
    }
}

/// The generic kernel compiled for AVX-512 (wider registers, no other change).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn generic_avx512(
    inp: &PairInput,
    a: &[u32],
    b: &[u32],
    e: &[Real],
    out: PairOutput,
    far_from: usize,
) {
    generic(inp, a, b, e, out, far_from)
}

/// The explicit eight-lane 2-D kernel.
#[cfg(all(target_arch = "x86_64", not(dim3)))]
mod lanes {
    use super::*;
    use std::arch::x86_64::*;

    #[inline(always)]
    unsafe fn neg(x: __m512d) -> __m512d {
        _mm512_castsi512_pd(_mm512_xor_si512(
            _mm512_castpd_si512(x),
            _mm512_set1_epi64(i64::MIN),
        ))
    }

    /// A block of eight pairs whose forces are computed but not yet summed: per lane what it
    /// adds to its first particle's sum, (f_x, f_y, t_i, 0), and to its second's,
    /// (-f_x, -f_y, t_j, 0) (N, N m), as [`PairSum`] records, lane `l` in record [`SLOT`]`[l]`.
    #[repr(C, align(64))]
    struct Pending {
        to_first: [[f64; 4]; 8],
        to_second: [[f64; 4]; 8],
        /// First pair of the block (its lanes are the pairs that follow).
        k: usize,
        /// Which of its pairs touch (bit per lane).
        touch: u8,
    }

    /// Record of lane `l` in a [`Pending`] block (the order the transposes leave them in).
    const SLOT: [usize; 8] = [0, 2, 1, 3, 4, 6, 5, 7];

    /// The interleaved (x, y) pairs of two lane vectors, the first step of [`records`]: in
    /// 128-bit lane m of the first, (x, y) of element 2m, of the second, of element 2m + 1.
    #[inline(always)]
    unsafe fn pairs_xy(x: __m512d, y: __m512d) -> (__m512d, __m512d) {
        (_mm512_unpacklo_pd(x, y), _mm512_unpackhi_pd(x, y))
    }

    /// The eight records (x_l, y_l, z_l, 0) of the lane vectors x, y (as [`pairs_xy`]) and z,
    /// stored to `out` in the order [`SLOT`]: one two-source permute per two records, its
    /// fourth elements zeroed by the mask.
    #[inline(always)]
    unsafe fn records((xy0, xy1): (__m512d, __m512d), z: __m512d, out: *mut f64) {
        const M: __mmask8 = 0b0111_0111;
        let a = _mm512_setr_epi64(0, 1, 8, 0, 2, 3, 10, 0);
        let b = _mm512_setr_epi64(0, 1, 9, 0, 2, 3, 11, 0);
        let c = _mm512_setr_epi64(4, 5, 12, 0, 6, 7, 14, 0);
        let d = _mm512_setr_epi64(4, 5, 13, 0, 6, 7, 15, 0);
        _mm512_store_pd(out, _mm512_maskz_permutex2var_pd(M, xy0, a, z));
        _mm512_store_pd(out.add(8), _mm512_maskz_permutex2var_pd(M, xy1, b, z));
        _mm512_store_pd(out.add(16), _mm512_maskz_permutex2var_pd(M, xy0, c, z));
        _mm512_store_pd(out.add(24), _mm512_maskz_permutex2var_pd(M, xy1, d, z));
    }

    /// Adds a block's pairs to the sums, in list order, one 32-byte vector addition per
    /// particle and pair (the same additions, component by component, as [`add_pair`]); lane `l`
    /// is pair `pair(l)`. Lanes that do not touch carry exact zeros (masked), so they are added
    /// too rather than tested: which pairs of a block touch is data-dependent, and a per-lane
    /// branch mispredicted. (A sum starts at +0 and can never become -0, so adding a zero of
    /// either sign leaves it as it is.)
    ///
    /// # Safety
    /// See [`PairKernel`]; every slot of the block minus `s0` indexes `acc`.
    #[inline(always)]
    unsafe fn add_lanes(
        p: &Pending,
        pair: impl Fn(usize) -> usize,
        (first, second): (&[u32], &[u32]),
        acc: *mut PairSum,
        s0: usize,
    ) {
        if p.touch == 0 {
            return;
        }
        for (l, &slot) in SLOT.iter().enumerate() {
            // (The slots are read from the list, not from a vector stored with the block: a
            // narrow load of a wide store that is still in flight waits for it, and that cost
            // 14 % of the pair loop.)
            let k = pair(l);
            let i = *first.get_unchecked(k) as usize;
            let j = *second.get_unchecked(k) as usize;
            let a = acc.add(i - s0) as *mut f64;
            let add = _mm256_load_pd(p.to_first[slot].as_ptr());
            _mm256_store_pd(a, _mm256_add_pd(_mm256_load_pd(a), add));
            let b = acc.add(j - s0) as *mut f64;
            let add = _mm256_load_pd(p.to_second[slot].as_ptr());
            _mm256_store_pd(b, _mm256_add_pd(_mm256_load_pd(b), add));
        }
    }

    /// Adds the pending block of consecutive pairs (from `p.k`) to the sums.
    ///
    /// # Safety
    /// See [`add_lanes`].
    #[inline(always)]
    unsafe fn add_block(p: &Pending, list: (&[u32], &[u32]), acc: *mut PairSum, s0: usize) {
        add_lanes(p, |l| p.k + l, list, acc, s0);
    }

    /// What every block reads: the contact law as lane vectors, and the particle arrays.
    struct Ctx {
        /// Normal stiffness k_n (N/m).
        kn: __m512d,
        /// Tangential stiffness k_s (N/m).
        ks: __m512d,
        /// Friction coefficient mu (-).
        mu: __m512d,
        /// Time step (s).
        dt: __m512d,
        /// 1 / k_s (m/N).
        ks_inv: __m512d,
        /// Whether the tangential sub-model runs ([`ContactLaw::has_friction`]).
        friction: bool,
        /// Positions (m), velocities (m/s), as (x, y) pairs; spins (rad/s); radii (m).
        pos: *const f64,
        vel: *const f64,
        omega: *const f64,
        radius: *const f64,
    }

    /// A block's first particles. The list is grouped by them, so they usually lie within
    /// eight consecutive slots from the block's first one, `i0`: their data then come from a
    /// window of eight slots (plain loads and a permute) instead of a gather.
    struct Firsts {
        ii: __m256i,
        i0: usize,
        /// Lane offsets from `i0`, and twice them (for 2-vector arrays).
        iw: __m512i,
        iw2: __m512i,
        window: bool,
    }

    impl Firsts {
        /// The first particles `ii` of a block, `i0` the first of them.
        #[inline(always)]
        unsafe fn new(ii: __m256i, i0: usize, n_part: usize) -> Self {
            let iw = _mm512_cvtepu32_epi64(_mm256_sub_epi32(ii, _mm256_set1_epi32(i0 as i32)));
            let window =
                i0 + 8 <= n_part && _mm512_cmplt_epu64_mask(iw, _mm512_set1_epi64(8)) == 0xff;
            let iw2 = _mm512_slli_epi64::<1>(iw);
            Firsts {
                ii,
                i0,
                iw,
                iw2,
                window,
            }
        }

        /// Component `c` (0: x, 1: y) of a 2-vector array, per lane.
        #[inline(always)]
        unsafe fn pair_of(&self, base: *const f64, c: i32) -> __m512d {
            if self.window {
                let w = base.add(2 * self.i0);
                _mm512_permutex2var_pd(
                    _mm512_loadu_pd(w),
                    _mm512_add_epi64(self.iw2, _mm512_set1_epi64(c as i64)),
                    _mm512_loadu_pd(w.add(8)),
                )
            } else {
                let i2 = _mm256_slli_epi32::<1>(self.ii);
                _mm512_i32gather_pd::<8>(i2, base.add(c as usize))
            }
        }

        /// An array of scalars, per lane.
        #[inline(always)]
        unsafe fn one_of(&self, base: *const f64) -> __m512d {
            if self.window {
                _mm512_permutexvar_pd(self.iw, _mm512_loadu_pd(base.add(self.i0)))
            } else {
                _mm512_i32gather_pd::<8>(self.ii, base)
            }
        }
    }

    /// A block's geometry: relative positions (m), squared distances (m^2), radii (m), and
    /// which pairs touch.
    struct Apart {
        dx: __m512d,
        dy: __m512d,
        d2: __m512d,
        sum: __m512d,
        ri: __m512d,
        rj: __m512d,
        touch: u8,
    }

    /// The geometry of the pairs of first particles `f` and second particles `jj`.
    #[inline(always)]
    unsafe fn geometry(c: &Ctx, f: &Firsts, jj: __m256i) -> Apart {
        let j2 = _mm256_slli_epi32::<1>(jj);
        let xi = f.pair_of(c.pos, 0);
        let yi = f.pair_of(c.pos, 1);
        let xj = _mm512_i32gather_pd::<8>(j2, c.pos);
        let yj = _mm512_i32gather_pd::<8>(j2, c.pos.add(1));
        let ri = f.one_of(c.radius);
        let rj = _mm512_i32gather_pd::<8>(jj, c.radius);
        let dx = _mm512_sub_pd(xi, xj);
        let dy = _mm512_sub_pd(yi, yj);
        let sum = _mm512_add_pd(ri, rj);
        let d2 = _mm512_add_pd(_mm512_mul_pd(dx, dx), _mm512_mul_pd(dy, dy));
        let touch = _mm512_cmp_pd_mask::<_CMP_LT_OQ>(d2, _mm512_mul_pd(sum, sum));
        Apart {
            dx,
            dy,
            d2,
            sum,
            ri,
            rj,
            touch,
        }
    }

    /// A block's contact forces, the arithmetic of [`super::contact`] lane by lane, from its
    /// geometry `g`, dashpot coefficients `e` (N s/m) and springs `s_old` (m): per lane the force
    /// on the first particle (N), the torque per unit radius (N) and the new spring (m), zero
    /// where the pair does not touch.
    #[inline(always)]
    unsafe fn forces(
        c: &Ctx,
        f: &Firsts,
        jj: __m256i,
        g: &Apart,
        e: __m512d,
        s_old: __m512d,
    ) -> (__m512d, __m512d, __m512d, __m512d) {
        let j2 = _mm256_slli_epi32::<1>(jj);
        let wi = f.one_of(c.omega);
        let wj = _mm512_i32gather_pd::<8>(jj, c.omega);
        let vxi = f.pair_of(c.vel, 0);
        let vyi = f.pair_of(c.vel, 1);
        let vxj = _mm512_i32gather_pd::<8>(j2, c.vel);
        let vyj = _mm512_i32gather_pd::<8>(j2, c.vel.add(1));
        let dist = _mm512_sqrt_pd(g.d2);
        let inv = _mm512_div_pd(_mm512_set1_pd(1.0), dist);
        let nx = _mm512_mul_pd(g.dx, inv);
        let ny = _mm512_mul_pd(g.dy, inv);
        let overlap = _mm512_sub_pd(g.sum, dist);
        let w = _mm512_add_pd(_mm512_mul_pd(wi, g.ri), _mm512_mul_pd(wj, g.rj));
        // ang_cross(w, n) = (-w n_y, w n_x); a - (-w) n_y is exactly a + w n_y.
        let vrx = _mm512_add_pd(_mm512_sub_pd(vxi, vxj), _mm512_mul_pd(w, ny));
        let vry = _mm512_sub_pd(_mm512_sub_pd(vyi, vyj), _mm512_mul_pd(w, nx));
        let vn = _mm512_add_pd(_mm512_mul_pd(vrx, nx), _mm512_mul_pd(vry, ny));
        let fnn = _mm512_sub_pd(_mm512_mul_pd(c.kn, overlap), _mm512_mul_pd(e, vn));
        let (ft, s_new) = if c.friction {
            let vt = _mm512_sub_pd(_mm512_mul_pd(nx, vry), _mm512_mul_pd(ny, vrx));
            let s = _mm512_add_pd(s_old, _mm512_mul_pd(vt, c.dt));
            let trial = _mm512_mul_pd(neg(s), c.ks);
            let cap = _mm512_mul_pd(c.mu, _mm512_abs_pd(fnn));
            // `tangent_cap`'s selects as a clamp: max(a, b) is a > b ? a : b and min(a, b)
            // a < b ? a : b, so `trial` is kept when equal to a bound (and when either is
            // NaN), as the selects keep it.
            let cl = _mm512_min_pd(cap, _mm512_max_pd(neg(cap), trial));
            let slip = _mm512_cmp_pd_mask::<_CMP_GT_OQ>(_mm512_abs_pd(trial), cap);
            (
                cl,
                _mm512_mask_blend_pd(slip, s, _mm512_mul_pd(neg(cl), c.ks_inv)),
            )
        } else {
            (_mm512_setzero_pd(), s_old)
        };
        // F = n F_n + t F_t with t = (-n_y, n_x) (a + (-n_y) F_t is exactly a - n_y F_t);
        // torque per unit radius -F_t.
        let fx = _mm512_sub_pd(_mm512_mul_pd(nx, fnn), _mm512_mul_pd(ny, ft));
        let fy = _mm512_add_pd(_mm512_mul_pd(ny, fnn), _mm512_mul_pd(nx, ft));
        let t = g.touch;
        (
            _mm512_maskz_mov_pd(t, fx),
            _mm512_maskz_mov_pd(t, fy),
            _mm512_maskz_mov_pd(t, neg(ft)),
            _mm512_maskz_mov_pd(t, s_new),
        )
    }

    /// A block's records, (f_x, f_y, t_i, 0) and (-f_x, -f_y, t_j, 0) per lane, into `p`.
    #[inline(always)]
    unsafe fn fill(p: &mut Pending, (fx, fy, tq): (__m512d, __m512d, __m512d), g: &Apart) {
        let (ti, tj) = (_mm512_mul_pd(tq, g.ri), _mm512_mul_pd(tq, g.rj));
        let (xy0, xy1) = pairs_xy(fx, fy);
        records((xy0, xy1), ti, p.to_first.as_mut_ptr() as *mut f64);
        // -f as f with the sign bit flipped (after the interleave, which moves bits only):
        // acc + (-f) is acc - f exactly.
        let xyn = (neg(xy0), neg(xy1));
        records(xyn, tj, p.to_second.as_mut_ptr() as *mut f64);
        p.touch = g.touch;
    }

    /// Eight pairs at a time, the same arithmetic as [`super::contact`] lane by lane; the tail
    /// goes through the scalar code. The pairs before `far_from` (most touch) are taken block by
    /// block; after it (most do not) each block is only tested, and its touching pairs are
    /// collected, in list order, into full blocks of eight: a new contact among the far pairs
    /// then costs an eighth of a block, not a whole one. Either way the pairs are added in list
    /// order, so `far_from` changes the time, not the results.
    ///
    /// # Safety
    /// See [`PairKernel`]; the CPU must have AVX-512F.
    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn kernel(
        inp: &PairInput,
        first: &[u32],
        second: &[u32],
        eta: &[Real],
        out: PairOutput,
        far_from: usize,
    ) {
        let len = check_lengths(first, second, eta, &out);
        let (acc, s0) = (out.acc, out.slot0);
        let (spring, mut force) = (out.spring, out.force);
        let law = inp.law;
        let n_part = inp
            .pos
            .len()
            .min(inp.vel.len())
            .min(inp.omega.len())
            .min(inp.radius.len());
        // SAFETY: all slots were checked by the caller; block loads stay below `len`, and the
        // collected pair indices are below `len`.
        unsafe {
            let c = Ctx {
                kn: _mm512_set1_pd(law.kn),
                ks: _mm512_set1_pd(law.ks),
                mu: _mm512_set1_pd(law.mu),
                dt: _mm512_set1_pd(inp.dt),
                ks_inv: _mm512_set1_pd(1.0 / law.ks),
                friction: law.has_friction(),
                pos: inp.pos.as_ptr() as *const f64,
                vel: inp.vel.as_ptr() as *const f64,
                omega: inp.omega.as_ptr(),
                radius: inp.radius.as_ptr(),
            };
            let lo = _mm512_setr_epi64(0, 8, 1, 9, 2, 10, 3, 11);
            let hi = _mm512_setr_epi64(4, 12, 5, 13, 6, 14, 7, 15);
            let mut pending = Pending {
                to_first: [[0.0; 4]; 8],
                to_second: [[0.0; 4]; 8],
                k: 0,
                touch: 0,
            };
            let list = (first, second);
            let ap = acc.as_mut_ptr();
            let sp = spring.as_mut_ptr();
            let near_end = far_from.min(len) / 8 * 8;
            let mut k = 0;
            // The near pairs, block by block.
            while k < near_end {
                let ii = _mm256_loadu_si256(first.as_ptr().add(k) as *const __m256i);
                let jj = _mm256_loadu_si256(second.as_ptr().add(k) as *const __m256i);
                let f = Firsts::new(ii, first[k] as usize, n_part);
                let g = geometry(&c, &f, jj);
                if g.touch == 0 {
                    spring[k..k + 8].fill(TANGENT_ZERO);
                    if let Some(force) = force.as_mut() {
                        force[k..k + 8].fill(Vector::zeros());
                    }
                    k += 8;
                    continue;
                }
                let e = _mm512_loadu_pd(eta.as_ptr().add(k));
                let s_old = _mm512_loadu_pd(sp.add(k));
                let (fx, fy, tq, s_new) = forces(&c, &f, jj, &g, e, s_old);
                _mm512_storeu_pd(sp.add(k), s_new);
                if let Some(force) = force.as_mut() {
                    let fp = force.as_mut_ptr().add(k) as *mut f64;
                    _mm512_storeu_pd(fp, _mm512_permutex2var_pd(fx, lo, fy));
                    _mm512_storeu_pd(fp.add(8), _mm512_permutex2var_pd(fx, hi, fy));
                }
                // The previous block's sums, added now that this block's arithmetic is issued:
                // its long chain of dependent operations then overlaps the scalar sums
                // (software pipelining). The sums keep their order: block by block.
                add_block(&pending, list, ap, s0);
                fill(&mut pending, (fx, fy, tq), &g);
                pending.k = k;
                k += 8;
            }
            // The far pairs: each block tested, its touching pairs collected (in list order,
            // in a ring of 16) and computed eight at a time; the springs (and forces) of the
            // others are zeroed. The pending block is added before a collected one, which is
            // added at once (no pipelining: these are few).
            let mut got = [0u32; 16];
            let (mut head, mut n_got) = (0usize, 0usize);
            while k + 8 <= len {
                let ii = _mm256_loadu_si256(first.as_ptr().add(k) as *const __m256i);
                let jj = _mm256_loadu_si256(second.as_ptr().add(k) as *const __m256i);
                let f = Firsts::new(ii, first[k] as usize, n_part);
                let touch = geometry(&c, &f, jj).touch;
                _mm512_mask_storeu_pd(sp.add(k), !touch, _mm512_setzero_pd());
                if let Some(force) = force.as_mut() {
                    // (The touching ones are written when they are computed.)
                    force[k..k + 8].fill(Vector::zeros());
                }
                let mut t = touch;
                while t != 0 {
                    got[(head + n_got) % 16] = (k + t.trailing_zeros() as usize) as u32;
                    (n_got, t) = (n_got + 1, t & (t - 1));
                }
                k += 8;
                if n_got < 8 {
                    continue;
                }
                let idx: [u32; 8] = std::array::from_fn(|l| got[(head + l) % 16]);
                (head, n_got) = ((head + 8) % 16, n_got - 8);
                let kk = _mm256_setr_epi32(
                    idx[0] as i32,
                    idx[1] as i32,
                    idx[2] as i32,
                    idx[3] as i32,
                    idx[4] as i32,
                    idx[5] as i32,
                    idx[6] as i32,
                    idx[7] as i32,
                );
                let ii = _mm256_i32gather_epi32::<4>(first.as_ptr() as *const i32, kk);
                let jj = _mm256_i32gather_epi32::<4>(second.as_ptr() as *const i32, kk);
                let f = Firsts::new(ii, first[idx[0] as usize] as usize, n_part);
                let g = geometry(&c, &f, jj);
                let e = _mm512_i32gather_pd::<8>(kk, eta.as_ptr());
                let s_old = _mm512_i32gather_pd::<8>(kk, sp);
                let (fx, fy, tq, s_new) = forces(&c, &f, jj, &g, e, s_old);
                _mm512_i32scatter_pd::<8>(sp, kk, s_new);
                if let Some(force) = force.as_mut() {
                    let (fp, k2) = (force.as_mut_ptr() as *mut f64, _mm256_slli_epi32::<1>(kk));
                    _mm512_i32scatter_pd::<8>(fp, k2, fx);
                    _mm512_i32scatter_pd::<8>(fp.add(1), k2, fy);
                }
                add_block(&pending, list, ap, s0);
                fill(&mut pending, (fx, fy, tq), &g);
                add_lanes(&pending, |l| idx[l] as usize, list, ap, s0);
                pending.touch = 0;
            }
            add_block(&pending, list, ap, s0);
            // Left: the collected pairs short of a block, then the tail, in list order.
            for l in 0..n_got {
                let kc = got[(head + l) % 16] as usize;
                one_pair(inp, first, second, eta, kc, spring, &mut force, acc, s0);
            }
            for k in k..len {
                one_pair(inp, first, second, eta, k, spring, &mut force, acc, s0);
            }
        }
    }
}

/// The generic kernel compiled for AVX2 (no other change).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn generic_avx2(
    inp: &PairInput,
    a: &[u32],
    b: &[u32],
    e: &[Real],
    out: PairOutput,
    far_from: usize,
) {
    generic(inp, a, b, e, out, far_from)
}

/// The explicit four-lane 2-D kernel for CPUs with AVX2 but not AVX-512: the arithmetic of
/// [`lanes`] (itself that of [`super::contact`]) on four lanes, with its far-pair structure (far
/// blocks tested and their touching pairs collected) and near blocks taken in runs of two
/// passes (each block's shape, then the forces and sums). Its loads are plain ones, lane by
/// lane: on the AMD Zen 2 CPUs measured here a gather of four doubles took about four times as
/// long as four loads and a shuffle.
#[cfg(all(target_arch = "x86_64", not(dim3)))]
mod lanes4 {
    use super::*;
    use std::arch::x86_64::*;

    /// Four lanes of doubles.
    type V = __m256d;

    #[inline(always)]
    unsafe fn neg(x: V) -> V {
        _mm256_xor_pd(x, _mm256_set1_pd(-0.0))
    }

    #[inline(always)]
    unsafe fn abs(x: V) -> V {
        _mm256_andnot_pd(_mm256_set1_pd(-0.0), x)
    }

    /// A block of four pairs whose forces are computed but not yet summed: per lane its
    /// [`PairSum`] records for the first particle, (f_x, f_y, t_i, 0), and for the second,
    /// (-f_x, -f_y, t_j, 0) (N, N m).
    #[repr(C, align(32))]
    struct Pending {
        to_first: [[f64; 4]; 4],
        to_second: [[f64; 4]; 4],
        /// First pair of the block (its lanes are the pairs that follow).
        k: usize,
        /// Which of its pairs touch (bit per lane).
        touch: i32,
    }

    /// What every block reads: the contact law as lane vectors, and the particle arrays.
    struct Ctx {
        /// Normal stiffness k_n (N/m), tangential stiffness k_s (N/m), friction coefficient
        /// mu (-), time step (s), 1 / k_s (m/N).
        kn: V,
        ks: V,
        mu: V,
        dt: V,
        ks_inv: V,
        /// Whether the tangential sub-model runs ([`ContactLaw::has_friction`]).
        friction: bool,
        /// Positions (m), velocities (m/s), as (x, y) pairs; spins (rad/s); radii (m).
        pos: *const f64,
        vel: *const f64,
        omega: *const f64,
        radius: *const f64,
    }

    /// The x and y components of a 2-vector array at the slots `s`, per lane: one 16-byte load
    /// per lane and two shuffles.
    #[inline(always)]
    unsafe fn pair_of(base: *const f64, s: [usize; 4]) -> (V, V) {
        let at = |l: usize| _mm_loadu_pd(base.add(2 * s[l]));
        let lo = _mm256_insertf128_pd::<1>(_mm256_castpd128_pd256(at(0)), at(2));
        let hi = _mm256_insertf128_pd::<1>(_mm256_castpd128_pd256(at(1)), at(3));
        (_mm256_unpacklo_pd(lo, hi), _mm256_unpackhi_pd(lo, hi))
    }

    /// A scalar array at the slots `s`, per lane.
    #[inline(always)]
    unsafe fn one_of(base: *const f64, s: [usize; 4]) -> V {
        let lo = _mm_loadh_pd(_mm_load_sd(base.add(s[0])), base.add(s[1]));
        let hi = _mm_loadh_pd(_mm_load_sd(base.add(s[2])), base.add(s[3]));
        _mm256_insertf128_pd::<1>(_mm256_castpd128_pd256(lo), hi)
    }

    /// A block's geometry: relative positions (m), squared distances (m^2), radii (m), and
    /// which pairs touch (as a lane mask and as bits); after [`reach`], the distances (m) and
    /// their inverses (1/m).
    #[derive(Clone, Copy)]
    struct Apart {
        dx: V,
        dy: V,
        d2: V,
        sum: V,
        ri: V,
        rj: V,
        mask: V,
        touch: i32,
        dist: V,
        inv: V,
    }

    /// The distances and their inverses, `sqrt(d2)` and `1 / sqrt(d2)`, as [`super::contact`]
    /// computes them.
    #[inline(always)]
    unsafe fn reach(g: &mut Apart) {
        g.dist = _mm256_sqrt_pd(g.d2);
        g.inv = _mm256_div_pd(_mm256_set1_pd(1.0), g.dist);
    }

    /// What a block's forces need of its pairs' geometry and motion: the unit normals, the
    /// overlaps (m), the normal and tangential relative velocities of the contact points
    /// (m/s), the radii (m) and the touching lanes (mask and bits).
    #[derive(Clone, Copy)]
    #[repr(C, align(32))]
    struct Shape {
        nx: V,
        ny: V,
        overlap: V,
        vn: V,
        vt: V,
        ri: V,
        rj: V,
        mask: V,
        touch: i32,
    }

    /// A block's [`Shape`] from its geometry after [`reach`] and the velocities and spins of
    /// its particles `i`, `j`: `n = d (1 / |d|)`, the overlap `r_i + r_j - |d|` and eq. 7's
    /// relative velocity, as [`super::contact`] computes them.
    #[inline(always)]
    unsafe fn shape(c: &Ctx, (i, j): ([usize; 4], [usize; 4]), g: &Apart) -> Shape {
        let wi = one_of(c.omega, i);
        let wj = one_of(c.omega, j);
        let (vxi, vyi) = pair_of(c.vel, i);
        let (vxj, vyj) = pair_of(c.vel, j);
        let nx = _mm256_mul_pd(g.dx, g.inv);
        let ny = _mm256_mul_pd(g.dy, g.inv);
        let w = _mm256_add_pd(_mm256_mul_pd(wi, g.ri), _mm256_mul_pd(wj, g.rj));
        // ang_cross(w, n) = (-w n_y, w n_x); a - (-w) n_y is exactly a + w n_y.
        let vrx = _mm256_add_pd(_mm256_sub_pd(vxi, vxj), _mm256_mul_pd(w, ny));
        let vry = _mm256_sub_pd(_mm256_sub_pd(vyi, vyj), _mm256_mul_pd(w, nx));
        Shape {
            nx,
            ny,
            overlap: _mm256_sub_pd(g.sum, g.dist),
            vn: _mm256_add_pd(_mm256_mul_pd(vrx, nx), _mm256_mul_pd(vry, ny)),
            vt: _mm256_sub_pd(_mm256_mul_pd(nx, vry), _mm256_mul_pd(ny, vrx)),
            ri: g.ri,
            rj: g.rj,
            mask: g.mask,
            touch: g.touch,
        }
    }

    /// The geometry of the pairs of first particles `i` and second particles `j`.
    #[inline(always)]
    unsafe fn geometry(c: &Ctx, i: [usize; 4], j: [usize; 4]) -> Apart {
        let (xi, yi) = pair_of(c.pos, i);
        let (xj, yj) = pair_of(c.pos, j);
        let ri = one_of(c.radius, i);
        let rj = one_of(c.radius, j);
        let dx = _mm256_sub_pd(xi, xj);
        let dy = _mm256_sub_pd(yi, yj);
        let sum = _mm256_add_pd(ri, rj);
        let d2 = _mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy));
        let mask = _mm256_cmp_pd::<_CMP_LT_OQ>(d2, _mm256_mul_pd(sum, sum));
        Apart {
            dx,
            dy,
            d2,
            sum,
            ri,
            rj,
            mask,
            touch: _mm256_movemask_pd(mask),
            dist: _mm256_setzero_pd(),
            inv: _mm256_setzero_pd(),
        }
    }

    /// Which pairs of first particles `i` and second particles `j` touch (a lane mask), given
    /// their `reach2` (m^2): the comparison of [`geometry`] without the radii's loads.
    #[inline(always)]
    unsafe fn far_test(c: &Ctx, i: [usize; 4], j: [usize; 4], reach2: V) -> V {
        let (xi, yi) = pair_of(c.pos, i);
        let (xj, yj) = pair_of(c.pos, j);
        let dx = _mm256_sub_pd(xi, xj);
        let dy = _mm256_sub_pd(yi, yj);
        let d2 = _mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy));
        _mm256_cmp_pd::<_CMP_LT_OQ>(d2, reach2)
    }

    /// A block's contact forces, [`lanes`]'s arithmetic (that of [`super::contact`]) on four
    /// lanes, from its [`Shape`], dashpot coefficients `e` (N s/m) and springs `s_old` (m): per
    /// lane the force on the first particle (N), the torque per unit radius (N) and the new
    /// spring (m), zero where the pair does not touch.
    #[inline(always)]
    unsafe fn forces(c: &Ctx, g: &Shape, e: V, s_old: V) -> (V, V, V, V) {
        let (nx, ny, overlap, vn, vt) = (g.nx, g.ny, g.overlap, g.vn, g.vt);
        let fnn = _mm256_sub_pd(_mm256_mul_pd(c.kn, overlap), _mm256_mul_pd(e, vn));
        let (ft, s_new) = if c.friction {
            let s = _mm256_add_pd(s_old, _mm256_mul_pd(vt, c.dt));
            let trial = _mm256_mul_pd(neg(s), c.ks);
            let cap = _mm256_mul_pd(c.mu, abs(fnn));
            // The clamp of [`lanes`]: max / min keep their second operand when equal (or
            // either is NaN), as `tangent_cap`'s selects keep `trial`.
            let cl = _mm256_min_pd(cap, _mm256_max_pd(neg(cap), trial));
            let slip = _mm256_cmp_pd::<_CMP_GT_OQ>(abs(trial), cap);
            (
                cl,
                _mm256_blendv_pd(s, _mm256_mul_pd(neg(cl), c.ks_inv), slip),
            )
        } else {
            (_mm256_setzero_pd(), s_old)
        };
        // F = n F_n + t F_t with t = (-n_y, n_x); torque per unit radius -F_t.
        let fx = _mm256_sub_pd(_mm256_mul_pd(nx, fnn), _mm256_mul_pd(ny, ft));
        let fy = _mm256_add_pd(_mm256_mul_pd(ny, fnn), _mm256_mul_pd(nx, ft));
        let m = g.mask;
        (
            _mm256_and_pd(m, fx),
            _mm256_and_pd(m, fy),
            _mm256_and_pd(m, neg(ft)),
            _mm256_and_pd(m, s_new),
        )
    }

    /// The four records (x_l, y_l, z_l, 0) of the lane vectors x, y, z, stored to `out`.
    #[inline(always)]
    unsafe fn records(x: V, y: V, z: V, out: &mut [[f64; 4]; 4]) {
        let zero = _mm256_setzero_pd();
        let (a, b) = (_mm256_unpacklo_pd(x, y), _mm256_unpackhi_pd(x, y));
        let (cz, dz) = (_mm256_unpacklo_pd(z, zero), _mm256_unpackhi_pd(z, zero));
        _mm256_store_pd(out[0].as_mut_ptr(), _mm256_permute2f128_pd::<0x20>(a, cz));
        _mm256_store_pd(out[1].as_mut_ptr(), _mm256_permute2f128_pd::<0x20>(b, dz));
        _mm256_store_pd(out[2].as_mut_ptr(), _mm256_permute2f128_pd::<0x31>(a, cz));
        _mm256_store_pd(out[3].as_mut_ptr(), _mm256_permute2f128_pd::<0x31>(b, dz));
    }

    /// A block's records into `p` (-f as f with the sign bit flipped: acc + (-f) is acc - f
    /// exactly).
    #[inline(always)]
    unsafe fn fill(p: &mut Pending, (fx, fy, tq): (V, V, V), g: &Shape) {
        let (ti, tj) = (_mm256_mul_pd(tq, g.ri), _mm256_mul_pd(tq, g.rj));
        records(fx, fy, ti, &mut p.to_first);
        records(neg(fx), neg(fy), tj, &mut p.to_second);
        p.touch = g.touch;
    }

    /// Adds a block's pairs to the sums, in list order, one 32-byte addition per particle and
    /// pair (as [`add_pair`]); lane `l` is pair `pair(l)`; lanes that do not touch add exact
    /// zeros (see [`lanes`]).
    ///
    /// # Safety
    /// See [`PairKernel`]; every slot of the block minus `s0` indexes `acc`.
    #[inline(always)]
    unsafe fn add_lanes(
        p: &Pending,
        pair: impl Fn(usize) -> usize,
        (first, second): (&[u32], &[u32]),
        acc: *mut PairSum,
        s0: usize,
    ) {
        if p.touch == 0 {
            return;
        }
        for l in 0..4 {
            let k = pair(l);
            let i = *first.get_unchecked(k) as usize;
            let j = *second.get_unchecked(k) as usize;
            let a = acc.add(i - s0) as *mut f64;
            let add = _mm256_load_pd(p.to_first[l].as_ptr());
            _mm256_store_pd(a, _mm256_add_pd(_mm256_load_pd(a), add));
            let b = acc.add(j - s0) as *mut f64;
            let add = _mm256_load_pd(p.to_second[l].as_ptr());
            _mm256_store_pd(b, _mm256_add_pd(_mm256_load_pd(b), add));
        }
    }

    /// The slots of pairs `k(0..4)`.
    #[inline(always)]
    unsafe fn slots(list: &[u32], k: impl Fn(usize) -> usize) -> [usize; 4] {
        std::array::from_fn(|l| *list.get_unchecked(k(l)) as usize)
    }

    /// Four pairs at a time, as [`lanes`]'s kernel takes eight: the near pairs in runs of
    /// blocks, each run in two passes (the blocks' shapes, then their forces and sums, the
    /// previous block's sums added after this block's arithmetic), the far pairs tested and
    /// their touching ones collected, in list order, into blocks of four; the tail through the
    /// scalar code. The same values as the generic kernel (tested).
    ///
    /// # Safety
    /// See [`PairKernel`]; the CPU must have AVX2.
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn kernel(
        inp: &PairInput,
        first: &[u32],
        second: &[u32],
        eta: &[Real],
        out: PairOutput,
        far_from: usize,
    ) {
        let len = check_lengths(first, second, eta, &out);
        let (acc, s0) = (out.acc, out.slot0);
        let (spring, mut force) = (out.spring, out.force);
        let law = inp.law;
        // SAFETY: all slots were checked by the caller; block loads stay below `len`, and the
        // collected pair indices are below `len`.
        unsafe {
            let c = Ctx {
                kn: _mm256_set1_pd(law.kn),
                ks: _mm256_set1_pd(law.ks),
                mu: _mm256_set1_pd(law.mu),
                dt: _mm256_set1_pd(inp.dt),
                ks_inv: _mm256_set1_pd(1.0 / law.ks),
                friction: law.has_friction(),
                pos: inp.pos.as_ptr() as *const f64,
                vel: inp.vel.as_ptr() as *const f64,
                omega: inp.omega.as_ptr(),
                radius: inp.radius.as_ptr(),
            };
            let mut pending = Pending {
                to_first: [[0.0; 4]; 4],
                to_second: [[0.0; 4]; 4],
                k: 0,
                touch: 0,
            };
            let list = (first, second);
            let ap = acc.as_mut_ptr();
            let sp = spring.as_mut_ptr();
            let keep = |force: &mut Option<&mut [Vector]>, k: [usize; 4], fx: V, fy: V| {
                if let Some(force) = force.as_mut() {
                    let (mut x, mut y) = ([0.0; 4], [0.0; 4]);
                    _mm256_storeu_pd(x.as_mut_ptr(), fx);
                    _mm256_storeu_pd(y.as_mut_ptr(), fy);
                    for l in 0..4 {
                        force[k[l]] = Vector::new(x[l], y[l]);
                    }
                }
            };
            let near_end = far_from.min(len) / 4 * 4;
            let mut k = 0;
            // The near pairs, in runs of up to `RUN` blocks with a touching pair, in two
            // passes: first each block's shape (positions, radii, velocities and spins loaded;
            // its square roots and divisions, whose long latency the independent blocks
            // overlap; blocks without a touching pair have their springs zeroed), then the
            // blocks' forces and sums (the previous block's sums added after this block's
            // arithmetic: software pipelining, the sums keep their order). Two lean loops
            // instead of one that held the next block's geometry across this block's forces:
            // pair + wall contacts 120-122 -> 112-116 us on 1 thread (Zen 2; runs of 4 to 32
            // blocks alike, 64 slower).
            const RUN: usize = 16;
            let mut shapes = [Shape {
                nx: _mm256_setzero_pd(),
                ny: _mm256_setzero_pd(),
                overlap: _mm256_setzero_pd(),
                vn: _mm256_setzero_pd(),
                vt: _mm256_setzero_pd(),
                ri: _mm256_setzero_pd(),
                rj: _mm256_setzero_pd(),
                mask: _mm256_setzero_pd(),
                touch: 0,
            }; RUN];
            let mut starts = [0usize; RUN];
            while k < near_end {
                let mut got = 0;
                while got < RUN && k < near_end {
                    let b = k;
                    k += 4;
                    let (i, j) = (slots(first, |l| b + l), slots(second, |l| b + l));
                    let mut g = geometry(&c, i, j);
                    if g.touch == 0 {
                        std::slice::from_raw_parts_mut(sp.add(b), 4).fill(TANGENT_ZERO);
                        if let Some(force) = force.as_mut() {
                            force[b..b + 4].fill(Vector::zeros());
                        }
                        continue;
                    }
                    reach(&mut g);
                    *shapes.get_unchecked_mut(got) = shape(&c, (i, j), &g);
                    *starts.get_unchecked_mut(got) = b;
                    got += 1;
                }
                for (g, &b) in shapes[..got].iter().zip(&starts[..got]) {
                    let e = _mm256_loadu_pd(eta.as_ptr().add(b));
                    let s_old = _mm256_loadu_pd(sp.add(b));
                    let (fx, fy, tq, s_new) = forces(&c, g, e, s_old);
                    _mm256_storeu_pd(sp.add(b), s_new);
                    keep(&mut force, std::array::from_fn(|l| b + l), fx, fy);
                    add_lanes(&pending, |l| pending.k + l, list, ap, s0);
                    fill(&mut pending, (fx, fy, tq), g);
                    pending.k = b;
                }
            }
            // The far pairs: each block tested, its touching pairs collected (in list order,
            // in a ring of 8) and computed four at a time; the springs (and forces) of the
            // others are zeroed. The pending block is added before a collected one.
            let mut got = [0usize; 8];
            let (mut head, mut n_got) = (0usize, 0usize);
            let with_reach2 = inp.reach2.len() == len;
            while k + 4 <= len {
                let (i, j) = (slots(first, |l| k + l), slots(second, |l| k + l));
                let mask = if with_reach2 {
                    far_test(&c, i, j, _mm256_loadu_pd(inp.reach2.as_ptr().add(k)))
                } else {
                    geometry(&c, i, j).mask
                };
                let touch = _mm256_movemask_pd(mask);
                // The springs of the pairs that do not touch zeroed, the others kept (a select,
                // not a branch per lane).
                _mm256_storeu_pd(sp.add(k), _mm256_and_pd(mask, _mm256_loadu_pd(sp.add(k))));
                if let Some(force) = force.as_mut() {
                    // (The touching ones are written when they are computed.)
                    force[k..k + 4].fill(Vector::zeros());
                }
                let mut t = touch;
                while t != 0 {
                    got[(head + n_got) % 8] = k + t.trailing_zeros() as usize;
                    (n_got, t) = (n_got + 1, t & (t - 1));
                }
                k += 4;
                if n_got < 4 {
                    continue;
                }
                let idx: [usize; 4] = std::array::from_fn(|l| got[(head + l) % 8]);
                (head, n_got) = ((head + 4) % 8, n_got - 4);
                let (i, j) = (slots(first, |l| idx[l]), slots(second, |l| idx[l]));
                let mut g = geometry(&c, i, j);
                reach(&mut g);
                let g = shape(&c, (i, j), &g);
                let e = one_of(eta.as_ptr(), idx);
                let s_old = one_of(sp, idx);
                let (fx, fy, tq, s_new) = forces(&c, &g, e, s_old);
                let mut s = [0.0; 4];
                _mm256_storeu_pd(s.as_mut_ptr(), s_new);
                for l in 0..4 {
                    *sp.add(idx[l]) = s[l];
                }
                keep(&mut force, idx, fx, fy);
                add_lanes(&pending, |l| pending.k + l, list, ap, s0);
                fill(&mut pending, (fx, fy, tq), &g);
                add_lanes(&pending, |l| idx[l], list, ap, s0);
                pending.touch = 0;
            }
            add_lanes(&pending, |l| pending.k + l, list, ap, s0);
            // Left: the collected pairs short of a block, then the tail, in list order.
            for l in 0..n_got {
                let kc = got[(head + l) % 8];
                one_pair(inp, first, second, eta, kc, spring, &mut force, acc, s0);
            }
            for k in k..len {
                one_pair(inp, first, second, eta, k, spring, &mut force, acc, s0);
            }
        }
    }
}

/// The kernel this CPU runs best (detected once), or the one `SILOFLOW_SIMD` names.
pub(crate) fn for_this_cpu() -> PairKernel {
    static K: std::sync::OnceLock<PairKernel> = std::sync::OnceLock::new();
    *K.get_or_init(|| named(&std::env::var("SILOFLOW_SIMD").unwrap_or_default()))
}

/// A kernel by name: "off" (generic, baseline instructions), "avx512-generic" (generic,
/// compiled for AVX-512), "avx512" (eight explicit lanes, 2-D), "avx2-generic" (generic,
/// compiled for AVX2), "avx2" (four explicit lanes, 2-D), or anything else for the best this
/// CPU and build have (AVX-512, else AVX2, else baseline). A name the CPU cannot run falls back
/// to "off".
pub(crate) fn named(name: &str) -> PairKernel {
    #[cfg(target_arch = "x86_64")]
    {
        if !std::arch::is_x86_feature_detected!("avx512f") {
            if !std::arch::is_x86_feature_detected!("avx2") {
                return generic;
            }
            // SAFETY (below): the CPU has AVX2.
            let gen2: PairKernel = generic_avx2;
            #[cfg(not(dim3))]
            let best: PairKernel = lanes4::kernel;
            #[cfg(dim3)]
            let best: PairKernel = gen2;
            return match name {
                "off" | "avx512-generic" | "avx512" => generic,
                "avx2-generic" => gen2,
                _ => best,
            };
        }
        // SAFETY (below): the CPU has AVX-512F.
        let gen512: PairKernel = generic_avx512;
        #[cfg(not(dim3))]
        let best: PairKernel = lanes::kernel;
        #[cfg(dim3)]
        let best: PairKernel = gen512;
        // SAFETY (below): a CPU with AVX-512F has AVX2 (checked all the same).
        let avx2 = std::arch::is_x86_feature_detected!("avx2");
        match name {
            "off" => generic,
            "avx512-generic" => gen512,
            #[cfg(not(dim3))]
            "avx2" if avx2 => lanes4::kernel,
            "avx2-generic" if avx2 => generic_avx2,
            "avx2" | "avx2-generic" => generic,
            _ => best,
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let _ = name;
        generic
    }
}

#[cfg(all(test, not(dim3)))]
pub(crate) mod tests {
    use super::*;
    use crate::contact::Damping;
    use crate::engine::particles::{MassModel, ParticleInit, Particles};
    use crate::pairs::grid::NeighbourList;

    /// A jammed random pile with random spins and springs large enough to slip (also the
    /// world's tests' pile).
    pub(crate) fn pile() -> (Particles, NeighbourList) {
        let mut p = Particles::default();
        let mut rng = crate::math::rng::Rng::new(3);
        for i in 0..40 {
            for j in 0..40 {
                let r = if (i + j) % 3 == 0 { 0.00375 } else { 0.003 };
                let jitter = Vector::new(rng.uniform() - 0.5, rng.uniform() - 0.5) * 1e-3;
                p.push(
                    &ParticleInit {
                        radius: r,
                        pos: Vector::new(i as Real, j as Real) * 0.0066 + jitter,
                        vel: Vector::new(rng.uniform() - 0.5, rng.uniform() - 0.5),
                        omega: (rng.uniform() - 0.5) * 100.0,
                        class: 0,
                    },
                    1033.0,
                    MassModel::Sphere,
                );
            }
        }
        let mut nl = NeighbourList::new(0.0018);
        nl.save_history(&p);
        nl.build(&mut p);
        (p, nl)
    }

    type Out = (Vec<Tangent>, Vec<Vector>, Vec<PairSum>);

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
        let mut spring: Vec<Tangent> = (0..m).map(|k| (k as Real * 0.37).sin() * 1e-4).collect();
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
            for (a, b, s, f) in [(0, h, s1, f1), (h, m, s2, f2)] {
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
                            force: keep.then_some(f),
                            acc: &mut acc,
                            slot0: 0,
                        },
                        far_from(b - a),
                    )
                };
            }
        }
        (spring, force, acc)
    }

    #[test]
    fn lanes_agree_with_the_generic_kernel() {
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
        for (p, nl, mu) in [
            (&p, &resumed, 0.33),
            (&p, &built, 0.33),
            (&p, &built, 0.0),
            (&p, &reversed, 0.33),
            (&p, &scrambled, 0.33),
            (&pressed, &built, 0.33),
        ] {
            let law = ContactLaw {
                kn: 2.8322e4,
                ks: 2.574e4,
                mu,
                damping: Damping::Gamma(8250.0),
            };
            let plain = run(named("off"), (p, nl), law, |len| len, true);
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
                    mu > 0.0 && (plain.0[k] * law.ks).abs() >= 0.999 * mu * fnn / (1.0 + mu)
                })
                .count();
            assert!(
                mu == 0.0 || short || slipping > 10,
                "only {slipping} contacts near the cap"
            );
            // Where the far pairs begin is a hint for the lane kernel: every pair collected
            // (0), a third, none (the whole list, or more).
            let fars: [fn(usize) -> usize; 4] = [|_| 0, |len| len / 3, |len| len, |_| usize::MAX];
            for name in ["avx512-generic", "avx512", "avx2-generic", "avx2", "best"] {
                for (f, far) in fars.iter().enumerate() {
                    assert!(
                        run(named(name), (p, nl), law, *far, true) == plain,
                        "kernel {name}, mu {mu}, far start {f}"
                    );
                }
                // Without the kept forces: the same springs and sums.
                let (spring, _, acc) = run(named(name), (p, nl), law, |len| len / 3, false);
                assert!(
                    spring == plain.0 && acc == plain.2,
                    "kernel {name}, mu {mu}"
                );
            }
        }
    }
}
