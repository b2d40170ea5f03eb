//! Triangular solves with an [`Ldlt`]: `x ← (L D Lᴴ)⁻¹ x` in the original ordering.
//!
//! `work` is caller-provided scratch (`n` scalars for one vector, `n·b` for a block) so
//! that repeated solves inside an iteration never allocate.

use super::Ldlt;
use crate::error::{Error, Result};
use crate::multiversion::multiversion;
use crate::scalar::Scalar;

impl<T: Scalar> Ldlt<T> {
    /// Scratch size (in scalars) of [`Ldlt::solve_block_in_place`] for `b` right-hand sides.
    pub fn solve_req(&self, b: usize) -> usize {
        self.sym.n * b
    }

    /// Solves `A x = rhs` in place for one vector; `work` needs `n` scalars.
    pub fn solve_in_place(&self, x: &mut [T], work: &mut [T]) -> Result<()> {
        self.solve_block_in_place(x, 1, work)
    }

    /// Solves for `b` right-hand sides stored row-major (`x[i*b + c]`, `n × b`);
    /// `work` needs `n·b` scalars.
    pub fn solve_block_in_place(&self, x: &mut [T], b: usize, work: &mut [T]) -> Result<()> {
        let n = self.sym.n;
        if x.len() != n * b || work.len() < n * b {
            return Err(Error::ShapeMismatch {
                what: "LDLT solve block",
                expected: n * b,
                got: x.len().min(work.len()),
            });
        }
        let z = &mut work[..n * b];
        for k in 0..n {
            let src = self.sym.perm[k] * b;
            z[k * b..(k + 1) * b].copy_from_slice(&x[src..src + b]);
        }
        substitute_auto(self, z, b);
        for k in 0..n {
            let dst = self.sym.perm[k] * b;
            x[dst..dst + b].copy_from_slice(&z[k * b..(k + 1) * b]);
        }
        Ok(())
    }

    /// Solves `A y_c = diag(scale) x_c` for `b` right-hand sides stored column-major
    /// (`x[c*n + i]`, `n × b`) into `y` (column-major too): the scaling, the permutation
    /// and the interleaving into rows are one pass, and so are their inverses (the same
    /// bits as scaling, transposing and calling [`Ldlt::solve_block_in_place`]). `work`
    /// needs `n·b` scalars.
    pub fn solve_columns_scaled(
        &self,
        x: &[T],
        scale: &[T::Real],
        y: &mut [T],
        b: usize,
        work: &mut [T],
    ) -> Result<()> {
        let n = self.sym.n;
        if x.len() < n * b || y.len() < n * b || work.len() < n * b || scale.len() != n {
            return Err(Error::ShapeMismatch {
                what: "LDLT column solve",
                expected: n * b,
                got: x.len().min(y.len()).min(work.len()),
            });
        }
        let z = &mut work[..n * b];
        for (k, &src) in self.sym.perm.iter().enumerate() {
            let s = scale[src];
            for c in 0..b {
                z[k * b + c] = x[c * n + src].scale(s);
            }
        }
        substitute_auto(self, z, b);
        for (k, &dst) in self.sym.perm.iter().enumerate() {
            for c in 0..b {
                y[c * n + dst] = z[k * b + c];
            }
        }
        Ok(())
    }

    /// The substitution for `b` right-hand sides: a fixed-width copy for 1, 2, 4 and 8.
    #[inline(always)]
    fn substitute_any(&self, z: &mut [T], b: usize) {
        match b {
            1 => self.substitute_fixed::<1>(z),
            2 => self.substitute_fixed::<2>(z),
            4 => self.substitute_fixed::<4>(z),
            8 => self.substitute_fixed::<8>(z),
            _ => self.substitute(z, b),
        }
    }

    /// `z ← (L D Lᴴ)⁻¹ z` in the permuted ordering, `b` interleaved right-hand sides.
    #[inline(always)]
    fn substitute(&self, z: &mut [T], b: usize) {
        let n = self.sym.n;
        let cp = &self.sym.col_ptr;
        // Forward: L z = x.
        for i in 0..n {
            let (head, tail) = z.split_at_mut((i + 1) * b);
            let zi = &head[i * b..];
            for p in cp[i]..cp[i + 1] {
                let r = self.sym.row_idx[p] as usize;
                let l = self.values[p];
                let zr = &mut tail[(r - i - 1) * b..(r - i) * b];
                for c in 0..b {
                    zr[c] -= l * zi[c];
                }
            }
        }
        // Diagonal.
        for i in 0..n {
            let inv = T::Real::ONE / self.d[i];
            for c in 0..b {
                z[i * b + c] = z[i * b + c].scale(inv);
            }
        }
        // Backward: Lᴴ x = z, each sum in four partial sums by entry index mod 4 (the
        // remainder into the first), as in `substitute_fixed`.
        for i in (0..n).rev() {
            let (head, tail) = z.split_at_mut((i + 1) * b);
            let zi = &mut head[i * b..];
            let (p0, p1) = (cp[i], cp[i + 1]);
            let body = p0 + (p1 - p0) / 4 * 4;
            for c in 0..b {
                let mut acc = [T::ZERO; 4];
                for p in p0..p1 {
                    let t = if p < body { (p - p0) % 4 } else { 0 };
                    let r = self.sym.row_idx[p] as usize;
                    acc[t] += self.values[p].conj() * tail[(r - i - 1) * b + c];
                }
                zi[c] -= (acc[0] + acc[1]) + (acc[2] + acc[3]);
            }
        }
    }

    /// [`Ldlt::substitute`] for a block size known at compile time: each row's `B` values
    /// live in registers (the same operations in the same order, so the same results).
    #[inline(always)]
    fn substitute_fixed<const B: usize>(&self, z: &mut [T]) {
        let cp = &self.sym.col_ptr;
        let (z, _) = z.as_chunks_mut::<B>();
        let n = z.len();
        // Every stored row index is below `n` (written by the factorisation for rows
        // `k < n`, and `z` holds `n` rows: checked by the caller), so the hot loops index
        // `z` unchecked.
        debug_assert!(self.sym.row_idx.iter().all(|&r| (r as usize) < n));
        // Forward: L z = x.
        for i in 0..n {
            let zi = z[i];
            let (rows, vals) = (
                &self.sym.row_idx[cp[i]..cp[i + 1]],
                &self.values[cp[i]..cp[i + 1]],
            );
            for (&r, &l) in rows.iter().zip(vals) {
                // SAFETY: r < n = z.len() (see above).
                let zr = unsafe { z.get_unchecked_mut(r as usize) };
                for c in 0..B {
                    zr[c] -= l * zi[c];
                }
            }
        }
        // Diagonal.
        for i in 0..n {
            let inv = T::Real::ONE / self.d[i];
            for c in 0..B {
                z[i][c] = z[i][c].scale(inv);
            }
        }
        // Backward: Lᴴ x = z.
        for i in (0..n).rev() {
            let (rows, vals) = (
                &self.sym.row_idx[cp[i]..cp[i + 1]],
                &self.values[cp[i]..cp[i + 1]],
            );
            // Four partial sums (entries by index mod 4): four dependency chains instead of one.
            let mut acc = [[T::ZERO; B]; 4];
            let (rc, rr) = rows.as_chunks::<4>();
            let (vc, vr) = vals.as_chunks::<4>();
            for (r2, l2) in rc.iter().zip(vc) {
                for t in 0..4 {
                    let l = l2[t].conj();
                    // SAFETY: r < n = z.len() (see above).
                    let zr = unsafe { *z.get_unchecked(r2[t] as usize) };
                    for c in 0..B {
                        acc[t][c] += l * zr[c];
                    }
                }
            }
            for (&r, &l) in rr.iter().zip(vr) {
                // SAFETY: as above.
                let zr = unsafe { *z.get_unchecked(r as usize) };
                for c in 0..B {
                    acc[0][c] += l.conj() * zr[c];
                }
            }
            let mut zi = z[i];
            for c in 0..B {
                zi[c] -= (acc[0][c] + acc[1][c]) + (acc[2][c] + acc[3][c]);
            }
            z[i] = zi;
        }
    }
}

multiversion! {
    /// [`Ldlt::substitute_any`] compiled for AVX-512F or AVX2 + FMA where the CPU has them
    /// (the same operations in the same order, so the same bits: Rust neither contracts
    /// multiply-adds nor reorders sums; 5k-vertex FAUST_r on an AMD EPYC without AVX-512,
    /// one block-of-4 application 108 → 86 µs per vector).
    fn substitute_auto<T: Scalar>(f: &Ldlt<T>, z: &mut [T], b: usize) => substitute_impl
}

/// The body of [`substitute_auto`].
#[inline(always)]
fn substitute_impl<T: Scalar>(f: &Ldlt<T>, z: &mut [T], b: usize) {
    f.substitute_any(z, b)
}
