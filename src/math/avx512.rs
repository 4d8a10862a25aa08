//! Eight lanes of reals in an AVX-512 register: the contact law's lane type for CPUs with
//! AVX-512F and AVX-512DQ (see [`super::lanes`]), the same operations as [`super::avx2::F64x4`]
//! on twice the lanes. Loads are plain ones, lane by lane, as in the four-lane type; the
//! eight-lane records of a block's sums are written as two four-lane transposes.
//!
//! An `F64x8` is made only inside code compiled with AVX-512 enabled (the pair kernel's AVX-512
//! entry point, chosen at run time where the CPU has it), which is what makes its safe
//! operators sound (as [`super::avx2::F64x4`]'s); it needs AVX-512F and AVX-512DQ.

use super::lanes::Lane;
use super::Real;
use std::arch::x86_64::*;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// Eight reals in an AVX-512 register.
#[derive(Clone, Copy, Debug)]
#[repr(transparent)]
pub struct F64x8(__m512d);

macro_rules! binary {
    ($tr:ident, $f:ident, $op:ident) => {
        impl $tr for F64x8 {
            type Output = F64x8;
            #[inline(always)]
            fn $f(self, o: F64x8) -> F64x8 {
                // SAFETY: an F64x8 exists only where the CPU has AVX-512 (module text).
                F64x8(unsafe { $op(self.0, o.0) })
            }
        }
    };
}
binary!(Add, add, _mm512_add_pd);
binary!(Sub, sub, _mm512_sub_pd);
binary!(Mul, mul, _mm512_mul_pd);
binary!(Div, div, _mm512_div_pd);

impl Neg for F64x8 {
    type Output = F64x8;
    #[inline(always)]
    fn neg(self) -> F64x8 {
        // SAFETY: as above. The sign bit flipped, as the scalar negation flips it.
        F64x8(unsafe { _mm512_xor_pd(self.0, _mm512_set1_pd(-0.0)) })
    }
}

/// Eight lanes from two halves: `lo` in lanes 0-3, `hi` in lanes 4-7.
#[inline(always)]
unsafe fn join(lo: __m256d, hi: __m256d) -> __m512d {
    _mm512_insertf64x4::<1>(_mm512_castpd256_pd512(lo), hi)
}

impl Lane for F64x8 {
    const WIDTH: usize = 8;
    type Mask = __mmask8;
    type Idx = [usize; 8];

    #[inline(always)]
    fn idx(f: impl Fn(usize) -> usize) -> [usize; 8] {
        // (Written out: `array::from_fn` is not inlined into code compiled for AVX-512.)
        [f(0), f(1), f(2), f(3), f(4), f(5), f(6), f(7)]
    }
    #[inline(always)]
    fn splat(x: Real) -> F64x8 {
        // SAFETY (here and below): an F64x8 exists only where the CPU has AVX-512.
        F64x8(unsafe { _mm512_set1_pd(x) })
    }
    #[inline(always)]
    fn zero() -> F64x8 {
        F64x8(unsafe { _mm512_setzero_pd() })
    }
    #[inline(always)]
    fn sqrt(self) -> F64x8 {
        F64x8(unsafe { _mm512_sqrt_pd(self.0) })
    }
    #[inline(always)]
    fn abs(self) -> F64x8 {
        F64x8(unsafe { _mm512_andnot_pd(_mm512_set1_pd(-0.0), self.0) })
    }
    #[inline(always)]
    fn min(self, o: F64x8) -> F64x8 {
        F64x8(unsafe { _mm512_min_pd(self.0, o.0) })
    }
    #[inline(always)]
    fn max(self, o: F64x8) -> F64x8 {
        F64x8(unsafe { _mm512_max_pd(self.0, o.0) })
    }
    #[inline(always)]
    fn lt(self, o: F64x8) -> __mmask8 {
        unsafe { _mm512_cmp_pd_mask::<_CMP_LT_OQ>(self.0, o.0) }
    }
    #[inline(always)]
    fn gt(self, o: F64x8) -> __mmask8 {
        unsafe { _mm512_cmp_pd_mask::<_CMP_GT_OQ>(self.0, o.0) }
    }
    #[inline(always)]
    fn select(m: __mmask8, a: F64x8, b: F64x8) -> F64x8 {
        // (The blend takes its second operand where the mask is set.)
        F64x8(unsafe { _mm512_mask_blend_pd(m, b.0, a.0) })
    }
    #[inline(always)]
    fn keep(m: __mmask8, a: F64x8) -> F64x8 {
        F64x8(unsafe { _mm512_maskz_mov_pd(m, a.0) })
    }
    #[inline(always)]
    fn bits(m: __mmask8) -> u32 {
        m as u32
    }
    #[inline(always)]
    unsafe fn load(p: *const Real) -> F64x8 {
        F64x8(_mm512_loadu_pd(p))
    }
    #[inline(always)]
    unsafe fn store(self, p: *mut Real) {
        _mm512_storeu_pd(p, self.0)
    }
    #[inline(always)]
    unsafe fn gather(base: *const Real, s: &[usize; 8]) -> F64x8 {
        let q = |a: usize, b: usize| _mm_loadh_pd(_mm_load_sd(base.add(s[a])), base.add(s[b]));
        let half = |a: usize| {
            _mm256_insertf128_pd::<1>(_mm256_castpd128_pd256(q(a, a + 1)), q(a + 2, a + 3))
        };
        F64x8(join(half(0), half(4)))
    }
    /// One 16-byte load per lane and two shuffles per half.
    #[inline(always)]
    unsafe fn gather_pairs(base: *const Real, s: &[usize; 8]) -> (F64x8, F64x8) {
        let at = |l: usize| _mm_loadu_pd(base.add(2 * s[l]));
        let half = |o: usize| {
            let lo = _mm256_insertf128_pd::<1>(_mm256_castpd128_pd256(at(o)), at(o + 2));
            let hi = _mm256_insertf128_pd::<1>(_mm256_castpd128_pd256(at(o + 1)), at(o + 3));
            (_mm256_unpacklo_pd(lo, hi), _mm256_unpackhi_pd(lo, hi))
        };
        let ((x0, y0), (x1, y1)) = (half(0), half(4));
        (F64x8(join(x0, x1)), F64x8(join(y0, y1)))
    }
    #[inline(always)]
    unsafe fn scatter(self, base: *mut Real, s: &[usize; 8]) {
        let mut v = [0.0; 8];
        _mm512_storeu_pd(v.as_mut_ptr(), self.0);
        for l in 0..8 {
            *base.add(s[l]) = v[l];
        }
    }
    /// Two 4 x 4 transposes, of the low and the high four lanes.
    #[inline(always)]
    fn rows4(c: [F64x8; 4], out: &mut [[Real; 4]; 8]) {
        unsafe {
            for (h, rows) in out.chunks_exact_mut(4).enumerate() {
                let col = |k: usize| {
                    if h == 0 {
                        _mm512_castpd512_pd256(c[k].0)
                    } else {
                        _mm512_extractf64x4_pd::<1>(c[k].0)
                    }
                };
                let (a, b) = (
                    _mm256_unpacklo_pd(col(0), col(1)),
                    _mm256_unpackhi_pd(col(0), col(1)),
                );
                let (cz, dz) = (
                    _mm256_unpacklo_pd(col(2), col(3)),
                    _mm256_unpackhi_pd(col(2), col(3)),
                );
                _mm256_storeu_pd(rows[0].as_mut_ptr(), _mm256_permute2f128_pd::<0x20>(a, cz));
                _mm256_storeu_pd(rows[1].as_mut_ptr(), _mm256_permute2f128_pd::<0x20>(b, dz));
                _mm256_storeu_pd(rows[2].as_mut_ptr(), _mm256_permute2f128_pd::<0x31>(a, cz));
                _mm256_storeu_pd(rows[3].as_mut_ptr(), _mm256_permute2f128_pd::<0x31>(b, dz));
            }
        }
    }
    #[inline(always)]
    unsafe fn add4(acc: *mut Real, row: &[Real; 4]) {
        let add = _mm256_loadu_pd(row.as_ptr());
        _mm256_store_pd(acc, _mm256_add_pd(_mm256_load_pd(acc), add));
    }
}

/// Whether this CPU can run the eight-lane path.
pub fn available() -> bool {
    std::arch::is_x86_feature_detected!("avx512f")
        && std::arch::is_x86_feature_detected!("avx512dq")
}
