//! Lanes: the arithmetic the contact law is written in, once for every CPU path (as rapier
//! writes its solver against `SimdReal`). A [`Lane`] is one [`Real`] (the scalar path, width 1)
//! or a SIMD vector of them ([`super::avx2::F64x4`], [`super::avx512::F64x8`]); the pair kernel and the wall contacts
//! call the same law with the lane type of their path, chosen at run time.
//!
//! Every operation is the IEEE one lane by lane, with no fused multiply-add, so every path
//! gives the scalar path's values bit for bit. `min` and `max` are the x86 ones (`a < b ? a : b`
//! and `a > b ? a : b`, the second operand where they are equal or either is NaN), which the
//! scalar path copies.

use super::Real;
use std::ops::{Add, Div, Index, Mul, Neg, Sub};

/// One or several [`Real`]s operated on together.
pub trait Lane:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// How many reals.
    const WIDTH: usize;
    /// A true/false per lane.
    type Mask: Copy;
    /// A slot per lane.
    type Idx: Copy + Index<usize, Output = usize>;

    /// The slots `f(0) .. f(WIDTH - 1)`.
    fn idx(f: impl Fn(usize) -> usize) -> Self::Idx;
    /// `x` in every lane.
    fn splat(x: Real) -> Self;
    /// Zero in every lane.
    fn zero() -> Self {
        Self::splat(0.0)
    }
    /// Lane-wise square root.
    fn sqrt(self) -> Self;
    /// Lane-wise absolute value (the sign bit cleared).
    fn abs(self) -> Self;
    /// Lane-wise `self < o ? self : o`.
    fn min(self, o: Self) -> Self;
    /// Lane-wise `self > o ? self : o`.
    fn max(self, o: Self) -> Self;
    /// Lane-wise `self < o` (false where either is NaN).
    fn lt(self, o: Self) -> Self::Mask;
    /// Lane-wise `self > o` (false where either is NaN).
    fn gt(self, o: Self) -> Self::Mask;
    /// Lane-wise `m ? a : b`.
    fn select(m: Self::Mask, a: Self, b: Self) -> Self;
    /// Lane-wise `m ? a : +0` (all bits of the lane cleared where false).
    fn keep(m: Self::Mask, a: Self) -> Self;
    /// The mask as bits, lane `l` in bit `l`.
    fn bits(m: Self::Mask) -> u32;

    /// The lanes from `p[0 .. WIDTH]`.
    ///
    /// # Safety
    /// `p` must point to `WIDTH` reals.
    unsafe fn load(p: *const Real) -> Self;
    /// Stores the lanes to `p[0 .. WIDTH]`.
    ///
    /// # Safety
    /// `p` must point to `WIDTH` writable reals.
    unsafe fn store(self, p: *mut Real);
    /// Lane `l` from `base[idx[l]]`.
    ///
    /// # Safety
    /// Every `base + idx[l]` must be a real.
    unsafe fn gather(base: *const Real, idx: &Self::Idx) -> Self;
    /// Lane `l` from `base[stride idx[l]]`.
    ///
    /// # Safety
    /// Every `base + stride idx[l]` must be a real.
    unsafe fn gather_strided(base: *const Real, stride: usize, idx: &Self::Idx) -> Self {
        let wide = Self::idx(|l| stride * idx[l]);
        Self::gather(base, &wide)
    }
    /// The two lanes (`base[2 idx[l]]`, `base[2 idx[l] + 1]`): the x and y of an array of
    /// 2-vectors.
    ///
    /// # Safety
    /// Every `base + 2 idx[l] + 1` must be a real.
    unsafe fn gather_pairs(base: *const Real, idx: &Self::Idx) -> (Self, Self) {
        (
            Self::gather_strided(base, 2, idx),
            Self::gather_strided(base.add(1), 2, idx),
        )
    }
    /// Stores lane `l` to `base[idx[l]]`, in lane order.
    ///
    /// # Safety
    /// Every `base + idx[l]` must be a writable real.
    unsafe fn scatter(self, base: *mut Real, idx: &Self::Idx);
    /// The four columns `c` as one row of four reals per lane, into `out[0 .. WIDTH]`.
    fn rows4(c: [Self; 4], out: &mut [[Real; 4]; 8]);
    /// `acc[0..4] += row`, component by component.
    ///
    /// # Safety
    /// `acc` must point to four writable reals, aligned to 32 bytes.
    unsafe fn add4(acc: *mut Real, row: &[Real; 4]);
}

impl Lane for Real {
    const WIDTH: usize = 1;
    type Mask = bool;
    type Idx = [usize; 1];

    #[inline(always)]
    fn idx(f: impl Fn(usize) -> usize) -> [usize; 1] {
        [f(0)]
    }
    #[inline(always)]
    fn splat(x: Real) -> Real {
        x
    }
    #[inline(always)]
    fn sqrt(self) -> Real {
        Real::sqrt(self)
    }
    #[inline(always)]
    fn abs(self) -> Real {
        Real::abs(self)
    }
    #[inline(always)]
    fn min(self, o: Real) -> Real {
        if self < o {
            self
        } else {
            o
        }
    }
    #[inline(always)]
    fn max(self, o: Real) -> Real {
        if self > o {
            self
        } else {
            o
        }
    }
    #[inline(always)]
    fn lt(self, o: Real) -> bool {
        self < o
    }
    #[inline(always)]
    fn gt(self, o: Real) -> bool {
        self > o
    }
    #[inline(always)]
    fn select(m: bool, a: Real, b: Real) -> Real {
        if m {
            a
        } else {
            b
        }
    }
    #[inline(always)]
    fn keep(m: bool, a: Real) -> Real {
        if m {
            a
        } else {
            0.0
        }
    }
    #[inline(always)]
    fn bits(m: bool) -> u32 {
        m as u32
    }
    #[inline(always)]
    unsafe fn load(p: *const Real) -> Real {
        *p
    }
    #[inline(always)]
    unsafe fn store(self, p: *mut Real) {
        *p = self;
    }
    #[inline(always)]
    unsafe fn gather(base: *const Real, idx: &[usize; 1]) -> Real {
        *base.add(idx[0])
    }
    #[inline(always)]
    unsafe fn scatter(self, base: *mut Real, idx: &[usize; 1]) {
        *base.add(idx[0]) = self;
    }
    #[inline(always)]
    fn rows4(c: [Real; 4], out: &mut [[Real; 4]; 8]) {
        out[0] = c;
    }
    #[inline(always)]
    unsafe fn add4(acc: *mut Real, row: &[Real; 4]) {
        for (k, r) in row.iter().enumerate() {
            *acc.add(k) += r;
        }
    }
}

/// Asks the CPU to bring the cache line at `p` into its nearest cache ahead of a read or write
/// (a hint: no effect on any value; nothing where the target has no such instruction).
#[inline(always)]
pub fn prefetch<T>(p: *const T) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: a prefetch reads nothing and cannot fault, whatever the address.
    unsafe {
        std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(p as *const i8)
    };
    #[cfg(not(target_arch = "x86_64"))]
    let _ = p;
}
