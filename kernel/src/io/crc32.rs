//! CRC-32 (IEEE 802.3, the reflected polynomial `0xEDB88320`), the checksum of ZIP members.
//!
//! The message is a polynomial over GF(2), the first byte's lowest bit its highest
//! coefficient ("reflected"); the CRC is `x³² · (message ⊕ init) mod P` with `P` of degree
//! 32, `init = 0xFFFFFFFF` on the first four bytes and the result complemented.
//!
//! Two ways of computing it, the same value:
//! - slicing-by-8 tables (Kounavis & Berry 2008), everywhere: eight independent lookups per
//!   eight bytes, ~1.5 GB/s;
//! - on x86-64 with carry-less multiplication (`PCLMULQDQ`, detected at run time with
//!   `std`), *folding* (Gopal et al., "Fast CRC computation for generic polynomials using
//!   PCLMULQDQ", Intel 2009): four 128-bit accumulators advance 64 bytes a step, each by
//!   `A·x^D ≡ A_hi·(x^(D+32) mod P)·x^32 ⊕ A_lo·(x^(D−32) mod P)·x^32` with `D = 512`
//!   (two carry-less products of 64 × 33 bits), are folded into one with `D = 128`, and the
//!   last 16 bytes of remainder plus the tail go through the tables. The constants are
//!   computed here from `P` (`x_pow_bytes`) at compile time.
//!
//! [`crc32_combine`] joins the CRCs of two parts (zlib's `crc32_combine`), which lets
//! [`crc32_threads`] checksum two halves on two threads.

/// Slicing-by-8 tables: `CRC_TABLES[0]` is the byte-at-a-time table of the reflected
/// polynomial `0xEDB88320`, and `CRC_TABLES[j][i]` is the CRC of byte `i` followed by `j`
/// zero bytes, so eight bytes fold in with eight independent lookups.
const CRC_TABLES: [[u32; 256]; 8] = {
    let mut t = [[0u32; 256]; 8];
    let mut i = 0;
    while i < 256 {
        let mut c = i as u32;
        let mut k = 0;
        while k < 8 {
            c = if c & 1 != 0 {
                0xEDB8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
            k += 1;
        }
        t[0][i] = c;
        i += 1;
    }
    let mut j = 1;
    while j < 8 {
        let mut i = 0;
        while i < 256 {
            let prev = t[j - 1][i];
            t[j][i] = (prev >> 8) ^ t[0][(prev & 0xFF) as usize];
            i += 1;
        }
        j += 1;
    }
    t
};

/// The CRC register `c` (not complemented) after `data`, by slicing-by-8.
fn update_tables(mut c: u32, data: &[u8]) -> u32 {
    let t = &CRC_TABLES;
    let mut chunks = data.chunks_exact(8);
    for b in &mut chunks {
        let lo = c ^ u32::from_le_bytes([b[0], b[1], b[2], b[3]]);
        let hi = u32::from_le_bytes([b[4], b[5], b[6], b[7]]);
        c = t[7][(lo & 0xFF) as usize]
            ^ t[6][((lo >> 8) & 0xFF) as usize]
            ^ t[5][((lo >> 16) & 0xFF) as usize]
            ^ t[4][(lo >> 24) as usize]
            ^ t[3][(hi & 0xFF) as usize]
            ^ t[2][((hi >> 8) & 0xFF) as usize]
            ^ t[1][((hi >> 16) & 0xFF) as usize]
            ^ t[0][(hi >> 24) as usize];
    }
    for &b in chunks.remainder() {
        c = t[0][((c ^ b as u32) & 0xFF) as usize] ^ (c >> 8);
    }
    c
}

/// CRC-32 (IEEE 802.3), as used by ZIP.
pub fn crc32(data: &[u8]) -> u32 {
    #[cfg(all(feature = "std", target_arch = "x86_64", not(miri)))]
    if data.len() >= fold::MIN_LEN && std::is_x86_feature_detected!("pclmulqdq") {
        // SAFETY: the CPU supports PCLMULQDQ (checked at run time; SSE2 is part of x86-64).
        return unsafe { fold::crc32(data) };
    }
    update_tables(0xFFFF_FFFF, data) ^ 0xFFFF_FFFF
}

/// `a·b mod P` for polynomials over GF(2) in the reflected representation of
/// [`crc32`] (bit 31 is `x⁰`).
const fn mul_mod_p(a: u32, mut b: u32) -> u32 {
    let mut m = 1u32 << 31;
    let mut p = 0u32;
    while m != 0 {
        if a & m != 0 {
            p ^= b;
        }
        m >>= 1;
        b = if b & 1 != 0 {
            (b >> 1) ^ 0xEDB8_8320
        } else {
            b >> 1
        };
    }
    p
}

/// `x^(8·bytes) mod P` (reflected), by squaring.
const fn x_pow_bytes(mut bytes: u64) -> u32 {
    let mut p = 1u32 << 31; // x⁰
    let mut sq = 1u32 << 23; // x⁸: one byte
    while bytes != 0 {
        if bytes & 1 != 0 {
            p = mul_mod_p(sq, p);
        }
        sq = mul_mod_p(sq, sq);
        bytes >>= 1;
    }
    p
}

/// The CRC-32 of `a ‖ b` from `crc32(a)`, `crc32(b)` and the length of `b` (the CRC is
/// linear over GF(2): the first part's remainder is carried past `b`'s bits, as zlib's
/// `crc32_combine`).
pub fn crc32_combine(crc_a: u32, crc_b: u32, len_b: usize) -> u32 {
    mul_mod_p(x_pow_bytes(len_b as u64), crc_a) ^ crc_b
}

/// [`crc32`] of a large buffer in two halves on two threads when `threads ≥ 2` (the
/// `parallel` feature), combined with [`crc32_combine`]: the same value.
pub fn crc32_threads(data: &[u8], threads: usize) -> u32 {
    if threads < 2 || data.len() < (1 << 20) {
        return crc32(data);
    }
    let (a, b) = data.split_at(data.len() / 2);
    let (ca, cb) = crate::par::join(threads, || crc32(a), || crc32(b));
    crc32_combine(ca, cb, b.len())
}

/// The fold constant for a distance of `bits` (a multiple of 8): `x^bits mod P`, reflected
/// and shifted left by one, so that a carry-less product of a 64-bit message half with it
/// lands in a 128-bit register the way the message's next 128 bits lie (module docs).
#[cfg_attr(
    not(all(feature = "std", target_arch = "x86_64", not(miri))),
    allow(dead_code)
)]
const fn fold_constant(bits: u64) -> u64 {
    (x_pow_bytes(bits / 8) as u64) << 1
}

#[cfg(all(feature = "std", target_arch = "x86_64", not(miri)))]
mod fold {
    use core::arch::x86_64::{
        __m128i, _mm_clmulepi64_si128, _mm_cvtsi32_si128, _mm_loadu_si128, _mm_set_epi64x,
        _mm_storeu_si128, _mm_xor_si128,
    };

    /// Shortest input folded (four 16-byte blocks); shorter ones use the tables.
    pub(super) const MIN_LEN: usize = 64;

    /// Constants for a fold over 512 bits (four accumulators ahead): the first (higher)
    /// 64-bit half times `x^(512+32)`, the second times `x^(512−32)`.
    const K512: (u64, u64) = (super::fold_constant(544), super::fold_constant(480));
    /// The same for 128 bits (one accumulator into the next).
    const K128: (u64, u64) = (super::fold_constant(160), super::fold_constant(96));

    /// `x` carried 128 or 512 bits ahead (`k` from [`K128`] / [`K512`]).
    #[inline]
    #[target_feature(enable = "pclmulqdq")]
    unsafe fn advance(x: __m128i, k: __m128i) -> __m128i {
        _mm_xor_si128(
            _mm_clmulepi64_si128::<0x00>(x, k),
            _mm_clmulepi64_si128::<0x11>(x, k),
        )
    }

    /// [`super::crc32`] of `data` (`len ≥ MIN_LEN`) by folding.
    ///
    /// # Safety
    /// The CPU must support PCLMULQDQ.
    #[target_feature(enable = "pclmulqdq")]
    pub(super) unsafe fn crc32(data: &[u8]) -> u32 {
        debug_assert!(data.len() >= MIN_LEN);
        // SAFETY (every load below): each reads 16 bytes inside `data` (offsets checked
        // against its length); unaligned loads are allowed.
        let load = |at: usize| -> __m128i {
            debug_assert!(at + 16 <= data.len());
            unsafe { _mm_loadu_si128(data.as_ptr().add(at) as *const __m128i) }
        };
        let k512 = _mm_set_epi64x(K512.1 as i64, K512.0 as i64);
        let k128 = _mm_set_epi64x(K128.1 as i64, K128.0 as i64);
        // The initial register value 0xFFFFFFFF enters as the first four bytes' complement.
        let mut x0 = _mm_xor_si128(load(0), _mm_cvtsi32_si128(-1));
        let mut x1 = load(16);
        let mut x2 = load(32);
        let mut x3 = load(48);
        let mut at = 64;
        while at + 64 <= data.len() {
            x0 = _mm_xor_si128(advance(x0, k512), load(at));
            x1 = _mm_xor_si128(advance(x1, k512), load(at + 16));
            x2 = _mm_xor_si128(advance(x2, k512), load(at + 32));
            x3 = _mm_xor_si128(advance(x3, k512), load(at + 48));
            at += 64;
        }
        let mut x = _mm_xor_si128(advance(x0, k128), x1);
        x = _mm_xor_si128(advance(x, k128), x2);
        x = _mm_xor_si128(advance(x, k128), x3);
        while at + 16 <= data.len() {
            x = _mm_xor_si128(advance(x, k128), load(at));
            at += 16;
        }
        // `x ‖ tail` has the remainder of the whole message (initial value included):
        // finish with the tables from a zero register.
        let mut rest = [0u8; 16];
        // SAFETY: `rest` holds 16 bytes.
        unsafe { _mm_storeu_si128(rest.as_mut_ptr() as *mut __m128i, x) };
        let c = super::update_tables(0, &rest);
        super::update_tables(c, &data[at..]) ^ 0xFFFF_FFFF
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use alloc::vec::Vec;

    fn bytes(len: usize, seed: u32) -> Vec<u8> {
        (0..len as u32)
            .map(|i| (i.wrapping_add(seed).wrapping_mul(2_654_435_761) >> 13) as u8)
            .collect()
    }

    /// The definition, one bit at a time.
    fn bitwise(d: &[u8]) -> u32 {
        let mut c = 0xFFFF_FFFFu32;
        for &b in d {
            c ^= b as u32;
            for _ in 0..8 {
                c = if c & 1 != 0 {
                    (c >> 1) ^ 0xEDB8_8320
                } else {
                    c >> 1
                };
            }
        }
        !c
    }

    #[test]
    fn known_values() {
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
        assert_eq!(crc32(b""), 0);
        // 64 bytes of 0xFF and of zeros (the folding path's shortest input).
        assert_eq!(crc32(&[0u8; 64]), bitwise(&[0u8; 64]));
        assert_eq!(crc32(&[0xFFu8; 64]), bitwise(&[0xFFu8; 64]));
    }

    #[test]
    fn fold_constants_are_the_published_ones() {
        // The constants of Intel's paper and Linux's crc32-pclmul for the reflected
        // polynomial, computed here from P.
        assert_eq!(fold_constant(544), 0x1_5444_2bd4);
        assert_eq!(fold_constant(480), 0x1_c6e4_1596);
        assert_eq!(fold_constant(160), 0x1_7519_97d0);
        assert_eq!(fold_constant(96), 0x0_ccaa_009e);
    }

    #[test]
    fn every_length_and_offset_against_the_bitwise_definition() {
        let data = bytes(700, 7);
        for start in 0..16 {
            for len in (0..=300).chain([511, 512, 513, 640, 684]) {
                if start + len > data.len() {
                    continue;
                }
                let d = &data[start..start + len];
                assert_eq!(crc32(d), bitwise(d), "start {start} len {len}");
                assert_eq!(
                    update_tables(0xFFFF_FFFF, d) ^ 0xFFFF_FFFF,
                    bitwise(d),
                    "tables, start {start} len {len}"
                );
            }
        }
    }

    #[test]
    fn folding_equals_the_tables_on_large_inputs() {
        for (len, seed) in [(1_000_003, 1), (4_194_304, 2), (65_536 + 48, 3)] {
            let d = bytes(len, seed);
            assert_eq!(
                crc32(&d),
                update_tables(0xFFFF_FFFF, &d) ^ 0xFFFF_FFFF,
                "{len}"
            );
        }
    }

    #[test]
    fn combine_and_threads() {
        let data = bytes(3_000_000, 0);
        let whole = crc32(&data);
        for cut in [0, 1, 7, 8, 1000, 1 << 20, data.len() - 3, data.len()] {
            let (a, b) = data.split_at(cut);
            assert_eq!(
                crc32_combine(crc32(a), crc32(b), b.len()),
                whole,
                "cut {cut}"
            );
        }
        assert_eq!(crc32_threads(&data, 2), whole);
        assert_eq!(crc32_threads(&data[..100], 2), crc32(&data[..100]));
    }
}
