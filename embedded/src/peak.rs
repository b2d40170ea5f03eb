//! A global-allocator wrapper that counts the bytes in use and their peak, and the highest
//! address it has handed out (how far into a fixed heap the allocations reached).
//!
//! The counts are of the sizes asked for (`Layout::size`), so they are the program's own
//! figure, the same whatever allocator serves it; the allocator's own overhead and
//! fragmentation show in the high-water address.

use core::alloc::{GlobalAlloc, Layout};
use core::sync::atomic::{AtomicUsize, Ordering::Relaxed};

/// `A` with counters (see the module docs).
pub struct PeakAlloc<A> {
    inner: A,
    live: AtomicUsize,
    peak: AtomicUsize,
    top: AtomicUsize,
}

impl<A> PeakAlloc<A> {
    /// Wraps `inner`, all counters 0.
    pub const fn new(inner: A) -> Self {
        Self {
            inner,
            live: AtomicUsize::new(0),
            peak: AtomicUsize::new(0),
            top: AtomicUsize::new(0),
        }
    }

    /// The wrapped allocator.
    pub fn inner(&self) -> &A {
        &self.inner
    }

    /// Bytes in use now.
    pub fn live(&self) -> usize {
        self.live.load(Relaxed)
    }

    /// Most bytes in use at once since the start or the last [`reset_peak`](Self::reset_peak).
    pub fn peak(&self) -> usize {
        self.peak.load(Relaxed)
    }

    /// One past the highest byte address handed out since the start.
    pub fn top(&self) -> usize {
        self.top.load(Relaxed)
    }

    /// Starts a new peak from the bytes in use now.
    pub fn reset_peak(&self) {
        self.peak.store(self.live(), Relaxed);
    }

    fn grew(&self, p: *mut u8, old: usize, new: usize) {
        if new >= old {
            let live = self.live.fetch_add(new - old, Relaxed) + (new - old);
            self.peak.fetch_max(live, Relaxed);
        } else {
            self.live.fetch_sub(old - new, Relaxed);
        }
        self.top.fetch_max(p as usize + new, Relaxed);
    }
}

// SAFETY: every call is forwarded to `inner` with the caller's arguments unchanged; the
// wrapper only updates counters, and only after a successful allocation.
unsafe impl<A: GlobalAlloc> GlobalAlloc for PeakAlloc<A> {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: forwarded under the caller's contract.
        let p = unsafe { self.inner.alloc(layout) };
        if !p.is_null() {
            self.grew(p, 0, layout.size());
        }
        p
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        // SAFETY: forwarded under the caller's contract.
        let p = unsafe { self.inner.alloc_zeroed(layout) };
        if !p.is_null() {
            self.grew(p, 0, layout.size());
        }
        p
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: forwarded under the caller's contract.
        unsafe { self.inner.dealloc(ptr, layout) };
        self.live.fetch_sub(layout.size(), Relaxed);
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        // SAFETY: forwarded under the caller's contract.
        let p = unsafe { self.inner.realloc(ptr, layout, new_size) };
        if !p.is_null() {
            self.grew(p, layout.size(), new_size);
        }
        p
    }
}
