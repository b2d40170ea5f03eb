//! Stable sorting of the short runs that mesh assembly produces (a vertex's dozen
//! neighbours or matrix entries): insertion sort, whose cost there is below the setup of
//! the library's sort; longer runs go to the library's stable sort.

/// Sorts `s` by `key`, stably (equal keys keep their order).
pub(crate) fn sort_small_by_key<T: Copy, K: PartialOrd>(s: &mut [T], key: impl Fn(&T) -> K) {
    if s.len() > 32 {
        s.sort_by(|x, y| {
            key(x)
                .partial_cmp(&key(y))
                .unwrap_or(core::cmp::Ordering::Equal)
        });
        return;
    }
    for k in 1..s.len() {
        let x = s[k];
        let kx = key(&x);
        let mut p = k;
        while p > 0 && key(&s[p - 1]) > kx {
            s[p] = s[p - 1];
            p -= 1;
        }
        s[p] = x;
    }
}
