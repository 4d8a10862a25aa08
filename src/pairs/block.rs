//! A block of pairs, one per lane: what the pair kernel loads of them, their contact (the
//! law of [`crate::contact::force`]) and the records it adds to the particles' sums. Written
//! once over [`Lane`]s, for the kernel's scalar path (width 1) and its SIMD paths.

use super::kernel::{PairInput, PairSum};
use crate::contact::{force, Kinematics, LawLanes, Rolling};
use crate::math::lanes::Lane;
use crate::math::{
    l_ang_add, l_ang_cross, l_ang_keep, l_ang_scale, l_ang_sub, l_gather_ang, l_sum_columns,
    l_tangent_keep, l_tangent_torque, AngVector, LAng, LTangent, LVector, Real, Vector, SUM_GROUPS,
};

/// What every block reads: the contact law in lanes, and the particle arrays.
pub(crate) struct Ctx<L> {
    /// The particle-particle law.
    pub(crate) law: LawLanes<L>,
    /// Positions (m), velocities (m/s), spins (rad/s), radii (m).
    pub(crate) pos: *const Vector,
    pub(crate) vel: *const Vector,
    pub(crate) omega: *const AngVector,
    pub(crate) radius: *const Real,
}

impl<L: Lane> Ctx<L> {
    /// The context of the kernel's input.
    #[inline(always)]
    pub(crate) fn new(inp: &PairInput) -> Self {
        Ctx {
            law: LawLanes::new(&inp.law, inp.dt),
            pos: inp.pos.as_ptr(),
            vel: inp.vel.as_ptr(),
            omega: inp.omega.as_ptr(),
            radius: inp.radius.as_ptr(),
        }
    }
}

/// A block's geometry: the centres' separations (m), their squared lengths (m^2), the radii
/// (m) and their sums (m), and which pairs touch (a mask and its bits).
#[derive(Clone, Copy)]
pub(crate) struct Geometry<L: Lane> {
    pub(crate) d: LVector<L>,
    pub(crate) d2: L,
    pub(crate) sum: L,
    pub(crate) ri: L,
    pub(crate) rj: L,
    pub(crate) mask: L::Mask,
    pub(crate) touch: u32,
}

/// The geometry of the pairs of first particles `i` and second particles `j`: eq. 5, a pair
/// touches where `|x_i - x_j|^2 < (r_i + r_j)^2`.
///
/// # Safety
/// The slots must index the particle arrays.
#[inline(always)]
pub(crate) unsafe fn geometry<L: Lane>(c: &Ctx<L>, i: &L::Idx, j: &L::Idx) -> Geometry<L> {
    let d = LVector::<L>::gather(c.pos, i).minus(&LVector::gather(c.pos, j));
    let (ri, rj) = (L::gather(c.radius, i), L::gather(c.radius, j));
    let sum = ri + rj;
    let d2 = d.dot(&d);
    let mask = d2.lt(sum * sum);
    Geometry {
        d,
        d2,
        sum,
        ri,
        rj,
        mask,
        touch: L::bits(mask),
    }
}

/// Which pairs of first particles `i` and second particles `j` touch, given their `reach2`
/// (m^2, [`super::kernel::reach2`]): the comparison of [`geometry`] without the radii's loads.
///
/// # Safety
/// As [`geometry`].
#[inline(always)]
pub(crate) unsafe fn far_test<L: Lane>(c: &Ctx<L>, i: &L::Idx, j: &L::Idx, reach2: L) -> L::Mask {
    let d = LVector::<L>::gather(c.pos, i).minus(&LVector::gather(c.pos, j));
    d.dot(&d).lt(reach2)
}

/// What a block's forces need of its pairs: their contact kinematics, radii (m) and which
/// touch.
#[derive(Clone, Copy)]
pub(crate) struct Shape<L: Lane> {
    pub(crate) k: Kinematics<L>,
    pub(crate) ri: L,
    pub(crate) rj: L,
    pub(crate) mask: L::Mask,
    pub(crate) touch: u32,
}

/// A block's [`Shape`] from its geometry and the velocities and spins of its particles `i`,
/// `j`: the unit normal `n = d (1 / |d|)`, the overlap `r_i + r_j - |d|` (eq. 5) and eq. 7's
/// relative velocity of the contact points, `v_i + w_i x (-n r_i) - (v_j + w_j x (n r_j))`, that
/// is `(v_i - v_j) - (r_i w_i + r_j w_j) x n`.
///
/// # Safety
/// As [`geometry`].
#[inline(always)]
pub(crate) unsafe fn shape<L: Lane>(
    c: &Ctx<L>,
    (i, j): (&L::Idx, &L::Idx),
    g: &Geometry<L>,
) -> Shape<L> {
    let dist = g.d2.sqrt();
    let inv = L::splat(1.0) / dist;
    let n = g.d.scale(inv);
    let (wi, wj): (LAng<L>, LAng<L>) = (l_gather_ang(c.omega, i), l_gather_ang(c.omega, j));
    let w = l_ang_add(l_ang_scale(wi, g.ri), l_ang_scale(wj, g.rj));
    let v = LVector::gather(c.vel, i).minus(&LVector::gather(c.vel, j));
    let v_rel = v.minus(&l_ang_cross(w, &n));
    Shape {
        k: Kinematics::new(n, g.sum - dist, &v_rel),
        ri: g.ri,
        rj: g.rj,
        mask: g.mask,
        touch: g.touch,
    }
}

/// What the rolling sub-model needs of a block ([`Rolling`]): its particles' relative spin
/// `omega_i - omega_j` (rad/s), rolling radii `r_i r_j / (r_i + r_j)` (m) and rolling springs
/// `torque` (N m).
///
/// # Safety
/// As [`geometry`].
#[inline(always)]
pub(crate) unsafe fn rolling<L: Lane>(
    c: &Ctx<L>,
    (i, j): (&L::Idx, &L::Idx),
    g: &Shape<L>,
    torque: LAng<L>,
) -> Rolling<L> {
    let (wi, wj): (LAng<L>, LAng<L>) = (l_gather_ang(c.omega, i), l_gather_ang(c.omega, j));
    Rolling {
        w_rel: l_ang_sub(wi, wj),
        radius: g.ri * g.rj / (g.ri + g.rj),
        torque,
    }
}

/// A block's contact forces from its [`Shape`], dashpot coefficients `e` (N s/m), springs (m)
/// and, with rolling resistance, its [`rolling`] inputs: per lane the force on the first
/// particle (N), the torque per unit radius (N), the new spring (m) and the rolling torque on
/// the first particle (N m; zero without `roll`), all zero where the pair does not touch (a
/// pair that does not touch forgets its springs, eq. 5).
#[inline(always)]
pub(crate) fn forces<L: Lane>(
    c: &Ctx<L>,
    g: &Shape<L>,
    e: L,
    spring: LTangent<L>,
    roll: Option<&Rolling<L>>,
) -> (LVector<L>, LAng<L>, LTangent<L>, LAng<L>) {
    let f = force(&c.law, &g.k, e, spring, roll);
    // M = R F_s (paper, after eq. 18): the same torque per unit radius on both.
    let tq = l_tangent_torque(f.ft, &g.k.n);
    (
        f.force.keep(g.mask),
        l_ang_keep(g.mask, tq),
        l_tangent_keep(g.mask, f.spring),
        l_ang_keep(g.mask, f.roll),
    )
}

/// A block of pairs whose forces are computed but not yet summed: per lane its [`PairSum`]
/// records for the first particle, (f, t_i), and for the second, (-f, t_j), as rows of four
/// reals, and which of its pairs touch.
pub(crate) struct Pending {
    pub(crate) to_first: [[[Real; 4]; 8]; SUM_GROUPS],
    pub(crate) to_second: [[[Real; 4]; 8]; SUM_GROUPS],
    /// First pair of the block (its lanes are the pairs that follow).
    pub(crate) k: usize,
    pub(crate) touch: u32,
}

impl Pending {
    /// No block pending.
    pub(crate) fn new() -> Self {
        Pending {
            to_first: [[[0.0; 4]; 8]; SUM_GROUPS],
            to_second: [[[0.0; 4]; 8]; SUM_GROUPS],
            k: 0,
            touch: 0,
        }
    }

    /// A block's records from its forces `f`, torques per unit radius `tq` and, with rolling
    /// resistance, rolling torques `roll` on the first particles (-f with its sign bits
    /// flipped: acc + (-f) is acc - f exactly; the second particles take -roll).
    #[inline(always)]
    pub(crate) fn fill<L: Lane>(
        &mut self,
        f: &LVector<L>,
        tq: LAng<L>,
        roll: Option<LAng<L>>,
        g: &Shape<L>,
    ) {
        let (mut ti, mut tj) = (l_ang_scale(tq, g.ri), l_ang_scale(tq, g.rj));
        if let Some(m) = roll {
            (ti, tj) = (l_ang_add(ti, m), l_ang_sub(tj, m));
        }
        let first = l_sum_columns(f, ti);
        let second = l_sum_columns(&f.neg(), tj);
        for q in 0..SUM_GROUPS {
            L::rows4(first[q], &mut self.to_first[q]);
            L::rows4(second[q], &mut self.to_second[q]);
        }
        self.touch = g.touch;
    }

    /// Adds the block's pairs to the sums, in list order, the first particle's then the
    /// second's record of each pair (the same additions, component by component, for any lane
    /// width); lane `l` is pair `pair(l)`. Lanes that do not touch carry exact zeros, so they
    /// are added too rather than tested: which pairs of a block touch is data-dependent, and a
    /// per-lane branch mispredicted. (A sum starts at +0 and can never become -0, so adding a
    /// zero of either sign leaves it as it is.)
    ///
    /// # Safety
    /// Every slot of the block minus `s0` must index `acc`.
    #[inline(always)]
    pub(crate) unsafe fn add<L: Lane>(
        &self,
        pair: impl Fn(usize) -> usize,
        (first, second): (&[u32], &[u32]),
        acc: *mut PairSum,
        s0: usize,
    ) {
        if self.touch == 0 {
            return;
        }
        for l in 0..L::WIDTH {
            // (The slots are read from the list, not from a vector stored with the block: a
            // narrow load of a wide store still in flight waits for it.)
            let k = pair(l);
            let i = *first.get_unchecked(k) as usize;
            let j = *second.get_unchecked(k) as usize;
            let a = acc.add(i - s0) as *mut Real;
            let b = acc.add(j - s0) as *mut Real;
            for q in 0..SUM_GROUPS {
                L::add4(a.add(4 * q), &self.to_first[q][l]);
            }
            for q in 0..SUM_GROUPS {
                L::add4(b.add(4 * q), &self.to_second[q][l]);
            }
        }
    }
}
