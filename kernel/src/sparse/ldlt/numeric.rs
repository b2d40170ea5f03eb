//! Numeric phase: the up-looking LDLᴴ.
//!
//! For each `k`, with `a` the lower part of row `k` of `PAPᵀ` (conjugated, i.e. the upper
//! part of column `k`), solve `L y = a` over the elimination-tree reach of `a`; then
//! `L_kj = conj(y_j / d_j)` and `d_k = a_kk − Σ_j L_kj y_j` (real).

use super::symbolic::LdltSymbolic;
use crate::error::{Error, Result};
use crate::multiversion::multiversion;
use crate::scalar::{Real, Scalar};
use crate::sparse::Csr;
use alloc::vec::Vec;

/// A numeric LDLᴴ factorisation (owns its [`LdltSymbolic`]).
#[derive(Clone, Debug)]
pub struct Ldlt<T: Scalar> {
    pub(crate) sym: LdltSymbolic,
    pub(crate) row_idx: Vec<usize>,
    pub(crate) values: Vec<T>,
    pub(crate) d: Vec<T::Real>,
    negative: usize,
    min_ratio: f64,
}

impl<T: Scalar> Ldlt<T> {
    /// Factors `A + diag(shift)` (a `shift` of `None` means zero) with the analysis `sym`.
    pub fn factor(sym: LdltSymbolic, a: &Csr<T>, shift: Option<&[T::Real]>) -> Result<Self> {
        let nnz = sym.nnz_l();
        let mut row_idx = Vec::new();
        row_idx.try_reserve_exact(nnz)?;
        row_idx.resize(nnz, 0);
        let mut values = Vec::new();
        values.try_reserve_exact(nnz)?;
        values.resize(nnz, T::ZERO);
        let n = sym.n;
        let mut f = Ldlt {
            sym,
            row_idx,
            values,
            d: alloc::vec![T::Real::ZERO; n],
            negative: 0,
            min_ratio: f64::INFINITY,
        };
        f.refactor(a, shift)?;
        Ok(f)
    }

    /// Recomputes the numeric factor for new values with the same pattern.
    pub fn refactor(&mut self, a: &Csr<T>, shift: Option<&[T::Real]>) -> Result<()> {
        let n = self.sym.n;
        if a.nrows() != n || a.ncols() != n {
            return Err(Error::ShapeMismatch {
                what: "LDLT refactor matrix size",
                expected: n,
                got: a.nrows(),
            });
        }
        if let Some(s) = shift {
            if s.len() != n {
                return Err(Error::ShapeMismatch {
                    what: "LDLT diagonal shift",
                    expected: n,
                    got: s.len(),
                });
            }
        }
        numeric_auto(self, a, shift)
    }

    /// The up-looking numeric phase (see the module docs).
    #[inline(always)]
    fn numeric(&mut self, a: &Csr<T>, shift: Option<&[T::Real]>) -> Result<()> {
        let n = self.sym.n;
        let sym = &self.sym;
        let mut y = alloc::vec![T::ZERO; n];
        let mut pattern = alloc::vec![0usize; n];
        let mut flag = alloc::vec![usize::MAX; n];
        let mut lnz = alloc::vec![0usize; n];
        let mut negative = 0;
        let mut min_ratio = f64::INFINITY;
        for k in 0..n {
            let mut top = n;
            flag[k] = k;
            let (cols, vals) = a.row(sym.perm[k]);
            let mut rowmax = 0.0f64;
            for (&j, &v) in cols.iter().zip(vals) {
                rowmax = rowmax.max(v.abs2().to_f64());
                let mut i = sym.pinv[j];
                if i > k {
                    continue;
                }
                y[i] += v.conj();
                let mut len = 0;
                while flag[i] != k {
                    pattern[len] = i;
                    len += 1;
                    flag[i] = k;
                    i = sym.parent[i];
                }
                while len > 0 {
                    top -= 1;
                    len -= 1;
                    pattern[top] = pattern[len];
                }
            }
            if let Some(s) = shift {
                y[k] += T::from_real(s[sym.perm[k]]);
            }
            let mut dk = y[k].re();
            let akk = libm::sqrt(rowmax.max(dk.abs2().to_f64()));
            y[k] = T::ZERO;
            for &i in &pattern[top..n] {
                let yi = y[i];
                y[i] = T::ZERO;
                let start = sym.col_ptr[i];
                let end = start + lnz[i];
                let ys = &mut y[..n];
                for (&r, &l) in self.row_idx[start..end]
                    .iter()
                    .zip(&self.values[start..end])
                {
                    debug_assert!(r < n);
                    // SAFETY: the entries `start..end` of column `i` were stored by this
                    // call for rows `k' < k < n` (`lnz` restarts at 0), and `ys` has `n`
                    // elements. (The bounds check cost ~15 % of this, the factorisation's
                    // hot loop.)
                    let yr = unsafe { ys.get_unchecked_mut(r) };
                    *yr -= l * yi;
                }
                let l_ki = (yi.scale(T::Real::ONE / self.d[i])).conj();
                dk -= (l_ki * yi).re();
                self.row_idx[end] = k;
                self.values[end] = l_ki;
                lnz[i] += 1;
            }
            if !(dk.is_finite() && dk != T::Real::ZERO) {
                return Err(Error::SingularPivot { pivot: k });
            }
            if dk < T::Real::ZERO {
                negative += 1;
            }
            if akk > 0.0 {
                min_ratio = min_ratio.min(dk.abs().to_f64() / akk);
            }
            self.d[k] = dk;
        }
        self.negative = negative;
        self.min_ratio = min_ratio;
        Ok(())
    }

    /// The analysis this factor was built on.
    pub fn symbolic(&self) -> &LdltSymbolic {
        &self.sym
    }
    /// Gives back the analysis (to factor another matrix with the same pattern).
    pub fn into_symbolic(self) -> LdltSymbolic {
        self.sym
    }
    /// Number of negative pivots: by Sylvester's law, the number of negative eigenvalues.
    pub fn negative_pivots(&self) -> usize {
        self.negative
    }
    /// `min_k |d_k| / max_j |a_kj|` (row `k` of the shifted matrix): a tiny value means
    /// large multipliers, which matters for indefinite matrices (no pivoting is done).
    pub fn min_pivot_ratio(&self) -> f64 {
        self.min_ratio
    }
    /// The diagonal `D`, in elimination order.
    pub fn d(&self) -> &[T::Real] {
        &self.d
    }
    /// Number of stored entries of `L`.
    pub fn nnz_l(&self) -> usize {
        self.values.len()
    }
}

multiversion! {
    /// [`Ldlt::numeric`] compiled for AVX-512F or AVX2 + FMA where the CPU has them (the
    /// same operations in the same order, so the same bits).
    fn numeric_auto<T: Scalar>(f: &mut Ldlt<T>, a: &Csr<T>, shift: Option<&[T::Real]>) -> Result<()>
        => numeric_impl
}

/// The body of [`numeric_auto`].
#[inline(always)]
fn numeric_impl<T: Scalar>(f: &mut Ldlt<T>, a: &Csr<T>, shift: Option<&[T::Real]>) -> Result<()> {
    f.numeric(a, shift)
}
