//! Dimension-generic math aliases, in the manner of rapier/parry's `math` module.
//!
//! All physics code is written against these names only. The 2-D build (the default and the
//! only one that works today) uses `Vector2<f64>` for positions and a plain scalar for angular
//! quantities; the future 3-D build (cargo feature `dim3`) swaps in `Vector3<f64>` for both.
//! Nothing else in the engine is forked per dimension.

/// Floating-point type of the engine. Everything physical is stored in SI units in this type.
pub type Real = f64;

#[cfg(not(feature = "dim3"))]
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

    /// Builds an angular vector from `DIM == 2 ? 1 : 3` components.
    pub fn ang_from_slice(s: &[Real]) -> AngVector {
        s[0]
    }

    /// Number of components of an angular vector.
    pub const ANG_DIM: usize = 1;
}

#[cfg(feature = "dim3")]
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

    /// Builds an angular vector from three components.
    pub fn ang_from_slice(s: &[Real]) -> AngVector {
        AngVector::new(s[0], s[1], s[2])
    }

    /// Number of components of an angular vector.
    pub const ANG_DIM: usize = 3;
}

pub use dim::*;

/// pi, for the formulas of contact time and particle volume.
pub const PI: Real = std::f64::consts::PI;
