//! Triangular solves with an [`Ldlt`]: `x ← (L D Lᴴ)⁻¹ x` in the original ordering.
//!
//! `work` is caller-provided scratch (`n` scalars for one vector, `n·b` for a block) so
//! that repeated solves inside an iteration never allocate.

use super::Ldlt;
use crate::error::{Error, Result};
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
        let cp = &self.sym.col_ptr;
        // Forward: L z = x.
        for i in 0..n {
            let (head, tail) = z.split_at_mut((i + 1) * b);
            let zi = &head[i * b..];
            for p in cp[i]..cp[i + 1] {
                let r = self.row_idx[p];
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
        // Backward: Lᴴ x = z.
        for i in (0..n).rev() {
            let (head, tail) = z.split_at_mut((i + 1) * b);
            let zi = &mut head[i * b..];
            for p in cp[i]..cp[i + 1] {
                let r = self.row_idx[p];
                let l = self.values[p].conj();
                let zr = &tail[(r - i - 1) * b..(r - i) * b];
                for c in 0..b {
                    zi[c] -= l * zr[c];
                }
            }
        }
        for k in 0..n {
            let dst = self.sym.perm[k] * b;
            x[dst..dst + b].copy_from_slice(&z[k * b..(k + 1) * b]);
        }
        Ok(())
    }
}
