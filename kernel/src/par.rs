//! Fork–join of two jobs: on two threads with the `parallel` feature and a thread budget
//! of at least two, else one after the other on the caller's thread (the same results
//! either way: the jobs share no mutable state).

/// Whether [`join`] with this thread budget runs its jobs on two threads (a caller that
/// splits work only to share it out, or sizes a workspace per job, asks first).
pub(crate) const fn forks(threads: usize) -> bool {
    cfg!(feature = "parallel") && threads >= 2
}

/// Runs `a` and `b` and returns both results; `b` runs on a scoped second thread when
/// `threads ≥ 2` and the `parallel` feature is enabled. A panic in `b` is resumed on the
/// caller's thread.
pub(crate) fn join<A, B, RA, RB>(threads: usize, a: A, b: B) -> (RA, RB)
where
    A: FnOnce() -> RA + Send,
    B: FnOnce() -> RB + Send,
    RA: Send,
    RB: Send,
{
    #[cfg(feature = "parallel")]
    if threads >= 2 {
        return std::thread::scope(|s| {
            let h = s.spawn(b);
            let ra = a();
            let rb = h.join().unwrap_or_else(|e| std::panic::resume_unwind(e));
            (ra, rb)
        });
    }
    let _ = threads;
    (a(), b())
}
