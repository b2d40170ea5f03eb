//! Numeric phase: the multifrontal LDLᴴ over the supernodes of the analysis.
//!
//! For each supernode `s` (columns `f..l`, rows `R` below them; Duff and Reid's
//! multifrontal method, as in Davis, *Direct Methods for Sparse Linear Systems*, §11.3),
//! in a postorder of the supernodal tree:
//! 1. the dense frontal matrix `F` over the rows `f..l, R` gets the lower part of the
//!    columns `f..l` of `PAPᵀ` (with the diagonal shift) and, added at their rows, the
//!    update matrices of the children (popped from a stack);
//! 2. its first `l − f` columns are factored densely, `F = [L₁; L₂] D₁ [L₁; L₂]ᴴ + [0 0; 0 U]`
//!    (right-looking in blocks of [`NB`] columns: within a block one column at a time,
//!    then the rest of the front in one rank-`NB` update `F ← F − L D Lᴴ` by register tiles);
//! 3. the columns of `[L₁; L₂]` are the supernode's columns of `L` (stored by columns, as
//!    the pattern of the analysis), `D₁` its pivots, and the Schur complement `U` is pushed
//!    for the parent.
//!
//! The arithmetic is dense and contiguous; the pattern only places entries (the assembly
//! and the extend-add). Memory beside `L`: one front of the largest order and the update
//! stack, both sized by the analysis.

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
    pub(crate) values: Vec<T>,
    pub(crate) d: Vec<T::Real>,
    negative: usize,
    min_ratio: f64,
}

impl<T: Scalar> Ldlt<T> {
    /// Factors `A + diag(shift)` (a `shift` of `None` means zero) with the analysis `sym`.
    pub fn factor(sym: LdltSymbolic, a: &Csr<T>, shift: Option<&[T::Real]>) -> Result<Self> {
        let nnz = sym.nnz_l();
        let mut values = Vec::new();
        values.try_reserve_exact(nnz)?;
        values.resize(nnz, T::ZERO);
        let n = sym.n;
        let mut f = Ldlt {
            sym,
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

    /// The multifrontal numeric phase (see the module docs).
    #[inline(always)]
    fn numeric(&mut self, a: &Csr<T>, shift: Option<&[T::Real]>) -> Result<()> {
        let sym = &self.sym;
        let n = sym.n;
        let mf = sym.max_front;
        let mut front = alloc::vec![T::ZERO; mf * mf];
        let mut stack = alloc::vec![T::ZERO; sym.stack_len];
        // Supernodes whose update matrices are on the stack (their ids, in push order).
        let mut pending: Vec<usize> = Vec::with_capacity(sym.sn_start.len());
        let mut map = alloc::vec![0usize; n];
        let mut rel = alloc::vec![0usize; mf];
        let mut akk = alloc::vec![0.0f64; mf];
        let mut pack = alloc::vec![T::ZERO; 3 * NB * NR_MAX];
        let mut top = 0usize;
        let mut negative = 0;
        let mut min_ratio = f64::INFINITY;
        for &s in &sym.sn_post {
            let (f, l) = (sym.sn_start[s], sym.sn_start[s + 1]);
            let ns = l - f;
            let below = &sym.row_idx[sym.col_ptr[l - 1]..sym.col_ptr[l]];
            let m = ns + below.len();
            for j in 0..ns {
                map[f + j] = j;
            }
            for (t, &r) in below.iter().enumerate() {
                map[r as usize] = ns + t;
            }
            let fr = &mut front[..m * m];
            for j in 0..m {
                fr[j * m + j..(j + 1) * m].fill(T::ZERO);
            }
            // The lower part of the supernode's columns of P A Pᵀ: column k holds
            // conj(A[perm k, c]) at row pinv[c] ≥ k.
            for j in 0..ns {
                let k = f + j;
                let (cols, vals) = a.row(sym.perm[k]);
                let mut rowmax = 0.0f64;
                let col = &mut fr[j * m..(j + 1) * m];
                for (&c, &v) in cols.iter().zip(vals) {
                    rowmax = rowmax.max(v.abs2().to_f64());
                    let i = sym.pinv[c];
                    if i >= k {
                        col[map[i]] += v.conj();
                    }
                }
                if let Some(sh) = shift {
                    col[j] += T::from_real(sh[sym.perm[k]]);
                }
                akk[j] = libm::sqrt(rowmax.max(col[j].re().abs2().to_f64()));
            }
            // Extend-add the children's update matrices (the top of the stack).
            for _ in 0..sym.sn_children[s] {
                // (Always there: the children were visited just before, in postorder.)
                let Some(c) = pending.pop() else { break };
                let cl = sym.sn_start[c + 1];
                let rows = &sym.row_idx[sym.col_ptr[cl - 1]..sym.col_ptr[cl]];
                let mc = rows.len();
                top -= mc * mc;
                for (q, &r) in rows.iter().enumerate() {
                    rel[q] = map[r as usize];
                }
                extend_add(fr, m, &stack[top..top + mc * mc], &rel[..mc]);
            }
            if let Err(j) = factor_front(fr, m, ns, &mut self.d[f..l], &mut pack) {
                return Err(Error::SingularPivot { pivot: f + j });
            }
            for j in 0..ns {
                let dk = self.d[f + j];
                if dk < T::Real::ZERO {
                    negative += 1;
                }
                if akk[j] > 0.0 {
                    min_ratio = min_ratio.min(dk.abs().to_f64() / akk[j]);
                }
                let (p0, p1) = (sym.col_ptr[f + j], sym.col_ptr[f + j + 1]);
                debug_assert_eq!(p1 - p0, m - 1 - j);
                self.values[p0..p1].copy_from_slice(&fr[j * m + j + 1..(j + 1) * m]);
            }
            // Push the Schur complement (its lower part) for the parent.
            let mb = m - ns;
            if mb > 0 {
                let u = &mut stack[top..top + mb * mb];
                for b in 0..mb {
                    let src = (ns + b) * m + ns;
                    u[b * mb + b..(b + 1) * mb].copy_from_slice(&fr[src + b..src + mb]);
                }
            }
            top += mb * mb;
            pending.push(s);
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

/// Columns per block of the frontal factorisation.
const NB: usize = 16;
/// Widest register tile of the frontal update (real: 4 columns, complex: 2).
const NR_MAX: usize = 4;

/// Partial LDLᴴ of the dense frontal matrix `f` (`m × m`, column-major, lower part used):
/// its first `ns` columns become `L` (below the diagonal) with pivots `d`, the trailing
/// `(m − ns)²` block becomes the Schur complement. `Err(j)` on a zero or non-finite pivot
/// `j`. `pack` holds `3 · NB · NR_MAX` scalars.
#[inline(always)]
fn factor_front<T: Scalar>(
    f: &mut [T],
    m: usize,
    ns: usize,
    d: &mut [T::Real],
    pack: &mut [T],
) -> core::result::Result<(), usize> {
    let mut jb = 0;
    while jb < ns {
        let nb = NB.min(ns - jb);
        // Within the block, one column at a time.
        for j in jb..jb + nb {
            let dj = f[j * m + j].re();
            if !(dj.is_finite() && dj != T::Real::ZERO) {
                return Err(j);
            }
            d[j] = dj;
            let inv = T::Real::ONE / dj;
            let (head, tail) = f.split_at_mut((j + 1) * m);
            let cj = &mut head[j * m..];
            for k in j + 1..jb + nb {
                let w = cj[k].conj().scale(inv);
                let ck = &mut tail[(k - j - 1) * m..(k - j) * m];
                for i in k..m {
                    ck[i] -= cj[i] * w;
                }
            }
            for x in &mut cj[j + 1..m] {
                *x = x.scale(inv);
            }
        }
        // The rest of the front: F[i, k] −= Σ_j L[i, j] d_j conj(L[k, j]) for i ≥ k.
        if T::COMPLEX {
            update::<T, 8, 2>(f, m, jb, nb, d, pack);
        } else {
            update::<T, 8, 4>(f, m, jb, nb, d, pack);
        }
        jb += nb;
    }
    Ok(())
}

/// The rank-`nb` update of the columns `jb + nb..m` of the front by the factored columns
/// `jb..jb + nb`, by register tiles of `MR` rows (`MR` reals: `MR/2` complex rows) and `NR`
/// columns (tiles on the diagonal also write the unused upper part of the front).
#[inline(always)]
fn update<T: Scalar, const MR: usize, const NR: usize>(
    f: &mut [T],
    m: usize,
    jb: usize,
    nb: usize,
    d: &[T::Real],
    pack: &mut [T],
) {
    let k0 = jb + nb;
    // Rows per tile, in scalars.
    let rows = if T::COMPLEX { MR / 2 } else { MR };
    let mut kt = k0;
    while kt < m {
        let nr = NR.min(m - kt);
        // pack[j·NR + c] = d_j conj(L[kt + c, j]).
        for j in 0..nb {
            for c in 0..NR {
                pack[j * NR + c] = if c < nr {
                    f[(jb + j) * m + kt + c].conj().scale(d[jb + j])
                } else {
                    T::ZERO
                };
            }
        }
        let mut it = kt;
        // The complex tile's form of the pack: [bᵣ, bᵣ, −bᵢ, bᵢ] per entry.
        if T::COMPLEX {
            let (p, wide) = pack.split_at_mut(NB * NR_MAX);
            let wide = T::as_parts_mut(wide);
            for (q, b) in p[..nb * NR].iter().enumerate() {
                let (br, bi) = (b.re(), b.im());
                wide[4 * q..4 * q + 4].copy_from_slice(&[br, br, -bi, bi]);
            }
        }
        {
            let (lcols, rest) = f.split_at_mut(k0 * m);
            let l = T::as_parts(&lcols[jb * m..]);
            let out = T::as_parts_mut(&mut rest[(kt - k0) * m..]);
            let pk = if T::COMPLEX {
                &T::as_parts(&pack[NB * NR_MAX..])[..4 * nb * NR]
            } else {
                T::as_parts(&pack[..nb * NR])
            };
            while it + rows <= m {
                if T::COMPLEX {
                    tile::<T::Real, MR, NR>(l, out, pk, 2 * m, nb, 2 * it, nr, true);
                } else {
                    tile::<T::Real, MR, NR>(l, out, pk, m, nb, it, nr, false);
                }
                it += rows;
            }
        }
        for i in it..m {
            for c in 0..nr {
                let mut acc = T::ZERO;
                for j in 0..nb {
                    acc += f[(jb + j) * m + i] * pack[j * NR + c];
                }
                f[(kt + c) * m + i] -= acc;
            }
        }
        kt += NR;
    }
}

/// One register tile of the update on the real parts: `MR` consecutive reals (`MR` rows,
/// or `MR/2` complex rows interleaved) of `NR` columns, `out[c][i0..i0+MR] −= Σ_j
/// l[j][i0..i0+MR] · b_jc` (`l`: the block's columns, `out`: the tile's columns, both with
/// leading dimension `ld` reals). Real: `pk[j·NR + c] = b_jc`. Complex: `pk` holds
/// `[bᵣ, bᵣ, −bᵢ, bᵢ]` per `(j, c)` and `a·b = a·bᵣ + swap(a)·(−bᵢ, bᵢ)` lane by lane (`swap`
/// exchanges each pair's real and imaginary part), so the loop is plain real arithmetic.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn tile<R: Real, const MR: usize, const NR: usize>(
    l: &[R],
    out: &mut [R],
    pk: &[R],
    ld: usize,
    nb: usize,
    i0: usize,
    nr: usize,
    complex: bool,
) {
    let mut acc = [[R::ZERO; MR]; NR];
    for j in 0..nb {
        let a: &[R; MR] = l[j * ld + i0..j * ld + i0 + MR].try_into().unwrap();
        if complex {
            let mut sw = [R::ZERO; MR];
            for t in 0..MR {
                sw[t] = a[t ^ 1];
            }
            for c in 0..NR {
                let q: &[R; 4] = pk[4 * (j * NR + c)..4 * (j * NR + c) + 4]
                    .try_into()
                    .unwrap();
                for t in 0..MR {
                    acc[c][t] += a[t] * q[t % 2] + sw[t] * q[2 + t % 2];
                }
            }
        } else {
            let b: &[R; NR] = pk[j * NR..(j + 1) * NR].try_into().unwrap();
            for c in 0..NR {
                for t in 0..MR {
                    acc[c][t] += a[t] * b[c];
                }
            }
        }
    }
    for c in 0..nr {
        let col = &mut out[c * ld + i0..c * ld + i0 + MR];
        for t in 0..MR {
            col[t] -= acc[c][t];
        }
    }
}

/// Adds the lower part of the update matrix `u` (`mc × mc`, column-major) into the front
/// `f` (`m × m`) at the rows and columns `rel` (ascending front positions, all `< m`).
#[inline(always)]
fn extend_add<T: Scalar>(f: &mut [T], m: usize, u: &[T], rel: &[usize]) {
    let mc = rel.len();
    assert!(u.len() >= mc * mc && rel.iter().all(|&r| r < m) && f.len() >= m * m);
    for b in 0..mc {
        let base = rel[b] * m;
        let ub = &u[b * mc..(b + 1) * mc];
        let rb = &rel[b..];
        // Rows that sit at consecutive positions of the front are a contiguous add.
        if rb[rb.len() - 1] - rb[0] == rb.len() - 1 {
            let dst = &mut f[base + rb[0]..base + rb[0] + rb.len()];
            for (x, &y) in dst.iter_mut().zip(&ub[b..]) {
                *x += y;
            }
            continue;
        }
        for (&r, &y) in rb.iter().zip(&ub[b..]) {
            // SAFETY: r < m and rel[b] < m (asserted above), so base + r < m·m ≤ f.len().
            unsafe { *f.get_unchecked_mut(base + r) += y };
        }
    }
}
