//! The 3-D aliases: positions, angular quantities and tangential springs as 3-vectors.

use super::lanes::Lane;
use super::Real;
/// Spatial dimension of this build.
pub const DIM: usize = 3;
/// A position, velocity or force vector.
pub type Vector = nalgebra::Vector3<Real>;
/// An angular quantity (rotation vector, angular velocity, torque).
pub type AngVector = nalgebra::Vector3<Real>;
/// An orientation: a unit quaternion.
pub type Rotation = nalgebra::UnitQuaternion<Real>;

/// The orientation `q` turned by the angular velocity `w` (rad/s, in the world frame) held for
/// `dt` (s): the exponential map, the exact rotation by |w| dt about w / |w|, applied after `q`
/// (renormalised, so a long run keeps a unit quaternion).
///
/// The turn is the quaternion (cos(theta/2), sin(theta/2) u) for the angle theta = |w| dt
/// about u = w / |w|; below theta = 0.01 rad (a step's turn) its cosine and sin(theta/2)/theta
/// are their Taylor series to (theta/2)^6, whose next terms are below 1e-23 of them: the same
/// rotation to rounding, without the sine, cosine and square root of every particle's step.
#[inline(always)]
pub fn rotate_by(q: &Rotation, w: AngVector, dt: Real) -> Rotation {
    let v = w * dt;
    let t2 = v.norm_squared();
    let (c, s) = if takes_series(t2) {
        half_turn_series(t2)
    } else {
        exact_half_turn(t2)
    };
    turned_by(q, &v, c, s)
}

/// Below this theta^2 (rad^2) [`rotate_by`] takes its series.
const SERIES_T2: Real = 1e-4;

/// Whether the turn of theta^2 = `t2` is taken by its series (false for a NaN, which the
/// exact turn then carries: every caller asks this one question).
#[inline(always)]
fn takes_series(t2: Real) -> bool {
    t2 < SERIES_T2
}

/// cos(theta/2) and sin(theta/2)/theta for theta^2 = `t2` below [`SERIES_T2`]: their Taylor
/// series in h = theta^2 / 4 (see [`rotate_by`]).
#[inline(always)]
fn half_turn_series(t2: Real) -> (Real, Real) {
    let h = 0.25 * t2;
    (
        1.0 - h * (0.5 - h * (1.0 / 24.0 - h / 720.0)),
        0.5 * (1.0 - h * (1.0 / 6.0 - h * (1.0 / 120.0 - h / 5040.0))),
    )
}

/// `q` turned by the quaternion (c, s v): the Hamilton product (c, s v) q, renormalised.
#[inline(always)]
fn turned_by(q: &Rotation, v: &AngVector, c: Real, s: Real) -> Rotation {
    // The Hamilton product (c, s v) q, written out.
    let (a, b) = (
        q.quaternion(),
        nalgebra::Vector3::new(v.x * s, v.y * s, v.z * s),
    );
    let (qw, qv) = (a.w, a.imag());
    let w = c * qw - b.dot(&qv);
    let u = qv * c + b * qw + b.cross(&qv);
    // Back onto the unit sphere: one Newton step of 1 / sqrt(n2) about 1, exact to rounding
    // for the n2 = 1 + O(1e-16) a unit product has.
    let n2 = w * w + u.norm_squared();
    let k = 0.5 * (3.0 - n2);
    Rotation::new_unchecked(nalgebra::Quaternion::new(w * k, u.x * k, u.y * k, u.z * k))
}

/// [`orientation_turned`] for every particle of a run, `rot[k]` by `omega[k]` over `dt`: the
/// same operations on each, in chunks whose series, products and renormalisations are written
/// over the chunk's lanes (which vectorise), the rare exact turn taken lane by lane.
#[inline(always)]
pub fn orientations_turned(rot: &mut [Orientation], omega: &[AngVector], dt: Real) {
    const W: usize = 8;
    let omega = &omega[..rot.len()];
    let mut rc = rot.chunks_exact_mut(W);
    let mut wc = omega.chunks_exact(W);
    for (r, w) in (&mut rc).zip(&mut wc) {
        // (Plain loops: `array::from_fn` is not inlined into a caller compiled for other CPU
        // features.)
        let (mut v, mut t2, mut cs) = ([AngVector::zeros(); W], [0.0; W], [(0.0, 0.0); W]);
        for l in 0..W {
            v[l] = w[l] * dt;
            t2[l] = v[l].norm_squared();
            cs[l] = half_turn_series(t2[l]);
        }
        if !t2.iter().all(|&t| takes_series(t)) {
            for l in 0..W {
                if !takes_series(t2[l]) {
                    cs[l] = exact_half_turn(t2[l]);
                }
            }
        }
        for l in 0..W {
            r[l] = turned_by(&r[l], &v[l], cs[l].0, cs[l].1);
        }
    }
    for (r, w) in rc.into_remainder().iter_mut().zip(wc.remainder()) {
        *r = rotate_by(r, *w, dt);
    }
}

/// cos(theta/2) and sin(theta/2)/theta for theta^2 = `t2`: the turn of [`rotate_by`] above the
/// series' range. Out of line and cold, so that the compiler keeps the branch: inlined, it
/// computed the sine and cosine of every particle's step and then chose the series (the two
/// are pure), a tenth of a 3-D step.
#[cold]
#[inline(never)]
fn exact_half_turn(t2: Real) -> (Real, Real) {
    let t = t2.sqrt();
    ((0.5 * t).cos(), (0.5 * t).sin() / t)
}

/// A particle's orientation as integrated: a unit quaternion (body to world frame).
pub type Orientation = Rotation;

/// Where a particle's body x axis points (unit, world frame): the mark the slice view draws on
/// each bean, so that its spin can be seen.
#[inline(always)]
pub fn body_axis(q: &Orientation) -> Vector {
    q * Vector::x()
}

/// The orientation of a particle as placed: the identity rotation.
#[inline(always)]
pub fn orientation_identity() -> Orientation {
    Rotation::identity()
}

/// The orientation `q` turned by the angular velocity `w` (rad/s, world frame) held for `dt`
/// (s): [`rotate_by`], q <- exp((0, w dt / 2)) q, the exact solution over dt of the quaternion
/// kinematics dq/dt = 1/2 (0, w) q for a constant world-frame w (Allen & Tildesley, Computer
/// Simulation of Liquids, 2nd ed., sec. 3.3.1), renormalised.
#[inline(always)]
pub fn orientation_turned(q: Orientation, w: AngVector, dt: Real) -> Orientation {
    rotate_by(&q, w, dt)
}

/// `w x r`.
#[inline(always)]
pub fn ang_cross(w: AngVector, r: &Vector) -> Vector {
    w.cross(r)
}

/// `r x f`.
#[inline(always)]
pub fn cross(r: &Vector, f: &Vector) -> AngVector {
    r.cross(f)
}

/// The zero angular vector.
#[inline(always)]
pub fn ang_zero() -> AngVector {
    AngVector::zeros()
}

/// Squared norm of an angular vector.
#[inline(always)]
pub fn ang_norm_squared(w: AngVector) -> Real {
    w.norm_squared()
}

/// Builds a vector from a slice of `DIM` components.
pub fn vector_from_slice(s: &[Real]) -> Vector {
    Vector::new(s[0], s[1], s[2])
}

/// The up axis: z (a silo's axis).
pub const UP: usize = 2;

/// The zero vector, as a constant.
pub const ZERO: Vector = Vector::new(0.0, 0.0, 0.0);

/// The point at `x` across and `up` above the origin of the vertical x-z plane, where a
/// 2-D scene's plane lies in 3-D: (x, 0, up).
#[inline]
pub fn in_plane(x: Real, up: Real) -> Vector {
    Vector::new(x, 0.0, up)
}

/// The position of a point for the snapshots (m).
#[inline]
pub fn project(v: &Vector) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

/// Builds an angular vector from three components.
pub fn ang_from_slice(s: &[Real]) -> AngVector {
    AngVector::new(s[0], s[1], s[2])
}

/// Number of components of an angular vector.
pub const ANG_DIM: usize = 3;

/// A tangential contact spring (m) or force (N): a vector in the tangent plane.
pub type Tangent = Vector;

/// The zero tangent, as a constant.
pub const TANGENT_ZERO: Tangent = Vector::new(0.0, 0.0, 0.0);

/// The zero tangent.
#[inline(always)]
pub fn tangent_zero() -> Tangent {
    Vector::zeros()
}

/// Tangential part of `v` for the contact normal `n` (unit): `v - n (v . n)`.
#[inline(always)]
pub fn tangent_of(v: &Vector, n: &Vector) -> Tangent {
    v - n * v.dot(n)
}

/// The stored spring projected into the current tangent plane, its length kept
/// (LAMMPS gran/hooke/history).
#[inline(always)]
pub fn tangent_rotate(s: Tangent, n: &Vector) -> Tangent {
    let len2 = s.norm_squared();
    if len2 == 0.0 {
        return s;
    }
    let proj = s - n * s.dot(n);
    let p2 = proj.norm_squared();
    if p2 > 0.0 {
        proj * (len2 / p2).sqrt()
    } else {
        Vector::zeros()
    }
}

/// The tangent as a vector.
#[inline(always)]
pub fn tangent_vector(s: Tangent, _n: &Vector) -> Vector {
    s
}

/// Squared length of a tangent.
#[inline(always)]
pub fn tangent_norm_squared(s: Tangent) -> Real {
    s.norm_squared()
}

/// The same tangent seen from the other body: the vector flips.
#[inline(always)]
pub fn tangent_reversed(s: Tangent) -> Tangent {
    -s
}

/// The tangent capped at length `cap` (>= 0), and whether the cap applied.
#[inline(always)]
pub fn tangent_cap(ft: Tangent, cap: Real) -> (Tangent, bool) {
    let f2 = ft.norm_squared();
    if f2 > cap * cap {
        (ft * (cap / f2.sqrt()), true)
    } else {
        (ft, false)
    }
}

/// Torque per unit lever length, `(-n) x f_t`.
#[inline(always)]
pub fn tangent_torque(ft: Tangent, n: &Vector) -> AngVector {
    (-n).cross(&ft)
}

// ---------------------------------------------------------------- lanes ----
// The same quantities for several contacts at once (see `super::lanes`): lane l of each
// component is contact l's. The contact law is written against these.

/// A vector of lanes.
#[derive(Clone, Copy, Debug)]
pub struct LVector<L> {
    /// x components.
    pub x: L,
    /// y components.
    pub y: L,
    /// z components.
    pub z: L,
}

/// An angular quantity of lanes: a vector in 3-D.
pub type LAng<L> = LVector<L>;

/// A tangential spring or force of lanes: a vector in the tangent plane in 3-D.
pub type LTangent<L> = LVector<L>;

/// The columns of a [`crate::pairs::kernel::PairSum`] record, in groups of four reals:
/// (f_x, f_y, f_z, t_x) and (t_y, t_z, 0, 0) in 3-D.
pub const SUM_GROUPS: usize = 2;

impl<L: Lane> LVector<L> {
    /// `v` in every lane.
    #[inline(always)]
    pub fn splat(v: &Vector) -> Self {
        LVector {
            x: L::splat(v.x),
            y: L::splat(v.y),
            z: L::splat(v.z),
        }
    }
    /// Zero.
    #[inline(always)]
    pub fn zero() -> Self {
        LVector {
            x: L::zero(),
            y: L::zero(),
            z: L::zero(),
        }
    }
    /// Dot product, `x x' + y y' + z z'` (nalgebra's order).
    #[inline(always)]
    pub fn dot(&self, o: &Self) -> L {
        self.x * o.x + self.y * o.y + self.z * o.z
    }
    /// Cross product.
    #[inline(always)]
    pub fn cross(&self, o: &Self) -> Self {
        LVector {
            x: self.y * o.z - self.z * o.y,
            y: self.z * o.x - self.x * o.z,
            z: self.x * o.y - self.y * o.x,
        }
    }
    /// Each component times `s`.
    #[inline(always)]
    pub fn scale(&self, s: L) -> Self {
        LVector {
            x: self.x * s,
            y: self.y * s,
            z: self.z * s,
        }
    }
    /// Component-wise sum.
    #[inline(always)]
    pub fn plus(&self, o: &Self) -> Self {
        LVector {
            x: self.x + o.x,
            y: self.y + o.y,
            z: self.z + o.z,
        }
    }
    /// Component-wise difference.
    #[inline(always)]
    pub fn minus(&self, o: &Self) -> Self {
        LVector {
            x: self.x - o.x,
            y: self.y - o.y,
            z: self.z - o.z,
        }
    }
    /// The negated vector.
    #[inline(always)]
    pub fn neg(&self) -> Self {
        LVector {
            x: -self.x,
            y: -self.y,
            z: -self.z,
        }
    }
    /// Each component kept where `m`, +0 elsewhere.
    #[inline(always)]
    pub fn keep(&self, m: L::Mask) -> Self {
        LVector {
            x: L::keep(m, self.x),
            y: L::keep(m, self.y),
            z: L::keep(m, self.z),
        }
    }
    /// `m ? a : b`, component by component.
    #[inline(always)]
    pub fn select(m: L::Mask, a: &Self, b: &Self) -> Self {
        LVector {
            x: L::select(m, a.x, b.x),
            y: L::select(m, a.y, b.y),
            z: L::select(m, a.z, b.z),
        }
    }
    /// The vectors of the array `base` at the slots `idx`.
    ///
    /// # Safety
    /// Every slot must index the array.
    #[inline(always)]
    pub unsafe fn gather(base: *const Vector, idx: &L::Idx) -> Self {
        let b = base as *const Real;
        LVector {
            x: L::gather_strided(b, 3, idx),
            y: L::gather_strided(b.add(1), 3, idx),
            z: L::gather_strided(b.add(2), 3, idx),
        }
    }
    /// Stores lane `l` to `base[idx[l]]`.
    ///
    /// # Safety
    /// Every slot must index the array.
    #[inline(always)]
    pub unsafe fn scatter(&self, base: *mut Vector, idx: &L::Idx) {
        let b = base as *mut Real;
        let wide = L::idx(|l| 3 * idx[l]);
        self.x.scatter(b, &wide);
        self.y.scatter(b.add(1), &wide);
        self.z.scatter(b.add(2), &wide);
    }
    /// Lane `l` as a vector, for `l < L::WIDTH`.
    #[inline(always)]
    pub fn lanes(&self) -> [Vector; 8] {
        let (mut x, mut y, mut z) = ([0.0; 8], [0.0; 8], [0.0; 8]);
        // SAFETY: eight reals hold any lane count up to eight.
        unsafe {
            self.x.store(x.as_mut_ptr());
            self.y.store(y.as_mut_ptr());
            self.z.store(z.as_mut_ptr());
        }
        std::array::from_fn(|l| Vector::new(x[l], y[l], z[l]))
    }
}

impl LVector<Real> {
    /// The one-lane vector of `v`.
    #[inline(always)]
    pub fn of(v: &Vector) -> Self {
        LVector {
            x: v.x,
            y: v.y,
            z: v.z,
        }
    }
    /// As a vector.
    #[inline(always)]
    pub fn vector(&self) -> Vector {
        Vector::new(self.x, self.y, self.z)
    }
}

/// `w x r`.
#[inline(always)]
pub fn l_ang_cross<L: Lane>(w: LAng<L>, r: &LVector<L>) -> LVector<L> {
    w.cross(r)
}

/// The angular quantities of the array `base` at the slots `idx`.
///
/// # Safety
/// Every slot must index the array.
#[inline(always)]
pub unsafe fn l_gather_ang<L: Lane>(base: *const AngVector, idx: &L::Idx) -> LAng<L> {
    LVector::gather(base, idx)
}

/// Tangential part of `v` for the unit normals `n`: `v - n (v . n)`.
#[inline(always)]
pub fn l_tangent_of<L: Lane>(v: &LVector<L>, n: &LVector<L>) -> LTangent<L> {
    v.minus(&n.scale(v.dot(n)))
}

/// The stored springs projected into the current tangent planes, their lengths kept (LAMMPS
/// gran/hooke/history); a spring of zero length, or at right angles to its plane, is zero.
#[inline(always)]
pub fn l_tangent_rotate<L: Lane>(s: LTangent<L>, n: &LVector<L>) -> LTangent<L> {
    let len2 = s.dot(&s);
    let proj = s.minus(&n.scale(s.dot(n)));
    let p2 = proj.dot(&proj);
    let ok = p2.gt(L::zero());
    let k = (len2 / p2).sqrt();
    proj.scale(k).keep(ok)
}

/// The tangents as vectors: themselves in 3-D.
#[inline(always)]
pub fn l_tangent_vector<L: Lane>(s: LTangent<L>, _n: &LVector<L>) -> LVector<L> {
    s
}

/// The tangents capped at lengths `cap` (>= 0), and where the cap applied.
#[inline(always)]
pub fn l_tangent_cap<L: Lane>(ft: LTangent<L>, cap: L) -> (LTangent<L>, L::Mask) {
    let f2 = ft.dot(&ft);
    let slip = f2.gt(cap * cap);
    let scaled = ft.scale(cap / f2.sqrt());
    (LVector::select(slip, &scaled, &ft), slip)
}

/// Torques per unit lever length, `(-n) x f_t`.
#[inline(always)]
pub fn l_tangent_torque<L: Lane>(ft: LTangent<L>, n: &LVector<L>) -> LAng<L> {
    n.neg().cross(&ft)
}

/// `m ? a : b` for tangents.
#[inline(always)]
pub fn l_tangent_select<L: Lane>(m: L::Mask, a: LTangent<L>, b: LTangent<L>) -> LTangent<L> {
    LVector::select(m, &a, &b)
}

/// Tangents kept where `m`, zero elsewhere.
#[inline(always)]
pub fn l_tangent_keep<L: Lane>(m: L::Mask, s: LTangent<L>) -> LTangent<L> {
    s.keep(m)
}

/// Angular quantities kept where `m`, zero elsewhere.
#[inline(always)]
pub fn l_ang_keep<L: Lane>(m: L::Mask, a: LAng<L>) -> LAng<L> {
    a.keep(m)
}

/// Angular quantities times `s`.
#[inline(always)]
pub fn l_ang_scale<L: Lane>(a: LAng<L>, s: L) -> LAng<L> {
    a.scale(s)
}

/// The springs of pairs `k .. k + WIDTH` of the array `base`.
///
/// # Safety
/// The pairs must index the array.
#[inline(always)]
pub unsafe fn l_load_tangents<L: Lane>(base: *const Tangent, k: usize) -> LTangent<L> {
    LVector::gather(base, &L::idx(|l| k + l))
}

/// Stores the springs of pairs `k .. k + WIDTH`.
///
/// # Safety
/// As [`l_load_tangents`].
#[inline(always)]
pub unsafe fn l_store_tangents<L: Lane>(s: LTangent<L>, base: *mut Tangent, k: usize) {
    s.scatter(base, &L::idx(|l| k + l))
}

/// The springs of the pairs `idx`.
///
/// # Safety
/// As [`l_load_tangents`].
#[inline(always)]
pub unsafe fn l_gather_tangents<L: Lane>(base: *const Tangent, idx: &L::Idx) -> LTangent<L> {
    LVector::gather(base, idx)
}

/// Stores the springs of the pairs `idx`, in lane order.
///
/// # Safety
/// As [`l_load_tangents`].
#[inline(always)]
pub unsafe fn l_scatter_tangents<L: Lane>(s: LTangent<L>, base: *mut Tangent, idx: &L::Idx) {
    s.scatter(base, idx)
}

/// The sum record columns of a force `f` and a torque `t`, in groups of four.
#[inline(always)]
pub fn l_sum_columns<L: Lane>(f: &LVector<L>, t: LAng<L>) -> [[L; 4]; SUM_GROUPS] {
    [[f.x, f.y, f.z, t.x], [t.y, t.z, L::zero(), L::zero()]]
}

/// One lane's tangent out of a lanes' tangent (the scalar path's spring).
#[inline(always)]
pub fn l_tangent_scalar(s: LTangent<Real>) -> Tangent {
    s.vector()
}

/// A tangent as one lane.
#[inline(always)]
pub fn l_tangent_of_scalar(s: Tangent) -> LTangent<Real> {
    LVector::of(&s)
}

/// One lane's angular quantity out of a lanes' one.
#[inline(always)]
pub fn l_ang_scalar(a: LAng<Real>) -> AngVector {
    a.vector()
}

/// `a + b` for tangents.
#[inline(always)]
pub fn l_tangent_add<L: Lane>(a: LTangent<L>, b: LTangent<L>) -> LTangent<L> {
    a.plus(&b)
}

/// `a k` for tangents.
#[inline(always)]
pub fn l_tangent_scale<L: Lane>(a: LTangent<L>, k: L) -> LTangent<L> {
    a.scale(k)
}

/// `-a` for tangents.
#[inline(always)]
pub fn l_tangent_neg<L: Lane>(a: LTangent<L>) -> LTangent<L> {
    a.neg()
}

/// The zero tangent.
#[inline(always)]
pub fn l_tangent_zero<L: Lane>() -> LTangent<L> {
    LVector::zero()
}

/// `a + b` for angular quantities.
#[inline(always)]
pub fn l_ang_add<L: Lane>(a: LAng<L>, b: LAng<L>) -> LAng<L> {
    a.plus(&b)
}

/// The part of angular quantities `w` that rolls about the unit contact normals `n`: the
/// twisting part along `n` removed, `w - n (w . n)`.
#[inline(always)]
pub fn l_ang_rolling<L: Lane>(w: LAng<L>, n: &LVector<L>) -> LAng<L> {
    w.minus(&n.scale(w.dot(n)))
}

/// Stored rolling torques turned into the current tangent planes of the normals `n`, their
/// lengths kept (as the tangential spring, [`l_tangent_rotate`]; LAMMPS `rolling sds` turns
/// its rolling history the same way), so that no twisting torque builds up as the contact
/// turns.
#[inline(always)]
pub fn l_ang_rotate<L: Lane>(m: LAng<L>, n: &LVector<L>) -> LAng<L> {
    l_tangent_rotate(m, n)
}

/// Angular quantities capped at lengths `cap` (>= 0), scaled down where longer.
#[inline(always)]
pub fn l_ang_cap<L: Lane>(m: LAng<L>, cap: L) -> LAng<L> {
    l_tangent_cap(m, cap).0
}

/// `a - b` for angular quantities.
#[inline(always)]
pub fn l_ang_sub<L: Lane>(a: LAng<L>, b: LAng<L>) -> LAng<L> {
    a.minus(&b)
}

/// The zero angular quantity.
#[inline(always)]
pub fn l_ang_zero<L: Lane>() -> LAng<L> {
    LVector::zero()
}

/// An angular quantity as one lane.
#[inline(always)]
pub fn l_ang_of_scalar(a: AngVector) -> LAng<Real> {
    LVector::of(&a)
}

/// The angular quantities of pairs `k .. k + WIDTH` of the array `base` (a pair's rolling
/// torque).
///
/// # Safety
/// The pairs must index the array.
#[inline(always)]
pub unsafe fn l_load_angs<L: Lane>(base: *const AngVector, k: usize) -> LAng<L> {
    LVector::gather(base, &L::idx(|l| k + l))
}

/// Stores the angular quantities of pairs `k .. k + WIDTH`.
///
/// # Safety
/// As [`l_load_angs`].
#[inline(always)]
pub unsafe fn l_store_angs<L: Lane>(a: LAng<L>, base: *mut AngVector, k: usize) {
    a.scatter(base, &L::idx(|l| k + l))
}

/// Stores the angular quantities of the pairs `idx`, in lane order.
///
/// # Safety
/// As [`l_load_angs`].
#[inline(always)]
pub unsafe fn l_scatter_angs<L: Lane>(a: LAng<L>, base: *mut AngVector, idx: &L::Idx) {
    a.scatter(base, idx)
}
