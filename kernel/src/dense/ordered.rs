//! Dense products summed in a fixed order: `O[i, c] ← O[i, c] + Σₛ L[s, i] · R[s, c]`, the
//! sum over `s` ascending, each product rounded before it is added (Rust never fuses a
//! multiply-add of its own), so every entry is the same bits as the plain triple loop's on
//! every platform and instruction set.
//!
//! The speed comes from the order of the *entries*, never of the sum: a tile of
//! `4 × 8` entries stays in registers while `s` runs (the compiler vectorises the tile's
//! columns, as [`multiversion!`](crate::multiversion) compiles it for AVX-512F, AVX2 and the
//! baseline), so `R`'s rows are read once per four rows of the output instead of once per row
//! and the output is read and written once per call instead of once per `s`. Edges take
//! narrower tiles (`4 × 4`, `4 × 1`, then single rows), the same sums in the same order.
//!
//! This is what ZoomOut's two small products (`correspondence::extract`) need: their results
//! decide a nearest-neighbour map, which must not depend on the machine.

use crate::multiversion::multiversion;

/// A matrix read through two strides: entry `(s, i)` at `data[s·ss + i·si]`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Strided<'a> {
    /// The entries.
    pub data: &'a [f64],
    /// Stride along the summed index `s`.
    pub ss: usize,
    /// Stride along the output's row index `i`.
    pub si: usize,
}

/// Output rows of the widest tile.
const TILE_ROWS: usize = 4;
/// Output columns of the widest tile (two AVX2 vectors of `f64`, one AVX-512 vector).
const TILE_COLS: usize = 8;

multiversion! {
    /// `out[i·ldo + c] += Σ_{s < len} l(s, i) · r[s·rs + c]` for `i < rows`, `c < cols`,
    /// `s` ascending, each product rounded before its addition (see the module docs).
    ///
    /// Panics when a slice is too short for the sizes and strides.
    pub(crate) fn add_products_ordered(
        l: Strided<'_>,
        r: &[f64],
        rs: usize,
        len: usize,
        rows: usize,
        cols: usize,
        out: &mut [f64],
        ldo: usize,
    ) => add_products_ordered_impl
}

/// The body of [`add_products_ordered`]: the output covered by tiles, widest first.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn add_products_ordered_impl(
    l: Strided<'_>,
    r: &[f64],
    rs: usize,
    len: usize,
    rows: usize,
    cols: usize,
    out: &mut [f64],
    ldo: usize,
) {
    let p = Product { l, r, rs, len };
    let full_rows = rows - rows % TILE_ROWS;
    for i0 in (0..full_rows).step_by(TILE_ROWS) {
        let mut c0 = 0;
        while c0 + TILE_COLS <= cols {
            p.tile::<TILE_ROWS, TILE_COLS>(i0, c0, out, ldo);
            c0 += TILE_COLS;
        }
        while c0 + 4 <= cols {
            p.tile::<TILE_ROWS, 4>(i0, c0, out, ldo);
            c0 += 4;
        }
        for c in c0..cols {
            p.tile::<TILE_ROWS, 1>(i0, c, out, ldo);
        }
    }
    for i in full_rows..rows {
        let mut c0 = 0;
        while c0 + TILE_COLS <= cols {
            p.tile::<1, TILE_COLS>(i, c0, out, ldo);
            c0 += TILE_COLS;
        }
        for c in c0..cols {
            p.tile::<1, 1>(i, c, out, ldo);
        }
    }
}

/// The two operands of one call.
struct Product<'a> {
    l: Strided<'a>,
    r: &'a [f64],
    rs: usize,
    len: usize,
}

impl Product<'_> {
    /// The `R × C` tile of the output at `(i0, c0)`, in registers while `s` runs.
    #[inline(always)]
    fn tile<const R: usize, const C: usize>(
        &self,
        i0: usize,
        c0: usize,
        out: &mut [f64],
        ldo: usize,
    ) {
        let mut acc = [[0.0f64; C]; R];
        for (i, a) in acc.iter_mut().enumerate() {
            a.copy_from_slice(&out[(i0 + i) * ldo + c0..][..C]);
        }
        let Strided { data: l, ss, si } = self.l;
        for s in 0..self.len {
            let rv: &[f64; C] = self.r[s * self.rs + c0..][..C]
                .try_into()
                .expect("a tile row of C entries");
            for (i, a) in acc.iter_mut().enumerate() {
                let lv = l[s * ss + (i0 + i) * si];
                for (o, &x) in a.iter_mut().zip(rv) {
                    *o += lv * x;
                }
            }
        }
        for (i, a) in acc.iter().enumerate() {
            out[(i0 + i) * ldo + c0..][..C].copy_from_slice(a);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_values::uniform;
    use alloc::vec::Vec;

    /// The plain triple loop, `s` innermost and ascending.
    #[allow(clippy::too_many_arguments)]
    fn plain(
        l: Strided<'_>,
        r: &[f64],
        rs: usize,
        len: usize,
        rows: usize,
        cols: usize,
        out: &mut [f64],
        ldo: usize,
    ) {
        for i in 0..rows {
            for c in 0..cols {
                let mut v = out[i * ldo + c];
                for s in 0..len {
                    v += l.data[s * l.ss + i * l.si] * r[s * rs + c];
                }
                out[i * ldo + c] = v;
            }
        }
    }

    /// Test values of magnitudes spread over 2^±20, so that the order of the sums shows in
    /// the bits.
    fn values(n: usize, seed: u64) -> Vec<f64> {
        let scales = uniform(n, seed ^ 0x9e37_79b9);
        uniform(n, seed)
            .iter()
            .zip(&scales)
            .map(|(u, s)| u * libm::exp2(libm::floor((s + 0.5) * 40.0) - 20.0))
            .collect()
    }

    #[test]
    fn same_bits_as_the_plain_loop_on_every_edge() {
        for &(rows, cols, len) in &[
            (1, 1, 1),
            (4, 8, 3),
            (5, 13, 7),
            (9, 30, 64),
            (7, 37, 5),
            (3, 2, 0),
        ] {
            for &(transposed, ldo_pad) in &[(false, 0), (true, 3)] {
                let ldo = cols + ldo_pad;
                // L either s-major (`ss = rows`, `si = 1`) or row-major (`ss = 1`, `si = len + 2`).
                let (ss, si, ln) = if transposed {
                    (1, len + 2, rows * (len + 2))
                } else {
                    (rows, 1, len * rows)
                };
                let ld = values(ln.max(1), 1 + rows as u64);
                let l = Strided { data: &ld, ss, si };
                let rs = cols + 1;
                let r = values((len * rs).max(1), 7 + cols as u64);
                let start = values(rows * ldo, 3);
                let (mut a, mut b) = (start.clone(), start);
                add_products_ordered(l, &r, rs, len, rows, cols, &mut a, ldo);
                plain(l, &r, rs, len, rows, cols, &mut b, ldo);
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(
                    bits(&a),
                    bits(&b),
                    "{rows} × {cols}, {len} terms, transposed {transposed}"
                );
            }
        }
    }
}
