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
//! Blocks of 4 MiB and more are also marked for transparent huge pages
//! (`madvise(MADV_HUGEPAGE)` on their 2 MiB-aligned interior, what glibc's
//! `glibc.malloc.hugetlb=1` tunable does; the kernel's default THP mode, `madvise`, only
//! backs such ranges with huge pages): a 10 MiB Lanczos basis is then faulted in five 2 MiB
//! pages instead of 2 560 small ones, and its reads miss the TLB far less.

/// The system allocator, with large blocks marked for transparent huge pages (Linux; see
/// the module docs). Installed as the CLI's global allocator.
pub struct HugePageAlloc;

/// Blocks at least this large are marked.
const HUGE_MIN: usize = 2 << 20;

#[cfg(target_os = "linux")]
fn advise(p: *mut u8, size: usize) {
    const HUGE: usize = 2 << 20;
    const MADV_HUGEPAGE: i32 = 14;
    extern "C" {
        fn madvise(addr: *mut core::ffi::c_void, len: usize, advice: i32) -> i32;
    }
    if p.is_null() || size < HUGE_MIN {
        return;
    }
    let start = (p as usize).div_ceil(HUGE) * HUGE;
    let end = (p as usize + size) / HUGE * HUGE;
    if end > start {
        // SAFETY: the range lies inside the block just allocated (page-aligned, mapped);
        // MADV_HUGEPAGE only changes how future faults in it are served, never contents.
        // A failure (e.g. THP disabled) leaves the default, so the result is ignored.
        unsafe {
            madvise(start as *mut core::ffi::c_void, end - start, MADV_HUGEPAGE);
        }
    }
}

#[cfg(not(target_os = "linux"))]
fn advise(_: *mut u8, _: usize) {}

// SAFETY: every call forwards to `System` with the same arguments; `advise` only gives the
// kernel a hint about memory the caller now owns.
unsafe impl std::alloc::GlobalAlloc for HugePageAlloc {
    unsafe fn alloc(&self, layout: std::alloc::Layout) -> *mut u8 {
        let p = unsafe { std::alloc::System.alloc(layout) };
        advise(p, layout.size());
        p
    }
    unsafe fn alloc_zeroed(&self, layout: std::alloc::Layout) -> *mut u8 {
        let p = unsafe { std::alloc::System.alloc_zeroed(layout) };
        advise(p, layout.size());
        p
    }
    unsafe fn dealloc(&self, p: *mut u8, layout: std::alloc::Layout) {
        unsafe { std::alloc::System.dealloc(p, layout) }
    }
    unsafe fn realloc(&self, p: *mut u8, layout: std::alloc::Layout, new: usize) -> *mut u8 {
        let q = unsafe { std::alloc::System.realloc(p, layout, new) };
        if new > layout.size() {
            advise(q, new);
        }
        q
    }
}

/// Applies the settings (glibc only; elsewhere nothing to do).
pub fn tune() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        // glibc's <malloc.h>.
        const M_TRIM_THRESHOLD: i32 = -1;
        const M_MMAP_THRESHOLD: i32 = -3;
        extern "C" {
            fn mallopt(param: i32, value: i32) -> i32;
        }
        // SAFETY: mallopt only changes allocator parameters; it is called once, first
        // thing in `main`, before any other thread exists.
        unsafe {
            mallopt(M_MMAP_THRESHOLD, 32 << 20);
            mallopt(M_TRIM_THRESHOLD, i32::MAX);
        }
    }
}
