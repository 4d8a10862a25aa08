//! Four lanes of reals in an AVX2 register: the contact law's lane type for CPUs with AVX2 (see
//! [`super::lanes`]; [`super::avx512`] has eight). Loads are plain ones, lane by lane: a hardware gather of
//! four doubles costs more than four loads and a shuffle on the CPUs measured (see
//! docs/performance.md).
//!
//! An `F64x4` is made only inside code compiled with AVX2 enabled (the pair kernel's AVX2
//! entry point, chosen at run time where the CPU has it), which is what makes its safe
//! operators sound; the module is the crate's own, so no code outside it can make one.

use super::lanes::Lane;
use super::Real;
use std::arch::x86_64::*;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// Four reals in an AVX2 register.
#[derive(Clone, Copy, Debug)]
#[repr(transparent)]
pub struct F64x4(__m256d);

/// A lane mask: all bits set in the lanes where true.
#[derive(Clone, Copy, Debug)]
#[repr(transparent)]
pub struct Mask4(__m256d);

macro_rules! binary {
    ($tr:ident, $f:ident, $op:ident) => {
        impl $tr for F64x4 {
            type Output = F64x4;
            #[inline(always)]
            fn $f(self, o: F64x4) -> F64x4 {
                // SAFETY: an F64x4 exists only where the CPU has AVX2 (module text).
                F64x4(unsafe { $op(self.0, o.0) })
            }
        }
    };
}
binary!(Add, add, _mm256_add_pd);
binary!(Sub, sub, _mm256_sub_pd);
binary!(Mul, mul, _mm256_mul_pd);
binary!(Div, div, _mm256_div_pd);

impl Neg for F64x4 {
    type Output = F64x4;
    #[inline(always)]
    fn neg(self) -> F64x4 {
        // SAFETY: as above. The sign bit flipped, as the scalar negation flips it.
        F64x4(unsafe { _mm256_xor_pd(self.0, _mm256_set1_pd(-0.0)) })
    }
}

impl Lane for F64x4 {
    const WIDTH: usize = 4;
    type Mask = Mask4;
    type Idx = [usize; 4];

    #[inline(always)]
    fn idx(f: impl Fn(usize) -> usize) -> [usize; 4] {
        [f(0), f(1), f(2), f(3)]
    }
    #[inline(always)]
    fn splat(x: Real) -> F64x4 {
        // SAFETY (here and below): an F64x4 exists only where the CPU has AVX2.
        F64x4(unsafe { _mm256_set1_pd(x) })
    }
    #[inline(always)]
    fn zero() -> F64x4 {
        F64x4(unsafe { _mm256_setzero_pd() })
    }
    #[inline(always)]
    fn sqrt(self) -> F64x4 {
        F64x4(unsafe { _mm256_sqrt_pd(self.0) })
    }
    #[inline(always)]
    fn abs(self) -> F64x4 {
        F64x4(unsafe { _mm256_andnot_pd(_mm256_set1_pd(-0.0), self.0) })
    }
    #[inline(always)]
    fn min(self, o: F64x4) -> F64x4 {
        F64x4(unsafe { _mm256_min_pd(self.0, o.0) })
    }
    #[inline(always)]
    fn max(self, o: F64x4) -> F64x4 {
        F64x4(unsafe { _mm256_max_pd(self.0, o.0) })
    }
    #[inline(always)]
    fn lt(self, o: F64x4) -> Mask4 {
        Mask4(unsafe { _mm256_cmp_pd::<_CMP_LT_OQ>(self.0, o.0) })
    }
    #[inline(always)]
    fn gt(self, o: F64x4) -> Mask4 {
        Mask4(unsafe { _mm256_cmp_pd::<_CMP_GT_OQ>(self.0, o.0) })
    }
    #[inline(always)]
    fn select(m: Mask4, a: F64x4, b: F64x4) -> F64x4 {
        F64x4(unsafe { _mm256_blendv_pd(b.0, a.0, m.0) })
    }
    #[inline(always)]
    fn keep(m: Mask4, a: F64x4) -> F64x4 {
        F64x4(unsafe { _mm256_and_pd(m.0, a.0) })
    }
    #[inline(always)]
    fn bits(m: Mask4) -> u32 {
        unsafe { _mm256_movemask_pd(m.0) as u32 }
    }
    #[inline(always)]
    unsafe fn load(p: *const Real) -> F64x4 {
        F64x4(_mm256_loadu_pd(p))
    }
    #[inline(always)]
    unsafe fn store(self, p: *mut Real) {
        _mm256_storeu_pd(p, self.0)
    }
    #[inline(always)]
    unsafe fn gather(base: *const Real, s: &[usize; 4]) -> F64x4 {
        let lo = _mm_loadh_pd(_mm_load_sd(base.add(s[0])), base.add(s[1]));
        let hi = _mm_loadh_pd(_mm_load_sd(base.add(s[2])), base.add(s[3]));
        F64x4(_mm256_insertf128_pd::<1>(_mm256_castpd128_pd256(lo), hi))
    }
    /// One 16-byte load per lane and two shuffles.
    #[inline(always)]
    unsafe fn gather_pairs(base: *const Real, s: &[usize; 4]) -> (F64x4, F64x4) {
        let at = |l: usize| _mm_loadu_pd(base.add(2 * s[l]));
        let lo = _mm256_insertf128_pd::<1>(_mm256_castpd128_pd256(at(0)), at(2));
        let hi = _mm256_insertf128_pd::<1>(_mm256_castpd128_pd256(at(1)), at(3));
        (
            F64x4(_mm256_unpacklo_pd(lo, hi)),
            F64x4(_mm256_unpackhi_pd(lo, hi)),
        )
    }
    #[inline(always)]
    unsafe fn scatter(self, base: *mut Real, s: &[usize; 4]) {
        let mut v = [0.0; 4];
        _mm256_storeu_pd(v.as_mut_ptr(), self.0);
        for l in 0..4 {
            *base.add(s[l]) = v[l];
        }
    }
    /// A 4 x 4 transpose: two unpacks and two lane permutes per pair of rows.
    #[inline(always)]
    fn rows4(c: [F64x4; 4], out: &mut [[Real; 4]; 8]) {
        unsafe {
            let (a, b) = (
                _mm256_unpacklo_pd(c[0].0, c[1].0),
                _mm256_unpackhi_pd(c[0].0, c[1].0),
            );
            let (cz, dz) = (
                _mm256_unpacklo_pd(c[2].0, c[3].0),
                _mm256_unpackhi_pd(c[2].0, c[3].0),
            );
            _mm256_storeu_pd(out[0].as_mut_ptr(), _mm256_permute2f128_pd::<0x20>(a, cz));
            _mm256_storeu_pd(out[1].as_mut_ptr(), _mm256_permute2f128_pd::<0x20>(b, dz));
            _mm256_storeu_pd(out[2].as_mut_ptr(), _mm256_permute2f128_pd::<0x31>(a, cz));
            _mm256_storeu_pd(out[3].as_mut_ptr(), _mm256_permute2f128_pd::<0x31>(b, dz));
        }
    }
    #[inline(always)]
    unsafe fn add4(acc: *mut Real, row: &[Real; 4]) {
        let add = _mm256_loadu_pd(row.as_ptr());
        _mm256_store_pd(acc, _mm256_add_pd(_mm256_load_pd(acc), add));
    }
}

/// Whether this CPU can run the four-lane path.
pub fn available() -> bool {
    std::arch::is_x86_feature_detected!("avx2")
}
