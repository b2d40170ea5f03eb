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
