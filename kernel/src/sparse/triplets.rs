//! Coordinate-format (COO) builder for [`Csr`] matrices.
//!
//! Entries are pushed in any order; [`Triplets::into_csr`] sorts them by row and column
//! and sums duplicates (a counting sort by row, then a stable sort of each row: duplicates
//! are summed in the order they were pushed), which is how
//! finite-element assembly scatters per-face contributions.

use super::Csr;
use crate::scalar::Scalar;
use alloc::vec::Vec;

/// A list of `(row, col, value)` entries of an `nrows × ncols` matrix.
#[derive(Clone, Debug)]
pub struct Triplets<T> {
    nrows: usize,
    ncols: usize,
    entries: Vec<(usize, usize, T)>,
}

impl<T: Scalar> Triplets<T> {
    /// An empty builder for an `nrows × ncols` matrix.
    pub fn new(nrows: usize, ncols: usize) -> Self {
        Triplets {
            nrows,
            ncols,
            entries: Vec::new(),
        }
    }

    /// An empty builder with room for `cap` entries.
    pub fn with_capacity(nrows: usize, ncols: usize, cap: usize) -> Self {
        Triplets {
            nrows,
            ncols,
            entries: Vec::with_capacity(cap),
        }
    }

    /// Adds `value` at `(row, col)`. Callers guarantee the indices are in range
    /// (they come from validated meshes); out-of-range entries are a logic error.
    pub fn push(&mut self, row: usize, col: usize, value: T) {
        debug_assert!(row < self.nrows && col < self.ncols);
        self.entries.push((row, col, value));
    }

    /// Converts to CSR, summing duplicate entries and keeping explicit zeros.
    pub fn into_csr(self) -> Csr<T> {
        let n = self.nrows;
        let mut indptr = alloc::vec![0usize; n + 1];
        for &(i, _, _) in &self.entries {
            indptr[i + 1] += 1;
        }
        for i in 0..n {
            indptr[i + 1] += indptr[i];
        }
        let mut next = indptr.clone();
        let mut buf: Vec<(usize, T)> = alloc::vec![(0, T::ZERO); self.entries.len()];
        for (i, j, v) in self.entries {
            buf[next[i]] = (j, v);
            next[i] += 1;
        }
        let mut out_ptr = Vec::with_capacity(n + 1);
        let mut indices = Vec::with_capacity(buf.len());
        let mut data = Vec::with_capacity(buf.len());
        out_ptr.push(0);
        for i in 0..n {
            let row = &mut buf[indptr[i]..indptr[i + 1]];
            crate::small_sort::sort_small_by_key(row, |e| e.0);
            let mut k = 0;
            while k < row.len() {
                let j = row[k].0;
                let mut s = row[k].1;
                k += 1;
                while k < row.len() && row[k].0 == j {
                    s += row[k].1;
                    k += 1;
                }
                indices.push(j);
                data.push(s);
            }
            out_ptr.push(indices.len());
        }
        Csr::from_parts_unchecked(self.nrows, self.ncols, out_ptr, indices, data)
    }
}
