//! The 2-D aliases: positions in the plane, angular quantities as scalars about z.

use super::lanes::Lane;
use super::Real;
/// Spatial dimension of this build.
pub const DIM: usize = 2;
/// A position, velocity or force vector.
pub type Vector = nalgebra::Vector2<Real>;
/// An angular quantity (rotation, angular velocity, torque): a scalar about z in 2-D.
pub type AngVector = Real;
/// An orientation: a unit complex number (a rotation about z).
pub type Rotation = nalgebra::UnitComplex<Real>;

/// The orientation `q` turned by the angular velocity `w` (rad/s) held for `dt` (s): the exact
/// rotation by the angle w dt about z, applied after `q`.
#[inline(always)]
pub fn rotate_by(q: &Rotation, w: AngVector, dt: Real) -> Rotation {
    Rotation::new(w * dt) * q
}

/// A particle's orientation as integrated (rad): in 2-D the angle about z, the paper's
/// rotation theta (eq. 26 for the angular part), kept as a plain sum so that 2-D runs stay
/// bitwise as they were.
pub type Orientation = Real;

/// Where a particle's body x axis points (unit): (cos theta, sin theta).
#[inline(always)]
pub fn body_axis(q: &Orientation) -> Vector {
    Vector::new(q.cos(), q.sin())
}

/// The orientation of a particle at rest as placed: angle 0 (rad).
#[inline(always)]
pub fn orientation_identity() -> Orientation {
    0.0
}

/// The orientation `q` turned by the angular velocity `w` (rad/s) held for `dt` (s):
/// theta + w dt, exact in 2-D (the rotation about z commutes).
#[inline(always)]
pub fn orientation_turned(q: Orientation, w: AngVector, dt: Real) -> Orientation {
    q + w * dt
}

/// [`orientation_turned`] for every particle of a run, `rot[k]` by `omega[k]` over `dt`.
#[inline(always)]
pub fn orientations_turned(rot: &mut [Orientation], omega: &[AngVector], dt: Real) {
    for (r, w) in rot.iter_mut().zip(omega) {
        *r = orientation_turned(*r, *w, dt);
    }
}

/// `w x r` for an angular velocity `w` (about z) and a vector `r` in the plane.
#[inline(always)]
pub fn ang_cross(w: AngVector, r: &Vector) -> Vector {
    Vector::new(-w * r.y, w * r.x)
}

/// `r x f`, the torque of force `f` applied at lever arm `r`.
#[inline(always)]
pub fn cross(r: &Vector, f: &Vector) -> AngVector {
    r.x * f.y - r.y * f.x
}

/// The zero angular vector.
#[inline(always)]
pub fn ang_zero() -> AngVector {
    0.0
}

/// Squared norm of an angular vector.
#[inline(always)]
pub fn ang_norm_squared(w: AngVector) -> Real {
    w * w
}

/// Builds a vector from a slice of `DIM` components (used by the scenario reader).
pub fn vector_from_slice(s: &[Real]) -> Vector {
    Vector::new(s[0], s[1])
}

/// The up axis: y (the paper's silo stands in the x-y plane).
pub const UP: usize = 1;

/// The zero vector, as a constant.
pub const ZERO: Vector = Vector::new(0.0, 0.0);

/// The point at `x` across and `up` above the origin of the plane the 2-D scenes are
/// drawn in: (x, up).
#[inline]
pub fn in_plane(x: Real, up: Real) -> Vector {
    Vector::new(x, up)
}

/// The position of a point for the snapshots, in 3-D coordinates (m; z = 0).
#[inline]
pub fn project(v: &Vector) -> [f32; 3] {
    [v.x as f32, v.y as f32, 0.0]
}

/// Builds an angular vector from `DIM == 2 ? 1 : 3` components.
pub fn ang_from_slice(s: &[Real]) -> AngVector {
    s[0]
}

/// Number of components of an angular vector.
pub const ANG_DIM: usize = 1;

/// A tangential contact spring (m) or force (N): in 2-D a signed length along the contact
/// tangent `t = perp(n) = (-n_y, n_x)`, so the spring turns with the contact for free.
pub type Tangent = Real;

/// The zero tangent, as a constant.
pub const TANGENT_ZERO: Tangent = 0.0;

/// The zero tangent.
#[inline(always)]
pub fn tangent_zero() -> Tangent {
    0.0
}

/// Tangential part of `v` for the contact normal `n` (unit): `v . perp(n)`.
#[inline(always)]
pub fn tangent_of(v: &Vector, n: &Vector) -> Tangent {
    n.x * v.y - n.y * v.x
}

/// The stored spring turned into the current tangent plane, its length kept. In 2-D the
/// scalar already follows the contact, so this is the identity.
#[inline(always)]
pub fn tangent_rotate(s: Tangent, _n: &Vector) -> Tangent {
    s
}

/// The tangent as a vector for the normal `n` (unit).
#[inline(always)]
pub fn tangent_vector(s: Tangent, n: &Vector) -> Vector {
    Vector::new(-n.y * s, n.x * s)
}

/// Squared length of a tangent.
#[inline(always)]
pub fn tangent_norm_squared(s: Tangent) -> Real {
    s * s
}

/// The same tangent seen from the other body (normal `-n`): in 2-D both the vector and the
/// tangent direction flip, so the scalar is unchanged.
#[inline(always)]
pub fn tangent_reversed(s: Tangent) -> Tangent {
    s
}

/// The tangent capped at length `cap` (>= 0), and whether the cap applied. Written as
/// selects, so that loops over contacts vectorise.
#[inline(always)]
pub fn tangent_cap(ft: Tangent, cap: Real) -> (Tangent, bool) {
    let c = if ft > cap {
        cap
    } else if ft < -cap {
        -cap
    } else {
        ft
    };
    (c, ft.abs() > cap)
}

/// Torque per unit lever length, `(-n) x f_t`, of a tangential force `ft` applied at the
/// contact point `-n R` of the body (multiply by R).
#[inline(always)]
pub fn tangent_torque(ft: Tangent, _n: &Vector) -> AngVector {
    -ft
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
}

/// An angular quantity of lanes: a scalar about z in 2-D.
pub type LAng<L> = L;

/// A tangential spring or force of lanes: a signed length along the contact tangent in 2-D.
pub type LTangent<L> = L;

/// The columns of a [`crate::pairs::kernel::PairSum`] record, in groups of four reals:
/// (f_x, f_y, t, 0) in 2-D.
pub const SUM_GROUPS: usize = 1;

impl<L: Lane> LVector<L> {
    /// `x` in every lane of every component.
    #[inline(always)]
    pub fn splat(v: &Vector) -> Self {
        LVector {
            x: L::splat(v.x),
            y: L::splat(v.y),
        }
    }
    /// Zero.
    #[inline(always)]
    pub fn zero() -> Self {
        LVector {
            x: L::zero(),
            y: L::zero(),
        }
    }
    /// Dot product, `x x' + y y'` (nalgebra's order).
    #[inline(always)]
    pub fn dot(&self, o: &Self) -> L {
        self.x * o.x + self.y * o.y
    }
    /// Each component times `s`.
    #[inline(always)]
    pub fn scale(&self, s: L) -> Self {
        LVector {
            x: self.x * s,
            y: self.y * s,
        }
    }
    /// Component-wise sum.
    #[inline(always)]
    pub fn plus(&self, o: &Self) -> Self {
        LVector {
            x: self.x + o.x,
            y: self.y + o.y,
        }
    }
    /// Component-wise difference.
    #[inline(always)]
    pub fn minus(&self, o: &Self) -> Self {
        LVector {
            x: self.x - o.x,
            y: self.y - o.y,
        }
    }
    /// Each component kept where `m`, +0 elsewhere.
    #[inline(always)]
    pub fn keep(&self, m: L::Mask) -> Self {
        LVector {
            x: L::keep(m, self.x),
            y: L::keep(m, self.y),
        }
    }
    /// The negated vector (sign bits flipped).
    #[inline(always)]
    pub fn neg(&self) -> Self {
        LVector {
            x: -self.x,
            y: -self.y,
        }
    }
    /// The vectors of the array `base` at the slots `idx`.
    ///
    /// # Safety
    /// Every slot must index the array.
    #[inline(always)]
    pub unsafe fn gather(base: *const Vector, idx: &L::Idx) -> Self {
        let (x, y) = L::gather_pairs(base as *const Real, idx);
        LVector { x, y }
    }
    /// Lane `l` as a vector, for `l < L::WIDTH`.
    #[inline(always)]
    pub fn lanes(&self) -> [Vector; 8] {
        let (mut x, mut y) = ([0.0; 8], [0.0; 8]);
        // SAFETY: eight reals hold any lane count up to eight.
        unsafe {
            self.x.store(x.as_mut_ptr());
            self.y.store(y.as_mut_ptr());
        }
        std::array::from_fn(|l| Vector::new(x[l], y[l]))
    }
}

impl LVector<Real> {
    /// The one-lane vector of `v`.
    #[inline(always)]
    pub fn of(v: &Vector) -> Self {
        LVector { x: v.x, y: v.y }
    }
    /// As a vector.
    #[inline(always)]
    pub fn vector(&self) -> Vector {
        Vector::new(self.x, self.y)
    }
}

/// `w x r` for angular velocities `w` (about z) and vectors `r` in the plane.
#[inline(always)]
pub fn l_ang_cross<L: Lane>(w: LAng<L>, r: &LVector<L>) -> LVector<L> {
    LVector {
        x: -w * r.y,
        y: w * r.x,
    }
}

/// The angular quantities of the array `base` at the slots `idx`.
///
/// # Safety
/// Every slot must index the array.
#[inline(always)]
pub unsafe fn l_gather_ang<L: Lane>(base: *const AngVector, idx: &L::Idx) -> LAng<L> {
    L::gather(base, idx)
}

/// Tangential part of `v` for the unit normals `n`: `v . perp(n)`.
#[inline(always)]
pub fn l_tangent_of<L: Lane>(v: &LVector<L>, n: &LVector<L>) -> LTangent<L> {
    n.x * v.y - n.y * v.x
}

/// The stored springs turned into the current tangent planes, their lengths kept: the
/// identity in 2-D (the scalar follows the contact).
#[inline(always)]
pub fn l_tangent_rotate<L: Lane>(s: LTangent<L>, _n: &LVector<L>) -> LTangent<L> {
    s
}

/// The tangents as vectors for the normals `n`: `s perp(n)`.
#[inline(always)]
pub fn l_tangent_vector<L: Lane>(s: LTangent<L>, n: &LVector<L>) -> LVector<L> {
    LVector {
        x: -n.y * s,
        y: n.x * s,
    }
}

/// The tangents capped at lengths `cap` (>= 0), and where the cap applied: `cap` where
/// `ft > cap`, `-cap` where `ft < -cap`, else `ft` (a clamp of x86 min / max, which keep `ft`
/// when equal to a bound).
#[inline(always)]
pub fn l_tangent_cap<L: Lane>(ft: LTangent<L>, cap: L) -> (LTangent<L>, L::Mask) {
    (cap.min((-cap).max(ft)), ft.abs().gt(cap))
}

/// Torques per unit lever length, `(-n) x f_t`, of tangential forces `ft` at the contact
/// points `-n R`.
#[inline(always)]
pub fn l_tangent_torque<L: Lane>(ft: LTangent<L>, _n: &LVector<L>) -> LAng<L> {
    -ft
}

/// `m ? a : b` for tangents.
#[inline(always)]
pub fn l_tangent_select<L: Lane>(m: L::Mask, a: LTangent<L>, b: LTangent<L>) -> LTangent<L> {
    L::select(m, a, b)
}

/// Tangents kept where `m`, zero elsewhere.
#[inline(always)]
pub fn l_tangent_keep<L: Lane>(m: L::Mask, s: LTangent<L>) -> LTangent<L> {
    L::keep(m, s)
}

/// Angular quantities kept where `m`, zero elsewhere.
#[inline(always)]
pub fn l_ang_keep<L: Lane>(m: L::Mask, a: LAng<L>) -> LAng<L> {
    L::keep(m, a)
}

/// Angular quantities times `s`.
#[inline(always)]
pub fn l_ang_scale<L: Lane>(a: LAng<L>, s: L) -> LAng<L> {
    a * s
}

/// The springs of pairs `k .. k + WIDTH` of the array `base`.
///
/// # Safety
/// The pairs must index the array.
#[inline(always)]
pub unsafe fn l_load_tangents<L: Lane>(base: *const Tangent, k: usize) -> LTangent<L> {
    L::load(base.add(k))
}

/// Stores the springs of pairs `k .. k + WIDTH`.
///
/// # Safety
/// As [`l_load_tangents`].
#[inline(always)]
pub unsafe fn l_store_tangents<L: Lane>(s: LTangent<L>, base: *mut Tangent, k: usize) {
    s.store(base.add(k))
}

/// The springs of the pairs `idx`.
///
/// # Safety
/// As [`l_load_tangents`].
#[inline(always)]
pub unsafe fn l_gather_tangents<L: Lane>(base: *const Tangent, idx: &L::Idx) -> LTangent<L> {
    L::gather(base, idx)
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
    [[f.x, f.y, t, L::zero()]]
}

/// One lane's tangent out of a lanes' tangent (the scalar path's spring).
#[inline(always)]
pub fn l_tangent_scalar(s: LTangent<Real>) -> Tangent {
    s
}

/// A tangent as one lane.
#[inline(always)]
pub fn l_tangent_of_scalar(s: Tangent) -> LTangent<Real> {
    s
}

/// One lane's angular quantity out of a lanes' one.
#[inline(always)]
pub fn l_ang_scalar(a: LAng<Real>) -> AngVector {
    a
}

/// `a + b` for tangents.
#[inline(always)]
pub fn l_tangent_add<L: Lane>(a: LTangent<L>, b: LTangent<L>) -> LTangent<L> {
    a + b
}

/// `a k` for tangents.
#[inline(always)]
pub fn l_tangent_scale<L: Lane>(a: LTangent<L>, k: L) -> LTangent<L> {
    a * k
}

/// `-a` for tangents.
#[inline(always)]
pub fn l_tangent_neg<L: Lane>(a: LTangent<L>) -> LTangent<L> {
    -a
}

/// The zero tangent.
#[inline(always)]
pub fn l_tangent_zero<L: Lane>() -> LTangent<L> {
    L::zero()
}

/// `a + b` for angular quantities.
#[inline(always)]
pub fn l_ang_add<L: Lane>(a: LAng<L>, b: LAng<L>) -> LAng<L> {
    a + b
}

/// The part of angular quantities `w` that rolls about the contact normals `n` (the twisting
/// part, along `n`, removed): in 2-D a spin about z is always perpendicular to the in-plane
/// normal, so all of it.
#[inline(always)]
pub fn l_ang_rolling<L: Lane>(w: LAng<L>, _n: &LVector<L>) -> LAng<L> {
    w
}

/// Stored rolling torques turned to the current contact normals `n`, their lengths kept: the
/// identity in 2-D (a torque about z stays perpendicular to the plane's normals).
#[inline(always)]
pub fn l_ang_rotate<L: Lane>(m: LAng<L>, _n: &LVector<L>) -> LAng<L> {
    m
}

/// Angular quantities capped at lengths `cap` (>= 0): a clamp to `[-cap, cap]` (x86 min / max,
/// as [`l_tangent_cap`]).
#[inline(always)]
pub fn l_ang_cap<L: Lane>(m: LAng<L>, cap: L) -> LAng<L> {
    cap.min((-cap).max(m))
}

/// `a - b` for angular quantities.
#[inline(always)]
pub fn l_ang_sub<L: Lane>(a: LAng<L>, b: LAng<L>) -> LAng<L> {
    a - b
}

/// The zero angular quantity.
#[inline(always)]
pub fn l_ang_zero<L: Lane>() -> LAng<L> {
    L::zero()
}

/// An angular quantity as one lane.
#[inline(always)]
pub fn l_ang_of_scalar(a: AngVector) -> LAng<Real> {
    a
}

/// The angular quantities of pairs `k .. k + WIDTH` of the array `base` (a pair's rolling
/// torque).
///
/// # Safety
/// The pairs must index the array.
#[inline(always)]
pub unsafe fn l_load_angs<L: Lane>(base: *const AngVector, k: usize) -> LAng<L> {
    L::load(base.add(k))
}

/// Stores the angular quantities of pairs `k .. k + WIDTH`.
///
/// # Safety
/// As [`l_load_angs`].
#[inline(always)]
pub unsafe fn l_store_angs<L: Lane>(a: LAng<L>, base: *mut AngVector, k: usize) {
    a.store(base.add(k))
}

/// Stores the angular quantities of the pairs `idx`, in lane order.
///
/// # Safety
/// As [`l_load_angs`].
#[inline(always)]
pub unsafe fn l_scatter_angs<L: Lane>(a: LAng<L>, base: *mut AngVector, idx: &L::Idx) {
    a.scatter(base, idx)
}
