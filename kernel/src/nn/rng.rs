//! A small seeded generator (SplitMix64, Steele, Lea & Flood 2014): reproducible
//! initialisation, dropout masks and pair shuffles from a `u64` seed, on every target.

/// The Weyl increment of SplitMix64 (the golden ratio in 64-bit fixed point).
const GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;

/// SplitMix64's finaliser.
#[inline(always)]
fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// SplitMix64: a 64-bit state advanced by a Weyl sequence and finalised by a mixer.
#[derive(Clone, Debug)]
pub struct Rng {
    state: u64,
}

impl Rng {
    /// A generator from a seed.
    pub fn new(seed: u64) -> Self {
        Rng { state: seed }
    }

    /// A generator for sub-stream `stream` of `seed` (independent of the others).
    pub fn stream(seed: u64, stream: u64) -> Self {
        let mut r = Rng::new(seed ^ stream.wrapping_mul(0xD1B5_4A32_D192_ED03));
        r.next_u64();
        r
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(GAMMA);
        mix(self.state)
    }

    /// What [`next_u64`](Self::next_u64) would return after `i` further calls (`i = 0`:
    /// the next value), without advancing: SplitMix64's state is a Weyl sequence, so any
    /// element of the stream is a function of its index. Loops drawing one value per
    /// element thus vectorise; [`skip`](Self::skip) then moves past the values used.
    #[inline(always)]
    pub fn peek(&self, i: u64) -> u64 {
        mix(self
            .state
            .wrapping_add(i.wrapping_add(1).wrapping_mul(GAMMA)))
    }

    /// Advances the stream by `count` values (as `count` calls of `next_u64`).
    pub fn skip(&mut self, count: u64) {
        self.state = self.state.wrapping_add(count.wrapping_mul(GAMMA));
    }

    /// Uniform in `[0, 1)` with 53 random bits.
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// The integer threshold of a dropout draw with drop probability `p`: see
    /// [`keep`](Self::keep).
    pub fn keep_threshold(p: f64) -> u64 {
        // `uniform() >= p` ⟺ `(x >> 11) · 2⁻⁵³ >= p` ⟺ `(x >> 11) >= ⌈p · 2⁵³⌉` (the
        // scaling by 2⁵³ is exact).
        libm::ceil(p.clamp(0.0, 1.0) * (1u64 << 53) as f64) as u64
    }

    /// One dropout draw: whether the unit is kept, exactly `uniform() >= p` for the
    /// `thr = keep_threshold(p)` (the same stream), without the conversion to float.
    #[inline]
    pub fn keep(&mut self, thr: u64) -> bool {
        (self.next_u64() >> 11) >= thr
    }

    /// [`keep`](Self::keep) for the draw `i` places ahead (see [`peek`](Self::peek)).
    #[inline(always)]
    pub fn keep_at(&self, thr: u64, i: u64) -> bool {
        (self.peek(i) >> 11) >= thr
    }

    /// Uniform in `[lo, hi)`.
    pub fn uniform_in(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }

    /// Uniform integer in `0..n` (`n > 0`), by rejection (no modulo bias).
    pub fn below(&mut self, n: u64) -> u64 {
        let zone = u64::MAX - u64::MAX % n;
        loop {
            let x = self.next_u64();
            if x < zone {
                return x % n;
            }
        }
    }

    /// Fisher–Yates shuffle.
    pub fn shuffle<T>(&mut self, v: &mut [T]) {
        for i in (1..v.len()).rev() {
            let j = self.below(i as u64 + 1) as usize;
            v.swap(i, j);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reproducible_and_uniform() {
        let mut a = Rng::new(3);
        let mut b = Rng::new(3);
        let mut mean = 0.0;
        for _ in 0..10000 {
            let x = a.uniform();
            assert_eq!(x, b.uniform());
            assert!((0.0..1.0).contains(&x));
            mean += x;
        }
        assert!((mean / 10000.0 - 0.5).abs() < 0.02);
        let mut v: alloc::vec::Vec<u32> = (0..50).collect();
        Rng::new(1).shuffle(&mut v);
        let mut s = v.clone();
        s.sort();
        assert_eq!(s, (0..50).collect::<alloc::vec::Vec<_>>());
        assert_ne!(v, s);
    }

    #[test]
    fn keep_is_uniform_at_least_p() {
        for &p in &[0.0, 0.1, 0.5, 0.75, 1.0, 0.3333333333333333] {
            let thr = Rng::keep_threshold(p);
            let (mut a, mut b) = (Rng::new(9), Rng::new(9));
            let mut kept = 0;
            for _ in 0..20000 {
                let k = a.keep(thr);
                assert_eq!(k, b.uniform() >= p, "p = {p}");
                kept += k as usize;
            }
            let frac = kept as f64 / 20000.0;
            // Drawing by index gives the same stream.
            let c = Rng::new(9);
            let mut d = Rng::new(9);
            for i in 0..1000u64 {
                assert_eq!(c.peek(i), d.next_u64());
                assert_eq!(c.keep_at(thr, i), Rng::new(9).peek(i) >> 11 >= thr);
            }
            let mut e = Rng::new(9);
            e.skip(1000);
            assert_eq!(e.next_u64(), d.next_u64());
            assert!((frac - (1.0 - p)).abs() < 0.02, "p = {p}: kept {frac}");
        }
    }
}
