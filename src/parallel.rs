//! The one place where loops go parallel.
//!
//! Every parallel loop of the step splits an index range into fixed chunks whose boundaries
//! depend only on the length, never on the thread count; each chunk writes only its own
//! elements. Results are therefore bitwise identical on any number of threads, and no lock is
//! taken. [`SharedMut`] hands each chunk a mutable view of its own sub-range of an array.

use rayon::prelude::*;
use std::ops::Range;

/// Elements per chunk of a parallel loop.
pub const CHUNK: usize = 512;

/// Runs `f` on consecutive fixed-size chunks of `0..n`, in parallel when `parallel` is set.
#[inline]
pub fn for_each_chunk<F>(n: usize, parallel: bool, f: F)
where
    F: Fn(usize, Range<usize>) + Sync + Send,
{
    let chunks = n.div_ceil(CHUNK);
    if parallel && chunks > 1 {
        (0..chunks)
            .into_par_iter()
            .for_each(|c| f(c, c * CHUNK..((c + 1) * CHUNK).min(n)));
    } else {
        for c in 0..chunks {
            f(c, c * CHUNK..((c + 1) * CHUNK).min(n));
        }
    }
}

/// Number of chunks `for_each_chunk` makes of `n` elements.
pub fn chunk_count(n: usize) -> usize {
    n.div_ceil(CHUNK)
}

/// A raw view of a mutable slice that chunks of a parallel loop may split among themselves.
///
/// Safety contract: the ranges passed to [`SharedMut::range`] or indices passed to
/// [`SharedMut::get`] by concurrently running chunks must be disjoint, and the slice must
/// outlive the loop. `for_each_chunk` guarantees disjoint chunk ranges.
#[derive(Clone, Copy)]
pub struct SharedMut<T> {
    ptr: *mut T,
    len: usize,
}

unsafe impl<T: Send> Send for SharedMut<T> {}
unsafe impl<T: Send> Sync for SharedMut<T> {}

impl<T> SharedMut<T> {
    /// Wraps a mutable slice.
    pub fn new(s: &mut [T]) -> Self {
        SharedMut {
            ptr: s.as_mut_ptr(),
            len: s.len(),
        }
    }

    /// The mutable sub-slice `r`.
    ///
    /// # Safety
    /// No other live reference may overlap `r` (see the type's contract).
    #[inline(always)]
    #[allow(clippy::mut_from_ref)]
    pub unsafe fn range(&self, r: Range<usize>) -> &mut [T] {
        assert!(r.start <= r.end && r.end <= self.len);
        std::slice::from_raw_parts_mut(self.ptr.add(r.start), r.end - r.start)
    }
}
