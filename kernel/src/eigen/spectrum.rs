//! The smallest (or nearest-zero) eigenpairs of `A φ = λ M φ` (A Hermitian sparse, M
//! diagonal positive), the way DUO-FM precomputes them.
//!
//! - The matrix is split into the connected components of its graph and each component
//!   is solved on its own (a component's zero eigenvalue and its constant eigenvector are
//!   then found exactly, however many components there are); the `k` smallest pairs over
//!   all components are returned, vectors zero outside their component.
//! - Each component is solved by shift-invert Lanczos on `(A + εI − σM)⁻¹ M`.
//!   DiffusionNet's problem is the default: `ε = 1e-8` on the diagonal, and on failure
//!   (zero pivot, an indefinite factor, or no convergence) `ε ← ε·10` and retry, at most
//!   4 times.
//! - The eigenpairs do not depend on the shift `σ`, only the speed and the attainable
//!   accuracy do. DiffusionNet's `σ = 1e-8` sits almost on the zero eigenvalue, so `θ₀` is
//!   about 10⁸ times the other `θ` and they can only be resolved to `ε_mach·θ₀`: measured
//!   on a 162-vertex shape, 162 restarts and 1e-9 relative error against 3 restarts and
//!   1e-14 with the default *automatic* shift `σ = −0.3·(k/n)·tr(A)/tr(M)` (about a tenth
//!   of `λ_k` on a surface, by Weyl's law; negative, so `A + εI − σM` is definite for PSD
//!   `A`). `sigma: Some(s)` uses a fixed shift.
//! - For `k ≥ 16` smallest pairs (both Laplacians) an *interior* shift is tried first
//!   (`solve_split`): `σ` near `λ_k/2`, all negative `θ` and the largest positive ones
//!   ([`Which::Split`](super::lanczos::Which::Split)), so that both ends of the wanted set
//!   are extremes of the spectrum of `OP`. The Ritz pairs are kept (eigenvalues as
//!   Rayleigh quotients) when their true residuals meet the bound; up to 8 over it
//!   (typically the near-null vector, measured against the absolute floor) are polished by
//!   one Ritz step with the same factor, kept orthogonal to the others; otherwise one
//!   Rayleigh–Ritz step on all pairs with the definite factor below the spectrum removes
//!   the rounding noise of the indefinite solves ([`refine`](super::refine)). About 1.5×
//!   fewer operator applications and restarts, and no factorisation below the spectrum
//!   unless that last step is needed; on any failure (unstable factor, count off, residual
//!   over the bound, more than 30 restarts) the shift below the spectrum is used as before.
//! - Nothing is missed: after a solve, the inertia of `A + εI − cM` just above the largest
//!   eigenvalue found (Sylvester's law: the number of negative pivots of the LDLᴴ) must
//!   equal the number found; missing copies of a repeated eigenvalue are computed by a
//!   deflated run. The true residuals are checked too (a re-solve with a larger basis and
//!   a tighter tolerance if one exceeds 1e-9).
//! - With [`SpectrumParams::nearest_zero`] (the connection Laplacian, SciPy's `sigma=0`),
//!   an indefinite matrix is solved by shift-invert just below 0 with the largest `|θ|`;
//!   such a factor is refused when a pivot is tiny against its row (no pivoting is done)
//!   and the shift moved.
//! - Components follow the nonzero entries (a stored zero couples nothing).
//! - Eigenvalues are ascending; optionally clipped at 0 (DiffusionNet does); eigenvectors
//!   are `M`-orthonormal, stored row-major `n × k` (row = vertex).

use super::lanczos::{lanczos_largest, lanczos_req, LanczosParams};
use super::shift_invert::ShiftInvert;
use super::LinOp;
use crate::error::{Error, Result};
use crate::multiversion::multiversion;
use crate::scalar::Scalar;
use crate::sparse::{Csr, LdltSymbolic};
use alloc::borrow::Cow;
use alloc::vec::Vec;

/// Settings of [`generalized_smallest`].
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct SpectrumParams {
    /// Number of eigenpairs.
    pub k: usize,
    /// `ε` added to the diagonal of `A` (part of the problem solved; 0 for none).
    pub diag_eps: f64,
    /// Shift `σ` of the shift-invert operator (`None`: automatic, see the module docs).
    pub sigma: Option<f64>,
    /// Retries with `ε·10^c` after a failure.
    pub retries: usize,
    /// Clip negative eigenvalues to 0.
    pub clip_negative: bool,
    /// Return the `k` eigenvalues of least magnitude (SciPy's `sigma=0, which='LM'`)
    /// instead of the `k` smallest; they differ only for an indefinite `A`.
    pub nearest_zero: bool,
    /// Try an interior shift first (see `solve_split`; `k ≥ 16` and `n ≥ 4k`, falling back
    /// to the shift below the spectrum on any failure; complex matrices only keep its
    /// result when no pair needs the Rayleigh–Ritz step, which is real-only).
    pub interior_shift: bool,
    /// Lanczos settings.
    pub lanczos: LanczosParams,
    /// Threads the solver may use (1: the caller's only; with the `parallel` feature, 2
    /// shares the Rayleigh–Ritz refinement, the residual checks and the Lanczos runs'
    /// final products between two, and makes the completeness check's inertia count beside
    /// the residual check; the results are the same bits either way).
    pub threads: usize,
}

impl SpectrumParams {
    /// DiffusionNet's Laplacian spectrum: `eigsh(L + 1e-8 I, k, M, sigma=1e-8)`, clipped.
    pub fn diffusionnet(k: usize) -> Self {
        SpectrumParams {
            k,
            diag_eps: 1e-8,
            sigma: None,
            retries: 4,
            clip_negative: true,
            nearest_zero: false,
            interior_shift: true,
            lanczos: LanczosParams {
                block: 4,
                ..LanczosParams::default()
            },
            threads: 1,
        }
    }
    /// DUO-FM's connection-Laplacian spectrum: `eigsh(Lconn, k, M_vor, sigma=0)`, i.e. the
    /// `k` eigenvalues nearest 0 (the connection Laplacian can be slightly indefinite where
    /// cotangent weights are negative).
    pub fn connection(k: usize) -> Self {
        SpectrumParams {
            k,
            diag_eps: 0.0,
            sigma: None,
            retries: 4,
            clip_negative: false,
            nearest_zero: true,
            interior_shift: true,
            lanczos: LanczosParams::default(),
            threads: 1,
        }
    }
}

/// Eigenvalues (ascending) and `M`-orthonormal eigenvectors (row-major `n × k`).
#[derive(Clone, Debug, PartialEq)]
pub struct EigenPairs<T> {
    /// `k` eigenvalues, ascending.
    pub values: Vec<f64>,
    /// `n × k`, row-major.
    pub vectors: Vec<T>,
    /// Number of rows `n`.
    pub n: usize,
    /// Restarts used, summed over components.
    pub restarts: usize,
    /// The `ε` finally used on the diagonal (larger than asked after retries).
    pub diag_eps_used: f64,
}

/// Connected components of the graph of the nonzero entries of `a`: (component id per
/// row, count).
fn components<T: Scalar>(a: &Csr<T>) -> (Vec<usize>, usize) {
    let n = a.nrows();
    let mut comp = alloc::vec![usize::MAX; n];
    let mut stack = Vec::new();
    let mut count = 0;
    for s in 0..n {
        if comp[s] != usize::MAX {
            continue;
        }
        comp[s] = count;
        stack.push(s);
        while let Some(v) = stack.pop() {
            let (cols, vals) = a.row(v);
            for (&u, &x) in cols.iter().zip(vals) {
                // A stored zero couples nothing: it must not merge components (their
                // near-null spaces would otherwise mix).
                if x != T::ZERO && comp[u] == usize::MAX {
                    comp[u] = count;
                    stack.push(u);
                }
            }
        }
        count += 1;
    }
    (comp, count)
}

/// Runs Lanczos for the `k` largest `θ` of `op`; returns `(θ descending, vectors, restarts)`.
fn run_lanczos<T: Scalar<Real = f64>>(
    op: &ShiftInvert<T>,
    mass: &[f64],
    k: usize,
    lp: &LanczosParams,
    deflate: &[T],
) -> Result<(Vec<f64>, Vec<T>, usize)> {
    let n = mass.len();
    let mut lp = *lp;
    lp.max_deflate = deflate.len() / n.max(1);
    // A block must not exceed what the wanted count can use.
    lp.block = lp.block.max(1).min(k.div_ceil(4).max(1));
    let (ns, nr) = lanczos_req::<T>(n, k, &lp, op.work_len(lp.block))?;
    let mut work = alloc::vec![T::ZERO; ns];
    let mut rwork = alloc::vec![0.0; nr];
    let mut theta = alloc::vec![0.0; k];
    let mut vecs = alloc::vec![T::ZERO; n * k];
    let info = lanczos_largest(
        op, mass, k, &lp, &mut theta, &mut vecs, &mut work, &mut rwork, deflate,
    )?;
    Ok((theta, vecs, info.restarts))
}

/// Number of eigenvalues of `(A + εI, M)` below `c` (Sylvester's inertia), with the factor.
fn factor_at<T: Scalar<Real = f64>>(
    sym: &LdltSymbolic,
    a: &Csr<T>,
    mass: &[f64],
    c: f64,
    eps: f64,
) -> Result<(ShiftInvert<T>, usize)> {
    factor_near(sym, a, mass, c, eps, false).map(|(op, neg, _)| (op, neg))
}

/// [`factor_at`] that also returns the shift actually used (nudged off an eigenvalue);
/// with `stable`, an indefinite factor with a tiny pivot is refused and the shift moved
/// (for factors used in solves, not just for counting).
fn factor_near<T: Scalar<Real = f64>>(
    sym: &LdltSymbolic,
    a: &Csr<T>,
    mass: &[f64],
    c: f64,
    eps: f64,
    stable: bool,
) -> Result<(ShiftInvert<T>, usize, f64)> {
    // Distances to try moving the shift by (relative to |c|, at least a 1e-9 floor).
    let step = libm::fabs(c).max(1e-9);
    let mut shift = c;
    let mut last = Error::SingularPivot { pivot: 0 };
    // A shift exactly on an eigenvalue gives a zero pivot: nudge it.
    for t in 0..6 {
        match ShiftInvert::new(sym.clone(), a, mass, shift, eps) {
            // Without pivoting, an indefinite factor with a tiny pivot is unstable (huge
            // multipliers): move the shift instead of using it.
            Ok(op)
                if stable
                    && op.factor().negative_pivots() > 0
                    && op.factor().min_pivot_ratio() < 1e-6 =>
            {
                last = Error::SingularPivot { pivot: 0 };
                shift = c - step * 0.137 * libm::pow(2.0, t as f64);
            }
            Ok(op) => {
                let neg = op.factor().negative_pivots();
                return Ok((op, neg, shift));
            }
            Err(e) => {
                last = e;
                shift = c + libm::fabs(c).max(1e-9) * 1e-7 * (t + 1) as f64;
            }
        }
    }
    Err(last)
}

/// Pairs found by one attempt: `(eigenvalues, column-major vectors, restarts, probe)`,
/// where `probe = Some((c, count))` is an inertia count of eigenvalues below `c` already
/// made (for [`complete_by_inertia`]).
type Found<T> = (Vec<f64>, Vec<T>, usize, Option<(f64, usize)>);

/// One attempt at the `k` smallest pairs of `(A + εI, M)` with the shift `sigma0`, which
/// must lie below the spectrum (checked by the inertia of the factor); `scale` is
/// `|tr A| / tr M` (for the interior shift's estimate of `λ_k`).
#[allow(clippy::too_many_arguments)]
fn solve_once<T: Scalar<Real = f64>>(
    sym: &LdltSymbolic,
    a: &Csr<T>,
    mass: &[f64],
    k: usize,
    eps: f64,
    sigma0: f64,
    scale: f64,
    p: &SpectrumParams,
) -> Result<Found<T>> {
    if p.interior_shift && k >= SPLIT_MIN_K && mass.len() >= 4 * k {
        // Any failure of the faster path (an unstable factor, a count off, a residual
        // over the bound) falls back to the shift below the spectrum.
        if let Ok(found) = solve_split(sym, a, mass, k, eps, sigma0, scale, p) {
            return Ok(found);
        }
    }
    let (op, neg) = factor_at(sym, a, mass, sigma0, eps)?;
    if neg > 0 {
        return Err(Error::NotPositiveDefinite { pivot: neg });
    }
    let (theta, vecs, r) = run_lanczos(&op, mass, k, &p.lanczos, &[])?;
    let values: Vec<f64> = theta.iter().map(|&t| sigma0 + 1.0 / t).collect();
    // The Lanczos residual is an estimate; check the true residuals of the original
    // problem, and if any misses the bound, solve again with a larger basis and a tighter
    // tolerance.
    if max_residual(a, eps, mass, &values, &vecs, p.threads) <= VERIFY_TOL {
        return Ok((values, vecs, r, None));
    }
    let mut lp = p.lanczos;
    lp.ncv = 3 * k + lp.block.max(1);
    lp.tol = lp.tol.min(1e-14);
    let (theta, vecs, r2) = run_lanczos(&op, mass, k, &lp, &[])?;
    let values = theta.iter().map(|&t| sigma0 + 1.0 / t).collect();
    Ok((values, vecs, r + r2, None))
}

/// Rayleigh–Ritz steps the interior-shift path may take before it gives up.
const REFINE_STEPS: usize = 3;

/// Lanczos tolerance of the interior-shift path (see `solve_split`).
const SPLIT_TOL: f64 = 1e-11;

/// Fewest pairs for which the interior shift is tried (below, the shift below the spectrum
/// needs few restarts anyway).
const SPLIT_MIN_K: usize = 16;

/// Restarts the interior-shift path may take before it gives up (and the caller falls back).
const SPLIT_MAX_RESTARTS: usize = 30;

/// Ritz steps a polish may take (each costs a few solves; the Rayleigh–Ritz step on all
/// pairs that it spares costs a factorisation and `k` solves).
const POLISH_STEPS: usize = 3;

/// Factor by which a polish step must lower the worst residual for another to follow.
const POLISH_GAIN: f64 = 4.0;

/// Most pairs over the residual bound that the interior-shift path polishes on their own
/// (more: a Rayleigh–Ritz step on all pairs with the definite factor).
const POLISH_MAX: usize = 8;

/// The `k` smallest pairs with an interior shift: `σ` near the middle of `[λ₀, λ_k]`
/// (Weyl's estimate of `λ_k` from `scale = |tr A| / tr M`, moved by the inertia count until
/// between a quarter and three quarters of the wanted pairs lie below it), Lanczos for all
/// negative `θ` (the `λ < σ`, as many as the factor has negative pivots) and the largest
/// positive ones; pairs whose true residual exceeds the bound are polished (a Ritz step on
/// them alone with the same factor, when at most [`POLISH_MAX`]) or all pairs get a
/// Rayleigh–Ritz step with the definite factor at `sigma0` (below the spectrum; up to
/// [`REFINE_STEPS`] while the residuals exceed the bound) against the rounding noise of the
/// indefinite solves. Both ends of the wanted set are then
/// extremes of the spectrum of `OP` and the unwanted `λ > λ_k` are squeezed into
/// `(0, θ_k)`, so far fewer applications are needed than from below the spectrum (on a
/// 5k-vertex FAUST_r shape, `k = 128`: no restart instead of 5). Errors (and residuals over
/// [`VERIFY_TOL`]) make the caller fall back.
#[allow(clippy::too_many_arguments)]
fn solve_split<T: Scalar<Real = f64>>(
    sym: &LdltSymbolic,
    a: &Csr<T>,
    mass: &[f64],
    k: usize,
    eps: f64,
    sigma0: f64,
    scale: f64,
    p: &SpectrumParams,
) -> Result<Found<T>> {
    let n = mass.len();
    let bad = Error::NoConvergence {
        wanted: k,
        converged: 0,
        iterations: 0,
    };
    if scale.is_nan() || scale <= 0.0 || scale.is_infinite() {
        return Err(bad);
    }
    // Weyl: λ_k ≈ 3.6 (k/n) tr(A)/tr(M) on a surface mesh; aim σ at half of it.
    let mut target = 1.8 * (k as f64 / n as f64) * scale;
    let mut found = None;
    for _try in 0..3 {
        let (op, below, sigma) = factor_near(sym, a, mass, target, eps, true)?;
        // Complex factorisations cost about four real ones: any shift with a few pairs
        // below it is taken rather than another try (the count can jump on the connection
        // Laplacian's clustered low end; 173k-vertex armadillo: 4, then 19, then 8 of 20).
        let low = if T::COMPLEX { 4 } else { k };
        if 4 * below >= low && 4 * below <= 3 * k {
            found = Some((op, below, sigma));
            break;
        }
        // The count grows about linearly with λ (Weyl): rescale towards k/2 below.
        let f = (0.5 * k as f64 / (below.max(1) as f64)).clamp(0.25, 4.0);
        target *= f;
    }
    let (op, below, sigma) = found.ok_or(bad)?;
    let mut lp = p.lanczos;
    lp.which = super::lanczos::Which::Split { below };
    // A case this path does not suit (e.g. eigenvalues far below σ, whose θ are tiny) must
    // not cost hundreds of restarts before the fallback.
    lp.max_restarts = lp.max_restarts.min(SPLIT_MAX_RESTARTS);
    // Stopping at 1e-11 saves the restarts that the indefinite solves' rounding floor
    // otherwise costs when σ lies close to an eigenvalue (20k-vertex FAUST_r: 18 restarts
    // at 1e-13, none at 1e-11); the true residuals are checked below, and pairs over the
    // bound are polished or refined.
    lp.tol = lp.tol.max(SPLIT_TOL);
    let (theta, vecs, r) = run_lanczos(&op, mass, k, &lp, &[])?;
    let approx: Vec<f64> = theta.iter().map(|&t| sigma + 1.0 / t).collect();
    let lmax = approx.iter().fold(0.0f64, |m, v| m.max(libm::fabs(*v)));
    // The completeness check's inertia count just above the largest eigenvalue (known to
    // ~1e-11 already) runs beside the residual check and the polish.
    let top = approx.iter().fold(f64::NEG_INFINITY, |m, &v| m.max(v));
    let probe = top + 1e-9 * libm::fabs(top).max(1e-12);
    let mut vecs = vecs;
    let (checked, counted) = crate::par::join(
        p.threads,
        || {
            let vecs = &mut vecs;
            let (mut values, res) = rayleigh_residuals(a, eps, mass, vecs, lmax, 1);
            let bad: Vec<usize> = (0..k)
                .filter(|&j| res[j].is_nan() || res[j] > VERIFY_TOL)
                .collect();
            if bad.is_empty() {
                return Some(values);
            }
            // A few pairs over the bound (typically the near-null vector, whose residual
            // is measured against the absolute floor): one Ritz step on those alone, with
            // this factor, kept orthogonal to the others.
            if bad.len() <= POLISH_MAX {
                if let Some(pv) = polish(&op, a, eps, mass, vecs, k, &bad, lmax) {
                    for (q, &j) in bad.iter().enumerate() {
                        values[j] = pv[q];
                    }
                    return Some(values);
                }
            }
            None
        },
        || factor_at(sym, a, mass, probe, eps).map(|(_, below)| (probe, below)),
    );
    let counted = counted.ok();
    if let Some(values) = checked {
        let (values, vecs, r) = ascending(values, vecs, n, r);
        return Ok((values, vecs, r, counted));
    }
    drop(op);
    // Otherwise a Rayleigh–Ritz step on all pairs with the definite factor below the
    // spectrum.
    let (op0, neg) = factor_at(sym, a, mass, sigma0, eps)?;
    if neg > 0 {
        return Err(Error::NotPositiveDefinite { pivot: neg });
    }
    let (mut values, mut vecs) =
        super::refine::refine(&op0, a, eps, mass, &vecs, k, &[], p.threads)?;
    // One step nearly always suffices; a second one costs far less than the fallback
    // (pyFM's lion: 1.1e-9 after one step, 7.5e-11 after two).
    let mut steps = 1;
    while max_residual(a, eps, mass, &values, &vecs, p.threads) > VERIFY_TOL {
        if steps == REFINE_STEPS {
            return Err(Error::NoConvergence {
                wanted: k,
                converged: 0,
                iterations: r,
            });
        }
        (values, vecs) = super::refine::refine(&op0, a, eps, mass, &vecs, k, &[], p.threads)?;
        steps += 1;
    }
    Ok((values, vecs, r, counted))
}

/// Up to [`POLISH_STEPS`] Ritz steps with `op` on the columns `bad` of `vecs` (column-major,
/// `k` columns, in place), kept `M`-orthogonal to the others, another only while the worst
/// residual falls by [`POLISH_GAIN`]: `Some(Rayleigh quotients of the polished columns)` as
/// soon as every polished residual meets [`VERIFY_TOL`], else `None` with `vecs` as it was. Real vectors are polished together; complex ones one at a time (the complex
/// Ritz step takes one vector), each against all other columns, the already polished
/// included.
#[allow(clippy::too_many_arguments)]
fn polish<T: Scalar<Real = f64>>(
    op: &ShiftInvert<T>,
    a: &Csr<T>,
    eps: f64,
    mass: &[f64],
    vecs: &mut [T],
    k: usize,
    bad: &[usize],
    lmax: f64,
) -> Option<Vec<f64>> {
    let n = mass.len();
    let mut before = Vec::with_capacity(n * bad.len());
    for &j in bad {
        before.extend_from_slice(&vecs[j * n..(j + 1) * n]);
    }
    let restore = |vecs: &mut [T]| {
        for (q, &j) in bad.iter().enumerate() {
            vecs[j * n..(j + 1) * n].copy_from_slice(&before[q * n..(q + 1) * n]);
        }
    };
    let out = vecs;
    let groups: Vec<&[usize]> = if T::COMPLEX {
        bad.chunks(1).collect()
    } else {
        alloc::vec![bad]
    };
    let mut sel = Vec::with_capacity(n * bad.len());
    let mut last = f64::INFINITY;
    for _step in 0..POLISH_STEPS {
        for group in &groups {
            let (mut keep, mut rough) = (Vec::with_capacity(n * (k - group.len())), Vec::new());
            for j in 0..k {
                let col = &out[j * n..(j + 1) * n];
                if group.contains(&j) {
                    rough.extend_from_slice(col);
                } else {
                    keep.extend_from_slice(col);
                }
            }
            let Ok((_, polished)) =
                super::refine::refine(op, a, eps, mass, &rough, group.len(), &keep, 1)
            else {
                restore(out);
                return None;
            };
            for (q, &j) in group.iter().enumerate() {
                out[j * n..(j + 1) * n].copy_from_slice(&polished[q * n..(q + 1) * n]);
            }
        }
        sel.clear();
        for &j in bad {
            sel.extend_from_slice(&out[j * n..(j + 1) * n]);
        }
        let (pv, pres) = rayleigh_residuals(a, eps, mass, &sel, lmax, 1);
        if pres.iter().all(|&x| x <= VERIFY_TOL) {
            return Some(pv);
        }
        // Another step only while the steps still gain (a pair next to the shift sits on
        // the indefinite factor's rounding floor, which no step with it goes below).
        let worst = pres
            .iter()
            .fold(0.0f64, |m, &x| if x > m || x.is_nan() { x } else { m });
        // (A NaN residual ends it too.)
        let gained = worst * POLISH_GAIN < last;
        if !gained {
            break;
        }
        last = worst;
    }
    restore(out);
    None
}

/// The pairs sorted by ascending eigenvalue (column-major vectors), with `r`.
fn ascending<T: Scalar<Real = f64>>(
    values: Vec<f64>,
    vecs: Vec<T>,
    n: usize,
    r: usize,
) -> (Vec<f64>, Vec<T>, usize) {
    let k = values.len();
    let (values, vecs) = smallest(&values, vecs, n, k, false);
    (values, vecs, r)
}

/// The `k` smallest pairs (by value, or by magnitude with `by_magnitude`) of column-major
/// `vecs`, in ascending order of value; ties keep their order. Pairs already in that
/// order come back without a copy.
fn smallest<T: Scalar<Real = f64>>(
    values: &[f64],
    vecs: Vec<T>,
    n: usize,
    k: usize,
    by_magnitude: bool,
) -> (Vec<f64>, Vec<T>) {
    let cmp = |x: f64, y: f64| x.partial_cmp(&y).unwrap_or(core::cmp::Ordering::Equal);
    let mut idx: Vec<usize> = (0..values.len()).collect();
    if by_magnitude {
        idx.sort_by(|&x, &y| cmp(libm::fabs(values[x]), libm::fabs(values[y])));
        idx.truncate(k);
    }
    idx.sort_by(|&x, &y| cmp(values[x], values[y]));
    idx.truncate(k);
    if idx.len() == values.len()
        && vecs.len() == n * values.len()
        && idx.iter().enumerate().all(|(q, &i)| q == i)
    {
        return (values.to_vec(), vecs);
    }
    let mut out = Vec::with_capacity(n * idx.len());
    for &q in &idx {
        out.extend_from_slice(&vecs[q * n..(q + 1) * n]);
    }
    (idx.iter().map(|&q| values[q]).collect(), out)
}

/// Residual bound the computed pairs are checked against (see [`accuracy`]'s measure).
const VERIFY_TOL: f64 = 1e-9;

/// Largest residual of column-major pairs, measured as [`accuracy`] does (the columns
/// split between two threads when `threads ≥ 2`).
fn max_residual<T: Scalar<Real = f64>>(
    a: &Csr<T>,
    eps: f64,
    mass: &[f64],
    values: &[f64],
    vecs: &[T],
    threads: usize,
) -> f64 {
    let lmax = values.iter().fold(0.0f64, |m, v| m.max(libm::fabs(*v)));
    pair_residuals(a, eps, mass, Some(values), vecs, lmax, threads)
        .1
        .into_iter()
        .fold(0.0f64, f64::max)
}

/// The Rayleigh quotients `xᴴ(A + εI)x / xᴴMx` of column-major vectors and the residuals
/// of those pairs, measured as [`accuracy`] does with `lmax` as the largest eigenvalue
/// magnitude (NaN residuals come back as infinity).
fn rayleigh_residuals<T: Scalar<Real = f64>>(
    a: &Csr<T>,
    eps: f64,
    mass: &[f64],
    vecs: &[T],
    lmax: f64,
    threads: usize,
) -> (Vec<f64>, Vec<f64>) {
    pair_residuals(a, eps, mass, None, vecs, lmax, threads)
}

/// Residuals of the pairs `(values[j], column j)`, or with `values = None` of the
/// Rayleigh quotients (returned first).
fn pair_residuals<T: Scalar<Real = f64>>(
    a: &Csr<T>,
    eps: f64,
    mass: &[f64],
    values: Option<&[f64]>,
    vecs: &[T],
    lmax: f64,
    threads: usize,
) -> (Vec<f64>, Vec<f64>) {
    let n = mass.len();
    let k = vecs.len().checked_div(n).unwrap_or(0);
    let rho = (0..n)
        .map(|i| libm::fabs(a.get(i, i).map(|x| x.re()).unwrap_or(0.0) + eps) / mass[i])
        .fold(0.0f64, f64::max);
    let floor = (1e-3 * lmax).max(1e-6 * rho).max(1e-300);
    // Half of the columns on each thread (see `residual_part`).
    let input = ResidualInput {
        a,
        eps,
        mass,
        values,
        vecs,
        floor,
    };
    let part = |cols: core::ops::Range<usize>| residual_part(&input, cols);
    let half = if threads >= 2 { k / 2 } else { k };
    let ((mut l0, mut r0), (l1, r1)) =
        crate::par::join(threads, || part(0..half), || part(half..k));
    l0.extend(l1);
    r0.extend(r1);
    (l0, r0)
}

/// Columns per chunk of [`residual_part`].
const RES_CH: usize = 32;

/// What [`residual_part`] reads: the pairs `(values or Rayleigh quotients, columns of
/// vecs)` of `(a + eps·I, mass)`, residuals relative to `max(|λ|, floor)`.
struct ResidualInput<'a, T> {
    a: &'a Csr<T>,
    eps: f64,
    mass: &'a [f64],
    values: Option<&'a [f64]>,
    vecs: &'a [T],
    floor: f64,
}

multiversion! {
    /// Rayleigh quotients (or the given values) and residuals of the columns `cols` (see
    /// [`pair_residuals`]), compiled for AVX-512F or AVX2 where the CPU has them (the same
    /// bits: the sums keep their order).
    fn residual_part<T: Scalar<Real = f64>>(
        input: &ResidualInput<'_, T>,
        cols: core::ops::Range<usize>,
    ) -> (Vec<f64>, Vec<f64>) => residual_part_impl
}

/// The body of [`residual_part`]: columns in chunks of [`RES_CH`], interleaved row-major,
/// so that `A·X` is one sparse-times-dense product (each entry `a_ij` applied to a whole
/// row of `X`) and the sums run across the chunk's columns; every column's sums are formed
/// in the same order as for a single vector (four interleaved partial sums over the rows).
#[inline(always)]
fn residual_part_impl<T: Scalar<Real = f64>>(
    input: &ResidualInput<'_, T>,
    cols: core::ops::Range<usize>,
) -> (Vec<f64>, Vec<f64>) {
    let ResidualInput {
        a,
        eps,
        mass,
        values,
        vecs,
        floor,
    } = *input;
    const CH: usize = RES_CH;
    let n = mass.len();
    let sum4 = |v: [f64; 4]| (v[0] + v[1]) + (v[2] + v[3]);
    let (mut lam_out, mut res_out) = (Vec::new(), Vec::new());
    let w_max = CH.min(cols.len());
    let mut xr = alloc::vec![T::ZERO; n * w_max];
    let mut yr = alloc::vec![T::ZERO; n * w_max];
    let mut c0 = cols.start;
    while c0 < cols.end {
        let w = CH.min(cols.end - c0);
        let (xr, yr) = (&mut xr[..n * w], &mut yr[..n * w]);
        for c in 0..w {
            let col = &vecs[(c0 + c) * n..(c0 + c + 1) * n];
            for (i, &v) in col.iter().enumerate() {
                xr[i * w + c] = v;
            }
        }
        // The shapes match by construction (n × w blocks of an n × n matrix).
        let _ = a.mul_dense(xr, w, yr);
        for (y, x) in yr.iter_mut().zip(xr.iter()) {
            *y += x.scale(eps);
        }
        let mut lam = [0.0f64; CH];
        match values {
            Some(v) => lam[..w].copy_from_slice(&v[c0..c0 + w]),
            None => {
                let (mut num, mut den) = ([[0.0f64; CH]; 4], [[0.0f64; CH]; 4]);
                for i in 0..n {
                    let (x, y) = (&xr[i * w..(i + 1) * w], &yr[i * w..(i + 1) * w]);
                    let (nu, de) = (&mut num[i % 4], &mut den[i % 4]);
                    for c in 0..w {
                        nu[c] += (x[c].conj() * y[c]).re();
                        de[c] += x[c].abs2() * mass[i];
                    }
                }
                for c in 0..w {
                    let s = |a: &[[f64; CH]; 4]| sum4([a[0][c], a[1][c], a[2][c], a[3][c]]);
                    lam[c] = s(&num) / s(&den);
                }
            }
        }
        let (mut r2, mut b2) = ([[0.0f64; CH]; 4], [[0.0f64; CH]; 4]);
        for i in 0..n {
            let (x, y) = (&xr[i * w..(i + 1) * w], &yr[i * w..(i + 1) * w]);
            let (r, b) = (&mut r2[i % 4], &mut b2[i % 4]);
            for c in 0..w {
                let mx = x[c].scale(mass[i]);
                r[c] += (y[c] - mx.scale(lam[c])).abs2();
                b[c] += mx.abs2();
            }
        }
        for c in 0..w {
            let s = |a: &[[f64; CH]; 4]| sum4([a[0][c], a[1][c], a[2][c], a[3][c]]);
            let res = libm::sqrt(s(&r2) / s(&b2).max(1e-300)) / libm::fabs(lam[c]).max(floor);
            lam_out.push(lam[c]);
            res_out.push(if res.is_nan() { f64::INFINITY } else { res });
        }
        c0 += w;
    }
    (lam_out, res_out)
}

/// Checks with Sylvester's inertia that no eigenvalue below the largest one found was
/// missed (a Krylov method can miss copies of an exactly repeated eigenvalue); missing
/// ones are computed by a new run deflated against everything found, and the `k`
/// smallest of the union are kept. Up to 4 rounds.
#[allow(clippy::too_many_arguments)]
fn complete_by_inertia<T: Scalar<Real = f64>>(
    sym: &LdltSymbolic,
    a: &Csr<T>,
    mass: &[f64],
    k: usize,
    eps: f64,
    sigma0: f64,
    found: Found<T>,
    p: &SpectrumParams,
) -> Result<(Vec<f64>, Vec<T>, usize)> {
    let n = mass.len();
    let (mut values, mut vecs, mut restarts, mut counted) = found;
    for _round in 0..4 {
        let top = values.iter().fold(f64::NEG_INFINITY, |m, &v| m.max(v));
        // A count made beforehand serves when it lies above everything found.
        let (probe, below) = match counted.take() {
            Some((c, below)) if top <= c => (c, below),
            _ => {
                let probe = top + 1e-9 * libm::fabs(top).max(1e-12);
                (probe, factor_at(sym, a, mass, probe, eps)?.1)
            }
        };
        let have = values.iter().filter(|&&v| v <= probe).count();
        if below <= have || have >= n {
            return Ok((values, vecs, restarts));
        }
        let (op, _) = factor_at(sym, a, mass, sigma0, eps)?;
        let missing = (below - have).min(n - values.len());
        let (theta, v, r) = run_lanczos(&op, mass, missing, &p.lanczos, &vecs)?;
        restarts += r;
        for (q, &t) in theta.iter().enumerate() {
            values.push(sigma0 + 1.0 / t);
            vecs.extend_from_slice(&v[q * n..(q + 1) * n]);
        }
        (values, vecs) = smallest(&values, vecs, n, k, false);
    }
    Ok((values, vecs, restarts))
}

/// Sorts `values` (column-major `vecs`) ascending, keeping the `k` of least magnitude
/// first when `nearest_zero`.
fn finish<T: Scalar<Real = f64>>(
    values: Vec<f64>,
    vecs: Vec<T>,
    n: usize,
    k: usize,
    nearest_zero: bool,
    restarts: usize,
    eps: f64,
) -> Result<(Vec<f64>, Vec<T>, usize, f64)> {
    let (values, out) = smallest(&values, vecs, n, k, nearest_zero);
    if values.len() < k {
        return Err(Error::NoConvergence {
            wanted: k,
            converged: values.len(),
            iterations: restarts,
        });
    }
    if values.iter().any(|v| !v.is_finite()) {
        return Err(Error::NonFiniteResult {
            what: "eigenvalues",
        });
    }
    Ok((values, out, restarts, eps))
}

/// The `k` eigenpairs nearest 0 of an indefinite `(A + εI, M)`: shift-invert at (about) 0
/// with the largest `|θ|`, then an inertia check that no eigenvalue of magnitude below the
/// largest found was missed (missing ones are computed deflated, up to 4 rounds).
#[allow(clippy::too_many_arguments)]
fn solve_nearest_zero<T: Scalar<Real = f64>>(
    sym: &LdltSymbolic,
    a: &Csr<T>,
    mass: &[f64],
    k: usize,
    eps: f64,
    scale: f64,
    radius: f64,
    p: &SpectrumParams,
) -> Result<(Vec<f64>, Vec<T>, usize)> {
    let n = mass.len();
    // Not exactly at 0: a zero eigenvalue would make θ₀ unbounded and cost the others
    // their accuracy (they are resolved to ε·θ₀). A twentieth of the Weyl estimate of λ_k
    // keeps θ₀/θ_k small; a few extra pairs make up for ranking by |λ − σ| not |λ|.
    // (A trace near zero says nothing about the spectrum: then use the Gershgorin radius.)
    let lambda_k = (3.6 * (k as f64 / n as f64) * scale).max(0.1 * (k as f64 / n as f64) * radius);
    let (op, _, sigma) = factor_near(sym, a, mass, -0.05 * lambda_k, eps, true)?;
    let mut lp = p.lanczos;
    lp.which = super::lanczos::Which::LargestMagnitude;
    lp.block = 1;
    let want = (k + 4).min(n);
    let (theta, mut vecs, mut restarts) = run_lanczos(&op, mass, want, &lp, &[])?;
    let mut values: Vec<f64> = theta.iter().map(|&t| sigma + 1.0 / t).collect();

    for _round in 0..4 {
        let r =
            values.iter().fold(0.0f64, |m, v| m.max(libm::fabs(*v))) * (1.0 + 1e-9) + 1e-12 * scale;
        let (_, below_hi) = factor_at(sym, a, mass, r, eps)?;
        let (_, below_lo) = factor_at(sym, a, mass, -r, eps)?;
        let inside = below_hi.saturating_sub(below_lo);
        let have = values.iter().filter(|v| libm::fabs(**v) < r).count();
        if inside <= have || values.len() >= n {
            break;
        }
        let missing = (inside - have).min(n - values.len());
        let (theta, v, rr) = run_lanczos(&op, mass, missing, &lp, &vecs)?;
        restarts += rr;
        for (q, &t) in theta.iter().enumerate() {
            values.push(sigma + 1.0 / t);
            vecs.extend_from_slice(&v[q * n..(q + 1) * n]);
        }
    }
    Ok((values, vecs, restarts))
}

/// Solves one connected matrix with the retry policy; returns ascending eigenvalues and
/// column-major vectors.
fn solve_connected<T: Scalar<Real = f64>>(
    a: &Csr<T>,
    mass: &[f64],
    k: usize,
    p: &SpectrumParams,
    analysis: Option<&LdltSymbolic>,
) -> Result<(Vec<f64>, Vec<T>, usize, f64)> {
    let n = a.nrows();
    let sym = match analysis {
        Some(s) if s.fits(a) => s.clone(),
        _ => LdltSymbolic::new(a)?,
    };
    let tr_a: f64 = (0..n)
        .map(|i| a.get(i, i).map(|x| x.re()).unwrap_or(0.0))
        .sum();
    let tr_m: f64 = mass.iter().sum();
    let scale = (libm::fabs(tr_a) / tr_m).max(1e-300);
    // Gershgorin lower bound of the spectrum of M⁻¹A (for indefinite matrices).
    let mut gersh = f64::INFINITY;
    let mut radius = 0.0f64;
    for i in 0..n {
        let (cols, vals) = a.row(i);
        let mut d = 0.0;
        let mut off = 0.0;
        for (&j, v) in cols.iter().zip(vals) {
            if j == i {
                d += v.re();
            } else {
                off += libm::sqrt(v.abs2());
            }
        }
        gersh = gersh.min((d - off) / mass[i]);
        radius = radius.max((libm::fabs(d) + off) / mass[i]);
    }
    let mut eps = p.diag_eps;
    let mut sigma = p.sigma.unwrap_or(-0.3 * (k as f64 / n as f64) * scale);
    let want = k;
    // With `nearest_zero`, an indefinite A (an eigenvalue below σ, or a negative one
    // found) is solved by shift-invert at 0 itself (an indefinite LDLᴴ) with the largest
    // |θ|, as SciPy's `sigma=0, which='LM'` does; the definite case needs no extra work.
    let mut last_err = Error::NoConvergence {
        wanted: k,
        converged: 0,
        iterations: 0,
    };
    let mut attempt = 0;
    let mut moves = 0;
    while attempt <= p.retries {
        match solve_once(&sym, a, mass, want, eps, sigma, scale, p)
            .and_then(|found| complete_by_inertia(&sym, a, mass, want, eps, sigma, found, p))
        {
            Ok((values, vecs, r)) => {
                if p.nearest_zero && values.iter().any(|&v| v < 0.0) {
                    let (values, vecs, r) =
                        solve_nearest_zero(&sym, a, mass, k, eps, scale, radius, p)?;
                    return finish(values, vecs, n, k, true, r, eps);
                }
                return finish(values, vecs, n, k, p.nearest_zero, r, eps);
            }
            Err(Error::NotPositiveDefinite { .. }) if p.nearest_zero => {
                let (values, vecs, r) =
                    solve_nearest_zero(&sym, a, mass, k, eps, scale, radius, p)?;
                return finish(values, vecs, n, k, true, r, eps);
            }
            Err(e) => {
                if matches!(
                    e,
                    Error::NotPositiveDefinite { .. } | Error::SingularPivot { .. }
                ) && moves < 4
                {
                    // σ is not below the spectrum (or sits on an eigenvalue): move it
                    // below the Gershgorin bound; the eigenpairs do not depend on σ.
                    moves += 1;
                    // Bisect with Sylvester's inertia between the Gershgorin bound (no
                    // eigenvalue below) and the failed shift, so σ ends just below λ_min.
                    let mut lo = gersh.min(sigma).min(0.0) * 1.05
                        - 1e-8 * scale * libm::pow(10.0, moves as f64);
                    let mut hi = sigma;
                    for _ in 0..14 {
                        let mid = 0.5 * (lo + hi);
                        match factor_at(&sym, a, mass, mid, eps) {
                            Ok((_, 0)) => lo = mid,
                            _ => hi = mid,
                        }
                    }
                    sigma = lo - (0.3 * (k as f64 / n as f64) * scale).max(1e-4 * radius);
                    last_err = e;
                    continue;
                }
                last_err = e;
                attempt += 1;
                // DiffusionNet's retry: a larger diagonal regulariser.
                eps = if p.diag_eps > 0.0 {
                    eps * 10.0
                } else {
                    1e-8 * libm::pow(10.0, attempt as f64 - 1.0)
                };
            }
        }
    }
    Err(last_err)
}

/// The `k` smallest eigenpairs of `(A + εI) φ = λ M φ` (see the module docs).
pub fn generalized_smallest<T: Scalar<Real = f64>>(
    a: &Csr<T>,
    mass: &[f64],
    params: &SpectrumParams,
) -> Result<EigenPairs<T>> {
    generalized_smallest_with(a, mass, params, None)
}

/// [`generalized_smallest`] reusing an LDLᴴ analysis made beforehand (for example on
/// another thread, or for another matrix with the same pattern: a mesh's Laplacian and
/// connection Laplacian). It is used when it [`fits`](LdltSymbolic::fits) `a` and `a` is
/// connected, and ignored otherwise; the results are the same as without it.
pub fn generalized_smallest_with<T: Scalar<Real = f64>>(
    a: &Csr<T>,
    mass: &[f64],
    params: &SpectrumParams,
    analysis: Option<&LdltSymbolic>,
) -> Result<EigenPairs<T>> {
    let n = a.nrows();
    if a.ncols() != n || mass.len() != n {
        return Err(Error::ShapeMismatch {
            what: "eigenproblem matrix / mass",
            expected: n,
            got: mass.len(),
        });
    }
    // The thread budget reaches the Lanczos runs' final products too.
    let mut own = *params;
    own.lanczos.threads = own.threads;
    let params = &own;
    let k = params.k;
    if k == 0 || k > n {
        return Err(Error::InvalidParameter {
            what: "k must be in 1..=number of vertices",
        });
    }
    if !a.all_finite() || !mass.iter().all(|&m| m > 0.0 && m.is_finite()) {
        return Err(Error::InvalidParameter {
            what: "matrix must be finite and mass positive",
        });
    }
    let (comp, ncomp) = components(a);
    // (λ, component, local column)
    let mut all: Vec<(f64, usize, usize)> = Vec::new();
    let mut parts: Vec<(Vec<usize>, Vec<T>, usize)> = Vec::new();
    let mut restarts = 0;
    let mut eps_used = params.diag_eps;
    for c in 0..ncomp {
        let rows: Vec<usize> = (0..n).filter(|&i| comp[i] == c).collect();
        let nc = rows.len();
        let kc = k.min(nc);
        // One component (the usual case) is solved in place; others are copied out.
        let (sub, subm): (Cow<Csr<T>>, Cow<[f64]>) = if ncomp == 1 {
            (Cow::Borrowed(a), Cow::Borrowed(mass))
        } else {
            let mut local = alloc::vec![usize::MAX; n];
            for (li, &gi) in rows.iter().enumerate() {
                local[gi] = li;
            }
            let mut indptr = Vec::with_capacity(nc + 1);
            let mut indices = Vec::new();
            let mut data = Vec::new();
            indptr.push(0);
            for &gi in &rows {
                let (cols, vals) = a.row(gi);
                for (&j, &v) in cols.iter().zip(vals) {
                    // Entries into other components can only be stored zeros.
                    if local[j] != usize::MAX {
                        indices.push(local[j]);
                        data.push(v);
                    }
                }
                indptr.push(indices.len());
            }
            (
                Cow::Owned(Csr::from_parts(nc, nc, indptr, indices, data)?),
                Cow::Owned(rows.iter().map(|&i| mass[i]).collect()),
            )
        };
        let reuse = if ncomp == 1 { analysis } else { None };
        let (vals, vecs, r, eps) = solve_connected(&sub, &subm, kc, params, reuse)?;
        restarts += r;
        eps_used = eps_used.max(eps);
        for (q, &l) in vals.iter().enumerate() {
            all.push((l, c, q));
        }
        parts.push((rows, vecs, nc));
    }
    all.sort_by(|x, y| x.0.partial_cmp(&y.0).unwrap_or(core::cmp::Ordering::Equal));
    let mut values = Vec::with_capacity(k);
    let chosen = &all[..k.min(all.len())];
    for &(l, _, _) in chosen {
        values.push(if params.clip_negative { l.max(0.0) } else { l });
    }
    let vectors = if ncomp == 1 {
        // One component: every entry comes from its column-major vectors; the row-major
        // result is written in order (each row's reads stay within the lines of the
        // previous rows), without zeroing it first.
        let (_, vecs, nc) = &parts[0];
        let mut out = Vec::with_capacity(n * chosen.len());
        for gi in 0..n {
            out.extend(chosen.iter().map(|&(_, _, q)| vecs[q * nc + gi]));
        }
        out
    } else {
        let mut vectors = alloc::vec![T::ZERO; n * k];
        // Column-major parts into the row-major result, eight columns at a time: each
        // row's eight destinations share a cache line (one column at a time wrote every
        // line of the n × k result eight times, a strided pass each).
        for (b, group) in chosen.chunks(8).enumerate() {
            let col0 = b * 8;
            for c in 0..parts.len() {
                let (rows, vecs, nc) = &parts[c];
                for (li, &gi) in rows.iter().enumerate() {
                    let dst = &mut vectors[gi * k + col0..gi * k + col0 + group.len()];
                    for (t, &(_, cc, q)) in group.iter().enumerate() {
                        if cc == c {
                            dst[t] = vecs[q * nc + li];
                        }
                    }
                }
            }
        }
        vectors
    };
    Ok(EigenPairs {
        values,
        vectors,
        n,
        restarts,
        diag_eps_used: eps_used,
    })
}

/// Per-pair residuals `‖(A+εI)φ_j − λ_j Mφ_j‖ / (max(|λ_j|, floor)·‖Mφ_j‖)` and the
/// largest `|ΦᴴMΦ − I|` entry. `floor` keeps the ratio meaningful for eigenvalues at 0
/// (where a relative residual is undefined); `accuracy` uses `1e-3·max|λ|`.
pub fn residuals<T: Scalar<Real = f64>>(
    a: &Csr<T>,
    diag_eps: f64,
    mass: &[f64],
    pairs: &EigenPairs<T>,
    floor: f64,
) -> (Vec<f64>, f64) {
    let n = pairs.n;
    let k = pairs.values.len();
    let mut x = alloc::vec![T::ZERO; n];
    let mut y = alloc::vec![T::ZERO; n];
    let mut res = Vec::with_capacity(k);
    for j in 0..k {
        for i in 0..n {
            x[i] = pairs.vectors[i * k + j];
        }
        let _ = a.mul_vec(&x, &mut y);
        let lam = pairs.values[j];
        let (mut r2, mut b2) = (0.0, 0.0);
        for i in 0..n {
            let ax = y[i] + x[i].scale(diag_eps);
            let mx = x[i].scale(mass[i]);
            r2 += (ax - mx.scale(lam)).abs2();
            b2 += mx.abs2();
        }
        res.push(libm::sqrt(r2 / b2.max(1e-300)) / libm::fabs(lam).max(floor).max(1e-300));
    }
    let mut worst_orth = 0.0f64;
    for p in 0..k {
        for q in p..k {
            let mut s = T::ZERO;
            for i in 0..n {
                s += pairs.vectors[i * k + p].conj() * pairs.vectors[i * k + q].scale(mass[i]);
            }
            let target = if p == q { T::ONE } else { T::ZERO };
            worst_orth = worst_orth.max(libm::sqrt((s - target).abs2()));
        }
    }
    (res, worst_orth)
}

/// `(max residual, max |ΦᴴMΦ − I|)` with [`residuals`] and a floor of
/// `max(1e-3·max|λ|, 1e-6·max_i A_ii/m_i)` (the second term, about `1e-6·λ_max`, is a
/// backward-error scale for spectra that are all near zero)
/// (eigenvalues below that are measured against the floor rather than themselves).
pub fn accuracy<T: Scalar<Real = f64>>(
    a: &Csr<T>,
    diag_eps: f64,
    mass: &[f64],
    pairs: &EigenPairs<T>,
) -> (f64, f64) {
    let lmax = pairs
        .values
        .iter()
        .fold(0.0f64, |m, v| m.max(libm::fabs(*v)));
    // Spectral scale of the matrix, so that an all-zero spectrum is measured sensibly.
    let rho = (0..pairs.n)
        .map(|i| libm::fabs(a.get(i, i).map(|x| x.re()).unwrap_or(0.0) + diag_eps) / mass[i])
        .fold(0.0f64, f64::max);
    let (r, o) = residuals(a, diag_eps, mass, pairs, (1e-3 * lmax).max(1e-6 * rho));
    (r.iter().fold(0.0f64, |m, &x| m.max(x)), o)
}

#[cfg(test)]
mod tests;
