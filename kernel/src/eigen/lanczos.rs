//! Thick-restart block Lanczos with full reorthogonalisation (Wu & Simon 2000, "Thick-
//! restart Lanczos method for large symmetric eigenvalue problems"; block form as in
//! Golub & Underwood).
//!
//! For an operator `OP` self-adjoint in the `M`-inner product, the method builds an
//! `M`-orthonormal basis `V = [V_0 … V_{m/b−1}]` of blocks of `b` vectors with
//! `OP V = V T + V_res R E_lastᵀ`, where `T = Vᴴ M OP V` is the `m × m` Rayleigh quotient.
//! Every new block is orthogonalised (classical Gram–Schmidt) first against the newest two
//! blocks, where a Lanczos step's coupling lies, then against the whole basis, and a
//! second time against the whole basis when the first global pass removed more than
//! `1 − 1/√2` of a column's norm (the DGKS criterion; "twice is enough"). `T`'s columns
//! are the coefficients found, so `T` is exactly the projected matrix whatever its
//! structure. At a restart the `l` Ritz vectors of largest Ritz value are kept
//! (`V ← V S_l`, `T ← diag(θ_l)`) and the residual block continues the basis. A Ritz pair `(θ_i, V s_i)` has residual norm `‖R s_i^{last}‖`; it is converged
//! when that is at most `tol·|θ_i|`.
//!
//! All memory is caller-provided: [`lanczos_req`] says how much, and
//! [`lanczos_largest`] never allocates. `T` stays real: for real scalars it is symmetric,
//! and for complex scalars with `b = 1` the Lanczos coefficients are real (complex blocks
//! are refused).

use crate::dense::{band_eig_req, band_eig_values, band_eig_vectors, is_banded, sym_eig, MAX_BAND};
use crate::error::{Error, Result};
use crate::scalar::Scalar;

/// A linear operator on `n`-vectors, applied to column-major blocks.
pub trait LinOp<T: Scalar> {
    /// Dimension.
    fn n(&self) -> usize;
    /// Scratch scalars needed by [`LinOp::apply`] for `b` vectors.
    fn work_len(&self, b: usize) -> usize;
    /// `y ← OP x` for `b` vectors stored column-major (`x[c*n + i]`).
    fn apply(&self, x: &[T], y: &mut [T], b: usize, work: &mut [T]) -> Result<()>;
}

/// Which end of the spectrum of `OP` is wanted.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Which {
    /// The largest eigenvalues `θ` (shift below the spectrum: the `λ` just above `σ`).
    LargestAlgebraic,
    /// The largest `|θ|` (shift inside the spectrum: the `λ` nearest `σ` on both sides).
    LargestMagnitude,
    /// Every negative `θ` (there are `below` of them: the `λ` below an interior shift `σ`,
    /// counted by Sylvester's inertia) and then the largest positive ones (the `λ` just
    /// above `σ`): the `k` smallest `λ` when `σ` lies inside them.
    Split {
        /// Number of eigenvalues of `OP` below 0.
        below: usize,
    },
}

/// Parameters of [`lanczos_largest`].
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct LanczosParams {
    /// Basis size `m` (0: `max(2k + b, 20)`, like ARPACK's `ncv`), rounded to a multiple of
    /// the block size and capped at `n`.
    pub ncv: usize,
    /// Block size `b` (1 for complex scalars).
    pub block: usize,
    /// Relative residual tolerance.
    pub tol: f64,
    /// Maximum number of restarts before [`Error::NoConvergence`].
    pub max_restarts: usize,
    /// Seed of the random start block.
    pub seed: u64,
    /// Largest number of deflation vectors that will be passed (sizes the workspace).
    pub max_deflate: usize,
    /// Which eigenvalues of `OP` are wanted.
    pub which: Which,
    /// Threads the Ritz coefficients of a banded projected matrix and the final
    /// Ritz-vector product may use (with the `parallel` feature, 2 splits each onto a
    /// scoped second thread; the same results as on one; 1 never spawns, so the iteration
    /// allocates nothing).
    pub threads: usize,
}

impl Default for LanczosParams {
    fn default() -> Self {
        LanczosParams {
            ncv: 0,
            block: 1,
            tol: 1e-13,
            max_restarts: 200,
            seed: 0x5eed,
            max_deflate: 0,
            which: Which::LargestAlgebraic,
            threads: 1,
        }
    }
}

/// What a run of [`lanczos_largest`] did.
#[derive(Copy, Clone, Debug, PartialEq, Default)]
pub struct LanczosInfo {
    /// Restarts performed.
    pub restarts: usize,
    /// Vectors `OP` was applied to.
    pub applications: usize,
    /// Basis size used.
    pub ncv: usize,
}

struct Dims {
    n: usize,
    m: usize,
    b: usize,
}

fn dims<T: Scalar>(n: usize, k: usize, p: &LanczosParams) -> Result<Dims> {
    let b = if T::COMPLEX { 1 } else { p.block.max(1) };
    if T::COMPLEX && p.block > 1 {
        return Err(Error::InvalidParameter {
            what: "complex Lanczos supports block size 1 only",
        });
    }
    if k == 0 || k > n {
        return Err(Error::InvalidParameter {
            what: "number of eigenpairs must be in 1..=n",
        });
    }
    let want = if p.ncv == 0 {
        (2 * k + b).max(20)
    } else {
        p.ncv.max(k + b)
    };
    let mut m = want.div_ceil(b) * b;
    if m > n {
        m = n;
    }
    let b = b.min(m);
    let m = if m < n { (m / b) * b } else { m };
    if m < k {
        return Err(Error::InvalidParameter {
            what: "Lanczos basis smaller than the number of eigenpairs",
        });
    }
    Ok(Dims { n, m, b })
}

use super::kernels::{combine_gemm, project, subtract, CHUNK};
use crate::dense::gemm_req_for;

/// GEMM workspace of one thread's share of the Ritz vectors `V S_sel` (at most `k` columns
/// from a basis of `m`, chunks of [`CHUNK`] rows, complex rows as two reals; see
/// `combine_gemm`).
fn ritz_gemm_req<T: Scalar>(m: usize, k: usize) -> usize {
    gemm_req_for(k, if T::COMPLEX { 2 } else { 1 } * CHUNK, m)
}

/// GEMM workspace of all threads' Ritz vectors and of a restart's rotation (up to `m`
/// columns, on one thread).
fn gemm_ws<T: Scalar>(m: usize, k: usize, threads: usize) -> usize {
    (ritz_gemm_req::<T>(m, k) * threads.clamp(1, 2)).max(ritz_gemm_req::<T>(m, m))
}

/// Workspace `(scalars, reals)` needed by [`lanczos_largest`] for dimension `n`, `k`
/// eigenpairs and an operator needing `op_work(b)` scalars.
pub fn lanczos_req<T: Scalar>(
    n: usize,
    k: usize,
    p: &LanczosParams,
    op_work: usize,
) -> Result<(usize, usize)> {
    let d = dims::<T>(n, k, p)?;
    let (m, b) = (d.m, d.b);
    let scalars = n * (m + b) // V and the residual block
        + 2 * n * b          // W and M·W
        + (m + b).max(p.max_deflate) * b // H
        + CHUNK * m          // rotation scratch
        + op_work;
    let reals = 2 * m * m
        + 4 * m
        + b * b
        + 2 * b
        + band_eig_req(m, b.min(MAX_BAND))
        + gemm_ws::<T>(m, k, p.threads);
    Ok((scalars, reals))
}

fn split<U>(s: &mut [U], len: usize) -> (&mut [U], &mut [U]) {
    s.split_at_mut(len)
}

/// Deterministic generator for start vectors and breakdown replacements.
struct SplitMix(u64);
impl SplitMix {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    }
}

/// Blocks of the newest basis vectors orthogonalised against before the global pass.
const LOCAL_WINDOW: usize = 2;

/// `‖x‖_M`, summed in four interleaved partial sums (four independent dependency chains
/// instead of one: the reduction is latency-bound otherwise).
pub(crate) fn m_norm<T: Scalar<Real = f64>>(x: &[T], mass: &[f64]) -> f64 {
    let mut acc = [0.0f64; 4];
    let (xc, xr) = x.split_at(x.len() - x.len() % 4);
    for (v, m) in xc.chunks_exact(4).zip(mass.chunks_exact(4)) {
        for l in 0..4 {
            acc[l] += v[l].abs2() * m[l];
        }
    }
    let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for (v, &m) in xr.iter().zip(&mass[xc.len()..]) {
        s += v.abs2() * m;
    }
    libm::sqrt(s)
}

/// `xᴴ M y`, in four interleaved partial sums as [`m_norm`].
pub(crate) fn m_dot<T: Scalar<Real = f64>>(x: &[T], y: &[T], mass: &[f64]) -> T {
    let mut acc = [T::ZERO; 4];
    let len = x.len() - x.len() % 4;
    for ((xv, yv), m) in x[..len]
        .chunks_exact(4)
        .zip(y[..len].chunks_exact(4))
        .zip(mass.chunks_exact(4))
    {
        for l in 0..4 {
            acc[l] += xv[l].conj() * yv[l].scale(m[l]);
        }
    }
    let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for i in len..x.len() {
        s += x[i].conj() * y[i].scale(mass[i]);
    }
    s
}

fn times_mass<T: Scalar<Real = f64>>(src: &[T], mass: &[f64], dst: &mut [T], n: usize, b: usize) {
    for c in 0..b {
        for i in 0..n {
            dst[c * n + i] = src[c * n + i].scale(mass[i]);
        }
    }
}

/// Orthogonalises the `b` columns of `w` against the first `p` columns of `v` (twice),
/// adding the coefficients into `hsum` (`p × b`), then among themselves, normalising
/// (M-norm). Columns that vanish are replaced by random vectors orthogonal to everything
/// (their coupling is zero). Returns the upper-triangular `R` (`b × b`, real parts) in `r`.
#[allow(clippy::too_many_arguments)]
fn orthonormalize<T: Scalar<Real = f64>>(
    v: &[T],
    n: usize,
    p: usize,
    w: &mut [T],
    mw: &mut [T],
    b: usize,
    mass: &[f64],
    h: &mut [T],
    hsum: Option<&mut [f64]>,
    r: &mut [f64],
    rng: &mut SplitMix,
    defl: &[T],
) -> Result<()> {
    let mut hs = hsum;
    let nd = defl.len() / n.max(1);
    // DGKS: the second Gram–Schmidt pass runs only when the first removed more than
    // 1 − 1/√2 of some column's norm (Daniel, Gragg, Kaufman & Stewart 1976).
    // r holds R (b × b), the incoming norms (b; the reference of breakdown detection) and
    // the norms after the local pass (b; the reference of the DGKS test).
    let (r, rest) = r.split_at_mut(b * b);
    let (norm_in, norm0) = rest.split_at_mut(b);
    for c in 0..b {
        norm_in[c] = m_norm(&w[c * n..(c + 1) * n], mass);
    }
    // First against the newest basis vectors alone: in exact arithmetic a Lanczos step
    // couples only to the last two blocks, so after this cheap pass the global pass removes
    // little and DGKS usually spares the second one.
    let first = p.saturating_sub(LOCAL_WINDOW * b);
    if first > 0 {
        times_mass(w, mass, mw, n, b);
        let win = &v[first * n..p * n];
        project(win, n, p - first, mw, b, h);
        subtract(win, n, p - first, h, b, w);
        if let Some(acc) = hs.as_deref_mut() {
            for q in 0..(p - first) * b {
                acc[first * b + q] += h[q].re();
            }
        }
    }
    for c in 0..b {
        norm0[c] = if first > 0 {
            m_norm(&w[c * n..(c + 1) * n], mass)
        } else {
            norm_in[c]
        };
    }
    for pass in 0..2 {
        if pass == 1 {
            let keep = (0..b).all(|c| {
                m_norm(&w[c * n..(c + 1) * n], mass) > core::f64::consts::FRAC_1_SQRT_2 * norm0[c]
            });
            if keep {
                break;
            }
        }
        if nd > 0 {
            times_mass(w, mass, mw, n, b);
            project(defl, n, nd, mw, b, h);
            subtract(defl, n, nd, h, b, w);
        }
        times_mass(w, mass, mw, n, b);
        project(v, n, p, mw, b, h);
        subtract(v, n, p, h, b, w);
        if let Some(acc) = hs.as_deref_mut() {
            for q in 0..p * b {
                acc[q] += h[q].re();
            }
        }
    }
    r[..b * b].fill(0.0);
    for c in 0..b {
        if p + c >= n {
            // The basis already spans the whole space: the new direction is exactly zero.
            w[c * n..(c + 1) * n].fill(T::ZERO);
            continue;
        }
        let before = norm_in[c];
        // Against the earlier columns of this block, twice.
        for _pass in 0..2 {
            for c2 in 0..c {
                let dot = m_dot(&w[c2 * n..(c2 + 1) * n], &w[c * n..(c + 1) * n], mass);
                r[c2 * b + c] += dot.re();
                let (lo, hi) = w.split_at_mut(c * n);
                let src = &lo[c2 * n..(c2 + 1) * n];
                for (x, &y) in hi[..n].iter_mut().zip(src) {
                    *x -= y * dot;
                }
            }
        }
        let mut norm = m_norm(&w[c * n..(c + 1) * n], mass);
        let scale_ref = if before > 0.0 { before } else { 1.0 };
        let mut tries = 0;
        while norm.is_nan() || norm <= 1e-10 * scale_ref || !norm.is_finite() {
            // Breakdown: an invariant subspace was found. Continue with a random vector
            // orthogonal to the basis and to this block (zero coupling).
            tries += 1;
            if tries > 8 || p + c >= n {
                // The whole space is spanned: leave a zero vector.
                w[c * n..(c + 1) * n].fill(T::ZERO);
                norm = 0.0;
                break;
            }
            for i in 0..n {
                w[c * n + i] = T::from_parts(rng.next(), rng.next());
            }
            for _pass in 0..2 {
                let (lo, hi) = w.split_at_mut(c * n);
                let wc = &mut hi[..n];
                for i in 0..n {
                    mw[i] = wc[i].scale(mass[i]);
                }
                project(v, n, p, &mw[..n], 1, h);
                subtract(v, n, p, h, 1, wc);
                if nd > 0 {
                    for i in 0..n {
                        mw[i] = wc[i].scale(mass[i]);
                    }
                    project(defl, n, nd, &mw[..n], 1, h);
                    subtract(defl, n, nd, h, 1, wc);
                }
                for c2 in 0..c {
                    let dot = m_dot(&lo[c2 * n..(c2 + 1) * n], wc, mass);
                    for i in 0..n {
                        wc[i] -= lo[c2 * n + i] * dot;
                    }
                }
            }
            norm = m_norm(&w[c * n..(c + 1) * n], mass);
            r[c * b + c] = 0.0;
            if norm > 1e-10 {
                let inv = 1.0 / norm;
                for x in &mut w[c * n..(c + 1) * n] {
                    *x = x.scale(inv);
                }
                norm = -1.0; // marks "replaced"
                break;
            }
        }
        if norm > 0.0 {
            r[c * b + c] = norm;
            let inv = 1.0 / norm;
            for x in &mut w[c * n..(c + 1) * n] {
                *x = x.scale(inv);
            }
        }
    }
    Ok(())
}

/// `sel[q·m + i] = s[i·m + order[q]]` for `q < ncols`: the wanted Ritz vectors'
/// coefficient columns of `S`, transposed (`ncols × m`, row-major).
fn select_columns(s: &[f64], m: usize, ncols: usize, order: &[f64], sel: &mut [f64]) {
    for q in 0..ncols {
        let col = order[q] as usize;
        for i in 0..m {
            sel[q * m + i] = s[i * m + col];
        }
    }
}

/// The `k` largest eigenvalues `θ` (descending by value, or by magnitude with
/// [`Which::LargestMagnitude`], into `theta`) and `M`-orthonormal
/// eigenvectors (column-major `n × k`, into `vecs`) of `op`, self-adjoint in the
/// `M`-inner product with diagonal `mass`. `work`/`rwork` must hold at least what
/// [`lanczos_req`] returns. Never allocates.
///
/// `deflate` (column-major, `M`-orthonormal, possibly empty) holds vectors the basis is
/// kept orthogonal to: known eigenvectors whose eigenvalues must not be found again.
#[allow(clippy::too_many_arguments)]
pub fn lanczos_largest<T: Scalar<Real = f64>>(
    op: &dyn LinOp<T>,
    mass: &[f64],
    k: usize,
    params: &LanczosParams,
    theta: &mut [f64],
    vecs: &mut [T],
    work: &mut [T],
    rwork: &mut [f64],
    deflate: &[T],
) -> Result<LanczosInfo> {
    let n = op.n();
    let Dims { n, m, b } = dims::<T>(n, k, params)?;
    let op_work = op.work_len(b);
    let (ns, nr) = lanczos_req::<T>(n, k, params, op_work)?;
    if work.len() < ns || rwork.len() < nr {
        return Err(Error::ShapeMismatch {
            what: "Lanczos workspace",
            expected: ns,
            got: work.len(),
        });
    }
    if mass.len() != n || theta.len() < k || vecs.len() < n * k {
        return Err(Error::ShapeMismatch {
            what: "Lanczos mass / outputs",
            expected: n,
            got: mass.len(),
        });
    }
    if !mass.iter().all(|&x| x > 0.0 && x.is_finite()) {
        return Err(Error::InvalidParameter {
            what: "mass must be positive and finite",
        });
    }
    let (v, rest) = split(work, n * (m + b));
    let (w, rest) = split(rest, n * b);
    let (mw, rest) = split(rest, n * b);
    let (h, rest) = split(rest, (m + b).max(params.max_deflate) * b);
    if deflate.len() > params.max_deflate * n {
        return Err(Error::InvalidParameter {
            what: "more deflation vectors than LanczosParams::max_deflate",
        });
    }
    let (rot, rest) = split(rest, CHUNK * m);
    let (opw, _) = split(rest, op_work);
    let (t, rr) = split(rwork, m * m);
    let (s, rr) = split(rr, m * m);
    let (d, rr) = split(rr, m);
    let (e, rr) = split(rr, m);
    let (res, rr) = split(rr, m);
    let (order, rr) = split(rr, m);
    let (r, rr) = split(rr, b * b + 2 * b);
    let (bw, rr) = split(rr, band_eig_req(m, b.min(MAX_BAND)));
    let (gw, _) = split(rr, gemm_ws::<T>(m, k, params.threads));

    let mut rng = SplitMix(params.seed);
    let mut info = LanczosInfo {
        ncv: m,
        ..LanczosInfo::default()
    };
    // Start block.
    for x in v[..n * b].iter_mut() {
        *x = T::from_parts(rng.next(), rng.next());
    }
    {
        let (v0, _) = v.split_at_mut(n * b);
        w[..n * b].copy_from_slice(v0);
        orthonormalize(&[], n, 0, w, mw, b, mass, h, None, r, &mut rng, deflate)?;
        v0.copy_from_slice(&w[..n * b]);
    }
    t.fill(0.0);
    let mut j = 0usize; // columns whose image is in T
    let mut restarts = 0usize;
    loop {
        // Expand the basis to m columns.
        while j < m {
            let bb = b.min(m - j);
            let (basis, tail) = v.split_at_mut((j + bb) * n);
            op.apply(&basis[j * n..(j + bb) * n], &mut w[..n * bb], bb, opw)?;
            info.applications += bb;
            let p = j + bb;
            // Coefficients accumulate into a p × bb scratch held in `s`.
            let hs = &mut s[..p * bb];
            hs.fill(0.0);
            orthonormalize(
                basis,
                n,
                p,
                &mut w[..n * bb],
                &mut mw[..n * bb],
                bb,
                mass,
                h,
                Some(hs),
                r,
                &mut rng,
                deflate,
            )?;
            for i in 0..p {
                for c in 0..bb {
                    let x = s[i * bb + c];
                    t[i * m + j + c] = x;
                    t[(j + c) * m + i] = x;
                }
            }
            // Next block (or the residual block when the basis is full).
            tail[..n * bb].copy_from_slice(&w[..n * bb]);
            j += bb;
        }
        // Rayleigh–Ritz.
        s.copy_from_slice(t);
        for i in 0..m {
            for c in 0..i {
                let a = 0.5 * (s[i * m + c] + s[c * m + i]);
                s[i * m + c] = a;
                s[c * m + i] = a;
            }
        }
        // Without restarts the projected matrix is banded (block tridiagonal): its
        // eigenvalues, and below only the wanted eigenvectors, come from `band_eig`;
        // otherwise the dense decomposition.
        let banded = b <= MAX_BAND && is_banded(s, m, b);
        if banded {
            band_eig_values(s, m, b, d, bw)?;
        } else {
            sym_eig(s, m, d, e)?;
        }
        // Wanted order of the Ritz values: q ↦ column order[q].
        for q in 0..m {
            order[q] = (m - 1 - q) as f64;
        }
        if let Which::Split { .. } = params.which {
            // Negative Ritz values first (ascending), then the positive ones descending.
            let neg = (0..m).take_while(|&i| d[i] < 0.0).count();
            for q in 0..neg {
                order[q] = q as f64;
            }
            for q in neg..m {
                order[q] = (m - 1 - (q - neg)) as f64;
            }
        }
        if params.which == Which::LargestMagnitude {
            // Insertion sort by |θ| descending (m is small; no allocation).
            for q in 1..m {
                let x = order[q];
                let mut p = q;
                while p > 0 && libm::fabs(d[order[p - 1] as usize]) < libm::fabs(d[x as usize]) {
                    order[p] = order[p - 1];
                    p -= 1;
                }
                order[p] = x;
            }
        }
        // The wanted Ritz vectors' coefficients: with `band_eig`, the first k of them
        // (as the rows of `t`, the layout `select_columns` makes).
        if banded {
            band_eig_vectors(m, b, d, &order[..k], t, bw, params.threads)?;
        }
        let coef = |q: usize, row: usize, s: &[f64], t: &[f64]| {
            if banded {
                t[q * m + row]
            } else {
                s[row * m + order[q] as usize]
            }
        };
        let mut nconv = 0;
        for q in 0..if banded { k } else { m } {
            let col = order[q] as usize;
            let mut acc = 0.0;
            for row in 0..b {
                let mut x = 0.0;
                for c in row..b {
                    x += r[row * b + c] * coef(q, m - b + c, s, t);
                }
                acc += x * x;
            }
            res[q] = libm::sqrt(acc);
            if q < k && res[q] <= params.tol * libm::fabs(d[col]) {
                nconv += 1;
            }
        }
        if nconv >= k || m == n {
            for q in 0..k {
                theta[q] = d[order[q] as usize];
            }
            // Ritz vectors V S_sel; the chosen columns of S, transposed, go into T's space.
            if !banded {
                select_columns(s, m, k, order, t);
            }
            // With two threads, each forms half of the columns (its own GEMM workspace).
            let one = ritz_gemm_req::<T>(m, k);
            let (gw0, gw1) = if params.threads >= 2 {
                let (a, b) = gw.split_at_mut(one);
                (a, &mut b[..one])
            } else {
                (&mut gw[..], &mut [][..])
            };
            let half = if gw1.is_empty() { k } else { k / 2 };
            let (lo, hi) = vecs[..n * k].split_at_mut(half * n);
            let (t0, t1) = t[..k * m].split_at(half * m);
            let basis = &v[..n * m];
            let ritz = |sel: &[f64], cols: usize, out: &mut [T], gw: &mut [f64]| -> Result<()> {
                let mut r0 = 0;
                while cols > 0 && r0 < n {
                    let r1 = (r0 + CHUNK).min(n);
                    combine_gemm(basis, n, m, sel, cols, &mut out[r0..], n, r0, r1, gw)?;
                    r0 = r1;
                }
                Ok(())
            };
            let (ra, rb) = crate::par::join(
                params.threads,
                || ritz(t0, half, lo, gw0),
                || ritz(t1, k - half, hi, gw1),
            );
            ra?;
            rb?;
            info.restarts = restarts;
            return Ok(info);
        }
        restarts += 1;
        if restarts > params.max_restarts {
            return Err(Error::NoConvergence {
                wanted: k,
                converged: nconv,
                iterations: restarts,
            });
        }
        // Thick restart: keep the l largest Ritz vectors.
        let l = ((k + m) / 2).max(k + nconv.min(m)).min(m - b);
        // Keep m − l a multiple of b so that every block stays full.
        let mut l = m - (m - l).div_ceil(b) * b;
        if l < 1 {
            l = if m % b == 0 { b } else { m % b };
        }
        // V[:, 0..l] ← V[:, 0..m] · S_sel (row chunks, in place); T is rebuilt below, so
        // its space holds S_selᵀ meanwhile.
        if banded {
            band_eig_vectors(m, b, d, &order[..l], t, bw, params.threads)?;
        } else {
            select_columns(s, m, l, order, t);
        }
        let mut r0 = 0;
        while r0 < n {
            let r1 = (r0 + CHUNK).min(n);
            let rows = r1 - r0;
            combine_gemm(v, n, m, t, l, rot, rows, r0, r1, gw)?;
            for q in 0..l {
                v[q * n + r0..q * n + r1].copy_from_slice(&rot[q * rows..(q + 1) * rows]);
            }
            r0 = r1;
        }
        // The residual block continues the basis.
        v.copy_within(m * n..(m + b) * n, l * n);
        t.fill(0.0);
        for q in 0..l {
            t[q * m + q] = d[order[q] as usize];
        }
        j = l;
    }
}
