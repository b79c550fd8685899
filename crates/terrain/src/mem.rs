//! Placement of grid-sized arrays: 2 MiB pages and prefetches.
//!
//! A full search of a big grid touches its cost, parent and height arrays along a wavefront
//! that crosses every row: at 8192² nodes that is thousands of rows, 64 KiB apart, each on its
//! own 4 KiB page, far more pages than the TLB holds. Asking the kernel for transparent huge
//! pages (2 MiB) on these arrays cuts the page-table walks; prefetching the rows a search is
//! about to read hides the misses that remain. Neither changes any value.
//!
//! Everything here is a hint: where transparent huge pages are off (or the system is not
//! Linux) the calls do nothing, and the arrays are ordinary `Vec`s allocated and freed by the
//! global allocator.

/// Arrays smaller than this are left alone: they hold at most one whole 2 MiB page and sit in
/// the caches anyway.
pub const MIN_HUGE_BYTES: usize = 4 << 20;

/// The huge page size the advice is aligned to.
const HUGE_PAGE: usize = 2 << 20;

/// A vector of `n` copies of `value`, like `vec![value; n]`, whose buffer is advised to use
/// transparent huge pages before it is written (when it is at least [`MIN_HUGE_BYTES`]).
pub fn filled_vec<T: Clone>(n: usize, value: T) -> Vec<T> {
    let mut v = Vec::with_capacity(n);
    let spare = v.spare_capacity_mut();
    let (addr, len) = (spare.as_ptr() as usize, size_of_val(spare));
    advise(addr, len, false);
    v.resize(n, value);
    v
}

/// Asks for transparent huge pages on the buffer of `data` (at least [`MIN_HUGE_BYTES`]):
/// pages touched from now on are huge, and the pages already there are collapsed into huge
/// ones now (Linux 6.1 and later; a copy of the buffer inside the kernel, about as fast as a
/// `memcpy`).
pub fn advise_huge_pages<T>(data: &[T]) {
    advise(data.as_ptr() as usize, size_of_val(data), true);
}

/// Asks the CPU to bring the cache line holding `data[i]` into the caches (nothing when `i`
/// is out of range or the target has no prefetch instruction).
#[inline(always)]
pub fn prefetch<T>(data: &[T], i: usize) {
    if let Some(x) = data.get(i) {
        prefetch_line(x as *const T as *const i8);
    }
}

#[cfg(target_arch = "x86_64")]
#[inline(always)]
#[allow(unsafe_code)]
fn prefetch_line(p: *const i8) {
    use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
    // SAFETY: a prefetch is a hint that never faults and changes no memory (any address is
    // allowed; `p` is in a live slice anyway); SSE is part of the x86_64 baseline, so the
    // instruction exists on every x86_64 CPU.
    unsafe { _mm_prefetch::<_MM_HINT_T0>(p) }
}

#[cfg(not(target_arch = "x86_64"))]
#[inline(always)]
fn prefetch_line(_: *const i8) {}

/// The whole 2 MiB pages inside `[addr, addr + len)`, as `(start, length)`.
fn huge_span(addr: usize, len: usize) -> Option<(usize, usize)> {
    if len < MIN_HUGE_BYTES {
        return None;
    }
    let start = addr.checked_add(HUGE_PAGE - 1)? & !(HUGE_PAGE - 1);
    let end = addr.checked_add(len)? & !(HUGE_PAGE - 1);
    (end > start).then(|| (start, end - start))
}

#[cfg(target_os = "linux")]
#[allow(unsafe_code)]
fn advise(addr: usize, len: usize, collapse: bool) {
    /// `MADV_COLLAPSE` (Linux 6.1), not defined by every libc binding.
    const MADV_COLLAPSE: libc::c_int = 25;
    let Some((start, span)) = huge_span(addr, len) else {
        return;
    };
    let p = start as *mut libc::c_void;
    // SAFETY: `[start, start + span)` lies inside one live allocation of the caller (a slice
    // or a vector's capacity), so the advice concerns no memory the caller does not own.
    // Neither advice changes the contents, the protection or the validity of any page:
    // MADV_HUGEPAGE only marks the range as eligible for huge pages, and MADV_COLLAPSE
    // replaces its small pages by huge pages holding the same bytes. Failures (THP disabled,
    // an old kernel, no memory for a huge page) leave the range as it was, and are ignored.
    unsafe {
        if libc::madvise(p, span, libc::MADV_HUGEPAGE) == 0 && collapse {
            libc::madvise(p, span, MADV_COLLAPSE);
        }
    }
}

#[cfg(not(target_os = "linux"))]
fn advise(_: usize, _: usize, _: bool) {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn huge_span_is_the_whole_pages_inside() {
        const M: usize = HUGE_PAGE;
        assert_eq!(MIN_HUGE_BYTES, 2 * M);
        assert_eq!(huge_span(0, 2 * M - 1), None);
        assert_eq!(huge_span(0, 2 * M), Some((0, 2 * M)));
        assert_eq!(huge_span(16, 2 * M), Some((M, M)));
        assert_eq!(huge_span(M - 16, 3 * M + 16), Some((M, 3 * M)));
        assert_eq!(huge_span(usize::MAX - M, 3 * M), None);
    }

    #[test]
    fn filled_vec_is_vec_macro() {
        for n in [0, 1, 1000, MIN_HUGE_BYTES / 8 + 3] {
            let v = filled_vec(n, f64::INFINITY);
            assert_eq!(v.len(), n);
            assert!(v.iter().all(|&x| x == f64::INFINITY));
        }
        let v = filled_vec(MIN_HUGE_BYTES, 7u8);
        assert_eq!(v, vec![7u8; MIN_HUGE_BYTES]);
        // Advice on a populated buffer keeps its bytes.
        let w: Vec<u32> = (0..(MIN_HUGE_BYTES as u32)).collect();
        advise_huge_pages(&w);
        assert!(w.iter().enumerate().all(|(i, &x)| x == i as u32));
        prefetch(&w, 5);
        prefetch(&w, w.len());
    }
}
