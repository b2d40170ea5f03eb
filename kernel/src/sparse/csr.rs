//! Compressed sparse row matrix.
//!
//! Row `i` holds the column indices `indices[indptr[i]..indptr[i+1]]`, strictly increasing,
//! and the values `data[..]` at the same positions — the layout of `scipy.sparse.csr_matrix`
//! with sorted indices, so it is written to `.npz` as is.

use crate::error::{Error, Result};
use crate::multiversion::multiversion;
use crate::scalar::Scalar;
use alloc::vec::Vec;

/// A sparse matrix in compressed-row form with sorted, unique column indices per row.
#[derive(Clone, Debug, PartialEq)]
pub struct Csr<T> {
    nrows: usize,
    ncols: usize,
    indptr: Vec<usize>,
    indices: Vec<usize>,
    data: Vec<T>,
}

impl<T: Scalar> Csr<T> {
    /// Builds a matrix from raw CSR arrays, checking every invariant
    /// (lengths, monotone `indptr`, sorted in-range unique indices).
    pub fn from_parts(
        nrows: usize,
        ncols: usize,
        indptr: Vec<usize>,
        indices: Vec<usize>,
        data: Vec<T>,
    ) -> Result<Self> {
        if indptr.len() != nrows + 1 {
            return Err(Error::ShapeMismatch {
                what: "CSR indptr",
                expected: nrows + 1,
                got: indptr.len(),
            });
        }
        if indices.len() != data.len() || indptr[nrows] != indices.len() || indptr[0] != 0 {
            return Err(Error::ShapeMismatch {
                what: "CSR indices/data",
                expected: indptr[nrows],
                got: indices.len().min(data.len()),
            });
        }
        for i in 0..nrows {
            let (a, b) = (indptr[i], indptr[i + 1]);
            if a > b || b > indices.len() {
                return Err(Error::ShapeMismatch {
                    what: "CSR indptr monotonicity",
                    expected: a,
                    got: b,
                });
            }
            for k in a..b {
                if indices[k] >= ncols || (k > a && indices[k] <= indices[k - 1]) {
                    return Err(Error::ShapeMismatch {
                        what: "CSR column index (sorted, unique, in range)",
                        expected: ncols,
                        got: indices[k],
                    });
                }
            }
        }
        Ok(Csr {
            nrows,
            ncols,
            indptr,
            indices,
            data,
        })
    }

    /// Builds from arrays already known to be valid (used by [`Triplets`](super::Triplets)).
    pub(crate) fn from_parts_unchecked(
        nrows: usize,
        ncols: usize,
        indptr: Vec<usize>,
        indices: Vec<usize>,
        data: Vec<T>,
    ) -> Self {
        debug_assert_eq!(indptr.len(), nrows + 1);
        debug_assert_eq!(indices.len(), data.len());
        Csr {
            nrows,
            ncols,
            indptr,
            indices,
            data,
        }
    }

    /// Number of rows.
    pub fn nrows(&self) -> usize {
        self.nrows
    }
    /// Number of columns.
    pub fn ncols(&self) -> usize {
        self.ncols
    }
    /// Number of stored entries (explicit zeros included).
    pub fn nnz(&self) -> usize {
        self.data.len()
    }
    /// Row pointer array (`nrows + 1` entries).
    pub fn indptr(&self) -> &[usize] {
        &self.indptr
    }
    /// Column indices of the stored entries.
    pub fn indices(&self) -> &[usize] {
        &self.indices
    }
    /// Values of the stored entries.
    pub fn data(&self) -> &[T] {
        &self.data
    }
    /// Mutable values (the pattern stays fixed).
    pub fn data_mut(&mut self) -> &mut [T] {
        &mut self.data
    }

    /// Column indices and values of row `i`.
    pub fn row(&self, i: usize) -> (&[usize], &[T]) {
        let (a, b) = (self.indptr[i], self.indptr[i + 1]);
        (&self.indices[a..b], &self.data[a..b])
    }

    /// The stored value at `(i, j)`, or `None` when `(i, j)` is outside the pattern.
    pub fn get(&self, i: usize, j: usize) -> Option<T> {
        if i >= self.nrows {
            return None;
        }
        let (cols, vals) = self.row(i);
        cols.binary_search(&j).ok().map(|k| vals[k])
    }

    /// The diagonal (zero where not stored).
    pub fn diagonal(&self) -> Vec<T> {
        let n = self.nrows.min(self.ncols);
        (0..n).map(|i| self.get(i, i).unwrap_or(T::ZERO)).collect()
    }

    /// `y = A·x`.
    pub fn mul_vec(&self, x: &[T], y: &mut [T]) -> Result<()> {
        check_len("x in A·x", self.ncols, x.len())?;
        check_len("y in A·x", self.nrows, y.len())?;
        for (i, yi) in y.iter_mut().enumerate() {
            let (cols, vals) = self.row(i);
            let mut s = T::ZERO;
            for (&j, &v) in cols.iter().zip(vals) {
                s += v * x[j];
            }
            *yi = s;
        }
        Ok(())
    }

    /// `Y = A·X` for a dense row-major block `X` (`ncols × k`) into `Y` (`nrows × k`).
    pub fn mul_dense(&self, x: &[T], k: usize, y: &mut [T]) -> Result<()> {
        check_len("X in A·X", self.ncols * k, x.len())?;
        check_len("Y in A·X", self.nrows * k, y.len())?;
        mul_dense_rows(self, x, k, y);
        Ok(())
    }

    /// The conjugate transpose `Aᴴ` (the transpose for real scalars).
    pub fn adjoint(&self) -> Csr<T> {
        let mut count = alloc::vec![0usize; self.ncols + 1];
        for &j in &self.indices {
            count[j + 1] += 1;
        }
        for j in 0..self.ncols {
            count[j + 1] += count[j];
        }
        let indptr = count.clone();
        let mut next = count;
        let mut indices = alloc::vec![0usize; self.nnz()];
        let mut data = alloc::vec![T::ZERO; self.nnz()];
        for i in 0..self.nrows {
            let (cols, vals) = self.row(i);
            for (&j, &v) in cols.iter().zip(vals) {
                let p = next[j];
                indices[p] = i;
                data[p] = v.conj();
                next[j] += 1;
            }
        }
        Csr::from_parts_unchecked(self.ncols, self.nrows, indptr, indices, data)
    }

    /// Largest `|A_ij − conj(A_ji)|` over the pattern of `A` and of `Aᴴ`; zero for an exactly
    /// Hermitian (symmetric, when real) matrix. Infinite when the matrix is not square.
    pub fn hermitian_defect(&self) -> f64 {
        use crate::scalar::Real;
        if self.nrows != self.ncols {
            return f64::INFINITY;
        }
        let mut worst = 0.0f64;
        for i in 0..self.nrows {
            let (cols, vals) = self.row(i);
            for (&j, &v) in cols.iter().zip(vals) {
                let t = self.get(j, i).unwrap_or(T::ZERO).conj();
                let d = (v - t).abs2().to_f64();
                worst = worst.max(libm::sqrt(d));
            }
        }
        worst
    }

    /// Whether every stored value is finite.
    pub fn all_finite(&self) -> bool {
        self.data.iter().all(|v| v.is_finite())
    }

    /// Converts the values with `f`, keeping the pattern.
    pub fn map<U: Scalar>(&self, f: impl Fn(T) -> U) -> Csr<U> {
        Csr {
            nrows: self.nrows,
            ncols: self.ncols,
            indptr: self.indptr.clone(),
            indices: self.indices.clone(),
            data: self.data.iter().map(|&v| f(v)).collect(),
        }
    }
}

fn check_len(what: &'static str, expected: usize, got: usize) -> Result<()> {
    if expected == got {
        Ok(())
    } else {
        Err(Error::ShapeMismatch {
            what,
            expected,
            got,
        })
    }
}

multiversion! {
    /// `Y ← A·X` for row-major `X` (`ncols × k`) and `Y` (`nrows × k`) (lengths checked by
    /// the caller), compiled for AVX-512F or AVX2 where the CPU has them (each row of `X`
    /// times an entry is a `k`-wide vector operation; the same bits).
    fn mul_dense_rows<T: Scalar>(a: &Csr<T>, x: &[T], k: usize, y: &mut [T]) => mul_dense_rows_impl
}

/// The body of [`mul_dense_rows`].
#[inline(always)]
fn mul_dense_rows_impl<T: Scalar>(a: &Csr<T>, x: &[T], k: usize, y: &mut [T]) {
    for i in 0..a.nrows {
        let yi = &mut y[i * k..(i + 1) * k];
        yi.fill(T::ZERO);
        let (cols, vals) = a.row(i);
        for (&j, &v) in cols.iter().zip(vals) {
            let xj = &x[j * k..(j + 1) * k];
            for (a, &b) in yi.iter_mut().zip(xj) {
                *a += v * b;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sparse::Triplets;
    use num_complex::Complex64;

    fn small() -> Csr<f64> {
        let mut t = Triplets::new(3, 3);
        t.push(0, 0, 2.0);
        t.push(0, 2, -1.0);
        t.push(1, 1, 3.0);
        t.push(2, 0, -1.0);
        t.push(2, 2, 4.0);
        t.push(2, 2, 1.0);
        t.into_csr()
    }

    #[test]
    fn products_match_dense() {
        let a = small();
        let dense = [[2.0, 0.0, -1.0], [0.0, 3.0, 0.0], [-1.0, 0.0, 5.0]];
        let x = [1.0, -2.0, 0.5];
        let mut y = [0.0; 3];
        a.mul_vec(&x, &mut y).unwrap();
        for i in 0..3 {
            let e: f64 = (0..3).map(|j| dense[i][j] * x[j]).sum();
            assert!((y[i] - e).abs() < 1e-15);
        }
        let xb = [1.0, 0.0, -2.0, 1.0, 0.5, 3.0];
        let mut yb = [0.0; 6];
        a.mul_dense(&xb, 2, &mut yb).unwrap();
        for i in 0..3 {
            for c in 0..2 {
                let e: f64 = (0..3).map(|j| dense[i][j] * xb[j * 2 + c]).sum();
                assert!((yb[i * 2 + c] - e).abs() < 1e-15);
            }
        }
        assert_eq!(a.hermitian_defect(), 0.0);
        assert!(a.mul_vec(&x[..2], &mut y).is_err());
    }

    #[test]
    fn adjoint_conjugates() {
        let mut t = Triplets::new(2, 3);
        t.push(0, 2, Complex64::new(1.0, 2.0));
        t.push(1, 0, Complex64::new(-3.0, 0.5));
        let a = t.into_csr();
        let h = a.adjoint();
        assert_eq!(h.nrows(), 3);
        assert_eq!(h.get(2, 0), Some(Complex64::new(1.0, -2.0)));
        assert_eq!(h.get(0, 1), Some(Complex64::new(-3.0, -0.5)));
        assert_eq!(h.adjoint(), a);
    }

    #[test]
    fn from_parts_rejects_bad_arrays() {
        assert!(Csr::<f64>::from_parts(2, 2, vec![0, 1, 2], vec![0, 5], vec![1.0, 1.0]).is_err());
        assert!(Csr::<f64>::from_parts(2, 2, vec![0, 2, 2], vec![1, 0], vec![1.0, 1.0]).is_err());
        assert!(Csr::<f64>::from_parts(2, 2, vec![0, 2], vec![0, 1], vec![1.0, 1.0]).is_err());
        assert!(Csr::<f64>::from_parts(2, 2, vec![0, 1, 2], vec![0, 1], vec![1.0, 1.0]).is_ok());
    }
}
