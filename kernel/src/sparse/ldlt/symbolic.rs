//! Symbolic phase: ordering, elimination tree, the pattern of `L` and its supernodes.
//!
//! The elimination tree and the column counts come from Liu's row-by-row traversal (the
//! reach of row `k` of `A` in the tree is the pattern of row `k` of `L`; Davis, *Direct
//! Methods for Sparse Linear Systems*, SIAM 2006, §4.1). A *fundamental supernode* is a maximal run of
//! columns `j, j+1, …` where each is the only child of the next in the tree and the counts
//! fall by one (`parent(j) = j+1`, `|L_{*j}| = |L_{*,j+1}| + 1`): the columns then share one
//! dense pattern, so the numeric phase factors each supernode as one dense frontal matrix
//! (see [`numeric`](super::numeric)). The rows below supernode `s` are those of `A` in its
//! columns and those below its children, past its last column; every column's row
//! indices (ascending) follow from them. Supernodes are visited in a postorder of their tree,
//! so the frontal method's update matrices form a stack whose size is computed here.

use crate::error::{Error, Result};
use crate::scalar::Scalar;
use crate::sparse::ordering::nested_dissection;
use crate::sparse::Csr;
use alloc::sync::Arc;
use alloc::vec::Vec;

/// No parent in the elimination tree.
pub(crate) const NONE: usize = usize::MAX;

/// The pattern-only part of an LDLᴴ factorisation. It is shared, not copied, by its
/// clones (every factorisation with the same pattern holds one: the shift-invert solver
/// makes several per problem).
#[derive(Clone, Debug, PartialEq)]
pub struct LdltSymbolic(Arc<Symbolic>);

impl core::ops::Deref for LdltSymbolic {
    type Target = Symbolic;
    fn deref(&self) -> &Symbolic {
        &self.0
    }
}

/// The arrays of an [`LdltSymbolic`].
#[derive(Debug, PartialEq)]
pub struct Symbolic {
    pub(crate) n: usize,
    /// `perm[new] = old`.
    pub(crate) perm: Vec<usize>,
    /// `pinv[old] = new`.
    pub(crate) pinv: Vec<usize>,
    /// Elimination tree (`NONE` at roots).
    pub(crate) parent: Vec<usize>,
    /// Column pointers of `L` (`n + 1`).
    pub(crate) col_ptr: Vec<usize>,
    /// Row indices of `L` by column (strictly below the diagonal, ascending), 32-bit: the
    /// solves stream them with the values (12 bytes per entry instead of 16).
    pub(crate) row_idx: Vec<u32>,
    /// Supernode `s` is the columns `sn_start[s]..sn_start[s + 1]` (`n_supernodes + 1`).
    pub(crate) sn_start: Vec<usize>,
    /// Supernodes in a postorder of the supernodal elimination tree.
    pub(crate) sn_post: Vec<usize>,
    /// Number of children of each supernode in that tree.
    pub(crate) sn_children: Vec<usize>,
    /// Order of the largest frontal matrix (a supernode's columns plus the rows below).
    pub(crate) max_front: usize,
    /// Scalars of the update-matrix stack of the frontal factorisation.
    pub(crate) stack_len: usize,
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
        if u32::try_from(n).is_err() {
            return Err(Error::InvalidParameter {
                what: "LDLT of a matrix with 2³² rows or more (32-bit row indices)",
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
        let (sn_start, sn_post, sn_children, max_front, stack_len) = supernodes(&parent, &lnz)?;
        let row_idx = supernodal_pattern(a, &perm, &pinv, &parent, &col_ptr, &sn_start)?;
        Ok(LdltSymbolic(Arc::new(Symbolic {
            n,
            perm,
            pinv,
            parent,
            col_ptr,
            row_idx,
            sn_start,
            sn_post,
            sn_children,
            max_front,
            stack_len,
            pattern: pattern_fingerprint(a),
        })))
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

/// Supernodes of an elimination tree with column counts `lnz` (below the diagonal):
/// `(starts, postorder, children counts, largest front, update-stack length)`.
#[allow(clippy::type_complexity)]
fn supernodes(
    parent: &[usize],
    lnz: &[usize],
) -> Result<(Vec<usize>, Vec<usize>, Vec<usize>, usize, usize)> {
    let n = parent.len();
    let mut start = Vec::new();
    let mut of_col = alloc::vec![0usize; n];
    for j in 0..n {
        if j == 0 || !(parent[j - 1] == j && lnz[j - 1] == lnz[j] + 1) {
            start.push(j);
        }
        of_col[j] = start.len() - 1;
    }
    let ns = start.len();
    start.push(n);
    // Supernodal tree: the parent of a supernode holds the parent of its last column.
    let sp: Vec<usize> = (0..ns)
        .map(|s| match parent[start[s + 1] - 1] {
            NONE => NONE,
            p => of_col[p],
        })
        .collect();
    // Children lists (ascending), then an iterative depth-first postorder from each root.
    let mut head = alloc::vec![NONE; ns];
    let mut next = alloc::vec![NONE; ns];
    let mut children = alloc::vec![0usize; ns];
    for s in (0..ns).rev() {
        if sp[s] != NONE {
            next[s] = head[sp[s]];
            head[sp[s]] = s;
            children[sp[s]] += 1;
        }
    }
    let mut post = Vec::with_capacity(ns);
    let mut stack = Vec::new();
    for root in (0..ns).filter(|&s| sp[s] == NONE) {
        stack.push(root);
        while let Some(&s) = stack.last() {
            match head[s] {
                NONE => {
                    post.push(s);
                    stack.pop();
                }
                c => {
                    head[s] = next[c];
                    stack.push(c);
                }
            }
        }
    }
    // The update stack: each supernode pops its children's update matrices and pushes its
    // own (order = the rows below the supernode).
    let mut sizes: Vec<usize> = Vec::new();
    let (mut top, mut peak, mut front) = (0usize, 0usize, 0usize);
    for &s in &post {
        for _ in 0..children[s] {
            top -= sizes.pop().unwrap_or(0);
        }
        let below = lnz[start[s + 1] - 1];
        front = front.max(start[s + 1] - start[s] + below);
        let u = below.checked_mul(below).ok_or(Error::OutOfMemory)?;
        top = top.checked_add(u).ok_or(Error::OutOfMemory)?;
        sizes.push(u);
        peak = peak.max(top);
    }
    front.checked_mul(front).ok_or(Error::OutOfMemory)?;
    Ok((start, post, children, front, peak))
}

/// Row indices of `L` by column, from the supernodes: the rows below supernode `s`
/// (columns `f..l`) are the rows `> l − 1` of `A`'s columns `f..l` (in the permuted order)
/// and of the rows below its children; column `j` of `s` holds `j+1..l` and then those.
fn supernodal_pattern<T: Scalar>(
    a: &Csr<T>,
    perm: &[usize],
    pinv: &[usize],
    parent: &[usize],
    col_ptr: &[usize],
    start: &[usize],
) -> Result<Vec<u32>> {
    let n = perm.len();
    let mut row_idx = Vec::new();
    row_idx.try_reserve_exact(col_ptr[n])?;
    row_idx.resize(col_ptr[n], 0);
    // Children of each supernode (by the last column's parent), as linked lists.
    let ns = start.len() - 1;
    let mut of_col = alloc::vec![0usize; n];
    for s in 0..ns {
        of_col[start[s]..start[s + 1]].fill(s);
    }
    let mut head = alloc::vec![NONE; ns];
    let mut next = alloc::vec![NONE; ns];
    for s in (0..ns).rev() {
        let p = parent[start[s + 1] - 1];
        if p != NONE {
            let q = of_col[p];
            next[s] = head[q];
            head[q] = s;
        }
    }
    let mut mark = alloc::vec![NONE; n];
    let mut rows: Vec<usize> = Vec::new();
    for s in 0..ns {
        let (f, l) = (start[s], start[s + 1]);
        rows.clear();
        for j in f..l {
            for &c in a.row(perm[j]).0 {
                let i = pinv[c];
                if i >= l && mark[i] != s {
                    mark[i] = s;
                    rows.push(i);
                }
            }
        }
        let mut c = head[s];
        while c != NONE {
            let cl = start[c + 1];
            for q in col_ptr[cl - 1]..col_ptr[cl] {
                let i = row_idx[q] as usize;
                if i >= l && mark[i] != s {
                    mark[i] = s;
                    rows.push(i);
                }
            }
            c = next[c];
        }
        rows.sort_unstable();
        for j in f..l {
            let (p0, p1) = (col_ptr[j], col_ptr[j + 1]);
            if p1 - p0 != (l - 1 - j) + rows.len() {
                return Err(Error::InvalidParameter {
                    what: "LDLT analysis: supernode pattern disagrees with the column counts",
                });
            }
            let col = &mut row_idx[p0..p1];
            for (t, x) in col[..l - 1 - j].iter_mut().enumerate() {
                *x = (j + 1 + t) as u32;
            }
            for (x, &r) in col[l - 1 - j..].iter_mut().zip(&rows) {
                *x = r as u32;
            }
        }
    }
    Ok(row_idx)
}
