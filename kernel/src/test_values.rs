//! Reproducible pseudo-random test data (a 64-bit linear congruential generator, Knuth's
//! MMIX constants), shared by the unit tests that compare two computations bit for bit.

use alloc::vec::Vec;

/// `n` values uniform in `[−0.5, 0.5)` from `seed` (the top 53 bits of each state).
pub(crate) fn uniform(n: usize, seed: u64) -> Vec<f64> {
    let mut x = seed;
    (0..n)
        .map(|_| {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (x >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        })
        .collect()
}
