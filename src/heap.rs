//! Allocator settings for the command-line tool.
//!
//! The eigensolver and the training step allocate and free buffers of a few megabytes
//! (Lanczos bases, factors, refinement blocks). glibc serves blocks above its mmap
//! threshold (128 KiB to 32 MiB, adapting) with fresh `mmap`s and returns them with
//! `munmap`, so every such buffer is page-faulted and zeroed by the kernel again. Raising
//! the threshold to its maximum (32 MiB on 64-bit glibc) and never trimming the heap keeps
//! freed blocks for reuse: `duofm spectrum` of a 5k-vertex shape spends ~10 % of its time
//! in page faults otherwise (`perf record`), and runs ~4 % faster with these settings
//! (median of 15 interleaved runs; see BENCHMARKS.md). Larger blocks still use `mmap`.
//!
//! Blocks of 2 MiB and more are also marked for transparent huge pages
//! (`madvise(MADV_HUGEPAGE)` on their 2 MiB-aligned interior, what glibc's
//! `glibc.malloc.hugetlb=1` tunable does; the kernel's default THP mode, `madvise`, only
//! backs such ranges with huge pages): a 10 MiB Lanczos basis is then faulted in five 2 MiB
//! pages instead of 2 560 small ones, and its reads miss the TLB far less.
//!
//! The heap itself is marked too, as that tunable does: all threads share glibc's main
//! arena (one heap grown with `sbrk`), the heap grows in steps of 64 MiB (`M_TOP_PAD`),
//! the first step is made at start-up, and every growth is marked as the allocator sees
//! it. The many blocks under 2 MiB (vectors of a mesh's size, factors, fronts) then come
//! from huge pages as well: on the 5k-vertex FAUST_r shape `duofm spectrum` takes about
//! 700 page faults instead of about 10 000 and runs 6–12 % faster.
//!
//! Under miri the system calls (`madvise`, `sbrk`, `mallopt`) are left out, so the
//! wrapper's forwarding is what miri checks (`scripts/ci/miri.sh`).

/// The system allocator, with large blocks marked for transparent huge pages (Linux; see
/// the module docs). Installed as the CLI's global allocator.
pub struct HugePageAlloc;

/// Blocks at least this large are marked.
const HUGE_MIN: usize = 2 << 20;

/// Heap growth step (glibc's top pad).
const HEAP_PAD: usize = 64 << 20;

#[cfg(target_os = "linux")]
fn advise(p: *mut u8, size: usize) {
    if p.is_null() || size < HUGE_MIN {
        return;
    }
    advise_range(p as usize, p as usize + size);
}

/// The 2 MiB-aligned interior of `[lo, hi)` as `(start, len)`, if it is not empty.
#[cfg_attr(not(target_os = "linux"), allow(dead_code))]
fn huge_interior(lo: usize, hi: usize) -> Option<(usize, usize)> {
    const HUGE: usize = 2 << 20;
    let start = lo.checked_next_multiple_of(HUGE)?;
    let end = hi / HUGE * HUGE;
    (end > start).then(|| (start, end - start))
}

/// Marks the 2 MiB-aligned interior of `[lo, hi)` for transparent huge pages.
#[cfg(target_os = "linux")]
fn advise_range(lo: usize, hi: usize) {
    let Some((start, len)) = huge_interior(lo, hi) else {
        return;
    };
    #[cfg(not(miri))]
    {
        const MADV_HUGEPAGE: i32 = 14;
        extern "C" {
            fn madvise(addr: *mut core::ffi::c_void, len: usize, advice: i32) -> i32;
        }
        // SAFETY: the range lies inside a block just allocated or inside the heap's
        // growth (page-aligned, mapped, owned by this process's allocator); MADV_HUGEPAGE
        // only changes how future faults in it are served, never contents.
        // A failure (e.g. THP disabled) leaves the default, so the result is ignored.
        unsafe {
            madvise(start as *mut core::ffi::c_void, len, MADV_HUGEPAGE);
        }
    }
    #[cfg(miri)]
    let _ = (start, len);
}

#[cfg(not(target_os = "linux"))]
fn advise(_: *mut u8, _: usize) {}

/// The program break when last looked at (0 until [`tune`] has run).
#[cfg(all(target_os = "linux", target_env = "gnu", not(miri)))]
static BRK: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

/// Marks the heap's growth since the last look (glibc grows it with `sbrk`).
#[cfg(all(target_os = "linux", target_env = "gnu", not(miri)))]
fn advise_growth() {
    use std::sync::atomic::Ordering::Relaxed;
    extern "C" {
        fn sbrk(increment: isize) -> *mut core::ffi::c_void;
    }
    let last = BRK.load(Relaxed);
    if last == 0 {
        return;
    }
    // SAFETY: sbrk(0) only reads the current break.
    let cur = unsafe { sbrk(0) } as usize;
    if cur > last && cur != usize::MAX && BRK.compare_exchange(last, cur, Relaxed, Relaxed).is_ok()
    {
        advise_range(last, cur);
    }
}

#[cfg(not(all(target_os = "linux", target_env = "gnu", not(miri))))]
fn advise_growth() {}

// SAFETY: every call forwards to `System` with the same arguments; `advise` only gives the
// kernel a hint about memory the caller now owns (or that the heap holds, not yet handed
// out).
unsafe impl std::alloc::GlobalAlloc for HugePageAlloc {
    unsafe fn alloc(&self, layout: std::alloc::Layout) -> *mut u8 {
        let p = unsafe { std::alloc::System.alloc(layout) };
        advise_growth();
        advise(p, layout.size());
        p
    }
    unsafe fn alloc_zeroed(&self, layout: std::alloc::Layout) -> *mut u8 {
        let p = unsafe { std::alloc::System.alloc_zeroed(layout) };
        advise_growth();
        advise(p, layout.size());
        p
    }
    unsafe fn dealloc(&self, p: *mut u8, layout: std::alloc::Layout) {
        unsafe { std::alloc::System.dealloc(p, layout) }
    }
    unsafe fn realloc(&self, p: *mut u8, layout: std::alloc::Layout, new: usize) -> *mut u8 {
        let q = unsafe { std::alloc::System.realloc(p, layout, new) };
        advise_growth();
        if new > layout.size() {
            advise(q, new);
        }
        q
    }
}

/// Applies the settings (glibc only; elsewhere nothing to do).
pub fn tune() {
    #[cfg(all(target_os = "linux", target_env = "gnu", not(miri)))]
    {
        // glibc's <malloc.h>.
        const M_TRIM_THRESHOLD: i32 = -1;
        const M_TOP_PAD: i32 = -2;
        const M_MMAP_THRESHOLD: i32 = -3;
        const M_ARENA_MAX: i32 = -8;
        extern "C" {
            fn mallopt(param: i32, value: i32) -> i32;
            fn malloc(size: usize) -> *mut core::ffi::c_void;
            fn free(p: *mut core::ffi::c_void);
            fn sbrk(increment: isize) -> *mut core::ffi::c_void;
        }
        // SAFETY: mallopt only changes allocator parameters; it is called once, first
        // thing in `main`, before any other thread exists. sbrk(0) only reads the break;
        // the block malloc'd and freed at once makes the heap grow by it and the top pad
        // (kept: no trimming), which `advise_range` then marks (heap memory, untouched).
        unsafe {
            mallopt(M_MMAP_THRESHOLD, 32 << 20);
            mallopt(M_TRIM_THRESHOLD, i32::MAX);
            mallopt(M_ARENA_MAX, 1);
            mallopt(M_TOP_PAD, HEAP_PAD as i32);
            let before = sbrk(0) as usize;
            let p = malloc(16 << 20);
            let after = sbrk(0) as usize;
            free(p);
            if after > before && before != usize::MAX {
                advise_range(before, after);
            }
            if after != usize::MAX {
                BRK.store(after, std::sync::atomic::Ordering::Relaxed);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{huge_interior, HugePageAlloc};
    use std::alloc::{GlobalAlloc, Layout};

    const M: usize = 2 << 20;

    /// Whether the `n` bytes at `p` all equal `v` (a sample of them under miri, where
    /// reading 4 MB byte by byte would take minutes).
    ///
    /// # Safety
    /// `p` must be valid for reads of `n` bytes.
    unsafe fn all_equal(p: *const u8, n: usize, v: u8) -> bool {
        let step = if cfg!(miri) { 4093 } else { 1 };
        // SAFETY: as the caller promises.
        let s = unsafe { std::slice::from_raw_parts(p, n) };
        s.iter().step_by(step).all(|&b| b == v) && s[n - 1] == v
    }

    #[test]
    fn huge_interior_is_the_aligned_middle() {
        assert_eq!(huge_interior(0, M), Some((0, M)));
        assert_eq!(huge_interior(1, 3 * M + 5), Some((M, 2 * M)));
        assert_eq!(huge_interior(1, 2 * M - 1), None);
        assert_eq!(huge_interior(M, M), None);
        assert_eq!(huge_interior(usize::MAX - 3, usize::MAX), None);
    }

    /// Every entry point forwards to the system allocator: blocks below and above the
    /// huge-page size, zeroed, grown and shrunk in place of their contents. Under miri this
    /// checks the wrapper for undefined behaviour and leaks.
    #[test]
    fn forwards_alloc_realloc_zeroed_and_dealloc() {
        let a = HugePageAlloc;
        for (size, align) in [(1, 1), (24, 8), (4096, 64), (M + 8, 16), (2 * M, 4096)] {
            let l = Layout::from_size_align(size, align).unwrap();
            // SAFETY: `l` has a non-zero size; each block is used within its layout and
            // freed once with the layout it has then.
            unsafe {
                let z = a.alloc_zeroed(l);
                assert!(!z.is_null() && (z as usize).is_multiple_of(align));
                assert!(all_equal(z, size, 0));
                a.dealloc(z, l);
                let p = a.alloc(l);
                assert!(!p.is_null() && (p as usize).is_multiple_of(align));
                p.write_bytes(0xA5, size);
                let q = a.realloc(p, l, size * 2 + 1);
                assert!(!q.is_null());
                assert!(all_equal(q, size, 0xA5));
                let l2 = Layout::from_size_align(size * 2 + 1, align).unwrap();
                let r = a.realloc(q, l2, size.div_ceil(2));
                assert!(all_equal(r, size.div_ceil(2), 0xA5));
                a.dealloc(r, Layout::from_size_align(size.div_ceil(2), align).unwrap());
            }
        }
    }
}
