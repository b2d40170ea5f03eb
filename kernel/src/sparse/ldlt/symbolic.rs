//! Symbolic phase: ordering, elimination tree, column counts.

use crate::error::{Error, Result};
use crate::scalar::Scalar;
use crate::sparse::ordering::nested_dissection;
use crate::sparse::Csr;
use alloc::vec::Vec;

/// No parent in the elimination tree.
pub(crate) const NONE: usize = usize::MAX;

/// The pattern-only part of an LDLᴴ factorisation.
#[derive(Clone, Debug, PartialEq)]
pub struct LdltSymbolic {
    pub(crate) n: usize,
    /// `perm[new] = old`.
    pub(crate) perm: Vec<usize>,
    /// `pinv[old] = new`.
    pub(crate) pinv: Vec<usize>,
    /// Elimination tree (`NONE` at roots).
    pub(crate) parent: Vec<usize>,
    /// Column pointers of `L` (`n + 1`).
    pub(crate) col_ptr: Vec<usize>,
    /// Fingerprint of the pattern analysed ([`pattern_fingerprint`]).
    pattern: u64,
}

/// A 64-bit fingerprint (FNV-1a over the words) of a matrix's shape and pattern.
fn pattern_fingerprint<T: Scalar>(a: &Csr<T>) -> u64 {
    let mut h = 0xcbf2_9ce4_8422_2325u64;
    let mut eat = |x: usize| {
        h ^= x as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    };
    eat(a.nrows());
    eat(a.ncols());
    for &p in a.indptr() {
        eat(p);
    }
    for &j in a.indices() {
        eat(j);
    }
    h
}

impl LdltSymbolic {
    /// Analyses the pattern of the square matrix `a` with a nested-dissection ordering.
    pub fn new<T: Scalar>(a: &Csr<T>) -> Result<Self> {
        if a.nrows() != a.ncols() {
            return Err(Error::ShapeMismatch {
                what: "LDLT of a non-square matrix",
                expected: a.nrows(),
                got: a.ncols(),
            });
        }
        let perm = nested_dissection(a);
        Self::with_ordering(a, perm)
    }

    /// Analyses the pattern of `a` with a given ordering (`perm[new] = old`).
    pub fn with_ordering<T: Scalar>(a: &Csr<T>, perm: Vec<usize>) -> Result<Self> {
        let n = a.nrows();
        if perm.len() != n || a.ncols() != n {
            return Err(Error::ShapeMismatch {
                what: "LDLT ordering length",
                expected: n,
                got: perm.len(),
            });
        }
        let mut pinv = alloc::vec![NONE; n];
        for (new, &old) in perm.iter().enumerate() {
            if old >= n || pinv[old] != NONE {
                return Err(Error::InvalidParameter {
                    what: "LDLT ordering is not a permutation",
                });
            }
            pinv[old] = new;
        }
        let mut parent = alloc::vec![NONE; n];
        let mut flag = alloc::vec![NONE; n];
        let mut lnz = alloc::vec![0usize; n];
        for k in 0..n {
            flag[k] = k;
            for &j in a.row(perm[k]).0 {
                let mut i = pinv[j];
                if i < k {
                    while flag[i] != k {
                        if parent[i] == NONE {
                            parent[i] = k;
                        }
                        lnz[i] += 1;
                        flag[i] = k;
                        i = parent[i];
                    }
                }
            }
        }
        let mut col_ptr = Vec::with_capacity(n + 1);
        col_ptr.push(0usize);
        for k in 0..n {
            let next = col_ptr[k].checked_add(lnz[k]).ok_or(Error::OutOfMemory)?;
            col_ptr.push(next);
        }
        Ok(LdltSymbolic {
            n,
            perm,
            pinv,
            parent,
            col_ptr,
            pattern: pattern_fingerprint(a),
        })
    }

    /// Matrix dimension.
    pub fn n(&self) -> usize {
        self.n
    }
    /// Number of stored entries of `L` (strictly lower part).
    pub fn nnz_l(&self) -> usize {
        self.col_ptr[self.n]
    }
    /// Whether this analysis was made for a matrix with the pattern of `a` (same size,
    /// same stored positions; compared by a 64-bit fingerprint), so that it can be reused
    /// for `a` (values are not looked at: a real and a complex matrix on the same mesh
    /// share one analysis).
    pub fn fits<T: Scalar>(&self, a: &Csr<T>) -> bool {
        a.nrows() == self.n && a.ncols() == self.n && pattern_fingerprint(a) == self.pattern
    }
    /// The ordering, `perm[new] = old`.
    pub fn perm(&self) -> &[usize] {
        &self.perm
    }
}
