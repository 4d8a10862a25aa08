//! Dimension-generic math aliases, in the manner of rapier/parry's `math` module.
//!
//! All physics code is written against these names only. The 2-D build (the default and the
//! only one that works today) uses `Vector2<f64>` for positions and a plain scalar for angular
//! quantities; the future 3-D build (cargo feature `dim3`) swaps in `Vector3<f64>` for both.
//! Nothing else in the engine is forked per dimension.

/// Floating-point type of the engine. Everything physical is stored in SI units in this type.
pub type Real = f64;

#[cfg(not(dim3))]
mod dim {
    use super::Real;
    /// Spatial dimension of this build.
    pub const DIM: usize = 2;
    /// A position, velocity or force vector.
    pub type Vector = nalgebra::Vector2<Real>;
    /// An angular quantity (rotation, angular velocity, torque): a scalar about z in 2-D.
    pub type AngVector = Real;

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
}

#[cfg(dim3)]
mod dim {
    use super::Real;
    /// Spatial dimension of this build.
    pub const DIM: usize = 3;
    /// A position, velocity or force vector.
    pub type Vector = nalgebra::Vector3<Real>;
    /// An angular quantity (rotation vector, angular velocity, torque).
    pub type AngVector = nalgebra::Vector3<Real>;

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
}

pub use dim::*;

pub mod rng;

/// The vector `x` times the unit vector up ([`UP`]), its other components +0.
pub fn along_up(x: Real) -> Vector {
    let mut v = Vector::zeros();
    v[UP] = x;
    v
}

/// pi, for the formulas of contact time and particle volume.
pub const PI: Real = std::f64::consts::PI;
