//! The smallest eigenpairs of `A φ = λ M φ` (A Hermitian PSD sparse, M diagonal positive),
//! the way DUO-FM precomputes them.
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
//! - Eigenvalues are ascending; optionally clipped at 0 (DiffusionNet does); eigenvectors
//!   are `M`-orthonormal, stored row-major `n × k` (row = vertex).

use super::lanczos::{lanczos_largest, lanczos_req, LanczosParams};
use super::shift_invert::ShiftInvert;
use super::LinOp;
use crate::error::{Error, Result};
use crate::scalar::Scalar;
use crate::sparse::{Csr, LdltSymbolic};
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
    /// Lanczos settings.
    pub lanczos: LanczosParams,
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
            lanczos: LanczosParams {
                block: 4,
                ..LanczosParams::default()
            },
        }
    }
    /// DUO-FM's connection-Laplacian spectrum: `eigsh(Lconn, k, M_vor, sigma=0)`.
    pub fn connection(k: usize) -> Self {
        SpectrumParams {
            k,
            diag_eps: 0.0,
            sigma: None,
            retries: 4,
            clip_negative: false,
            lanczos: LanczosParams::default(),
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

/// Connected components of the graph of `a`: (component id per row, count).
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
            for &u in a.row(v).0 {
                if comp[u] == usize::MAX {
                    comp[u] = count;
                    stack.push(u);
                }
            }
        }
        count += 1;
    }
    (comp, count)
}

/// Solves one connected matrix; returns ascending eigenvalues and column-major vectors.
fn solve_connected<T: Scalar<Real = f64>>(
    a: &Csr<T>,
    mass: &[f64],
    k: usize,
    p: &SpectrumParams,
) -> Result<(Vec<f64>, Vec<T>, usize, f64)> {
    let n = a.nrows();
    let mut sym = Some(LdltSymbolic::new(a)?);
    let rho = (0..n)
        .map(|i| a.get(i, i).map(|x| x.re()).unwrap_or(0.0) / mass[i])
        .fold(0.0f64, f64::max)
        .max(1e-300);
    let mut eps = p.diag_eps;
    let tr_a: f64 = (0..n)
        .map(|i| a.get(i, i).map(|x| x.re()).unwrap_or(0.0))
        .sum();
    let tr_m: f64 = mass.iter().sum();
    let auto = -0.3 * (k as f64 / n as f64) * (tr_a / tr_m).max(1e-300);
    let mut sigma = p.sigma.unwrap_or(auto);
    let mut last_err = Error::NoConvergence {
        wanted: k,
        converged: 0,
        iterations: 0,
    };
    for attempt in 0..=p.retries {
        if attempt > 0 {
            eps = if p.diag_eps > 0.0 {
                eps * 10.0
            } else {
                1e-8 * libm::pow(10.0, attempt as f64 - 1.0)
            };
        }
        let s = sym.take().ok_or(Error::OutOfMemory)?;
        let op = match ShiftInvert::new(s.clone(), a, mass, sigma, eps) {
            Ok(op) => op,
            Err(e) => {
                last_err = e;
                sym = Some(s);
                sigma = sigma.min(-eps.max(1e-8) * rho * 1e-6);
                continue;
            }
        };
        if op.factor().negative_pivots() > 0 {
            // σ is above part of the spectrum: move it below and retry.
            sigma = sigma.min(-eps.max(1e-8) * rho * 1e-6);
            last_err = Error::NotPositiveDefinite { pivot: 0 };
            sym = Some(op.into_symbolic());
            continue;
        }
        let lp = p.lanczos;
        let (ns, nr) = lanczos_req::<T>(n, k, &lp, op.work_len(lp.block.max(1)))?;
        let mut work = alloc::vec![T::ZERO; ns];
        let mut rwork = alloc::vec![0.0; nr];
        let mut theta = alloc::vec![0.0; k];
        let mut vecs = alloc::vec![T::ZERO; n * k];
        match lanczos_largest(
            &op, mass, k, &lp, &mut theta, &mut vecs, &mut work, &mut rwork,
        ) {
            Ok(info) => {
                // θ descending ↦ λ ascending (θ > 0 for a definite factor).
                let values: Vec<f64> = theta.iter().map(|&t| sigma + 1.0 / t).collect();
                if values.iter().any(|v| !v.is_finite()) {
                    return Err(Error::NonFiniteResult {
                        what: "eigenvalues",
                    });
                }
                return Ok((values, vecs, info.restarts, eps));
            }
            Err(e) => {
                last_err = e;
                sym = Some(op.into_symbolic());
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
    let n = a.nrows();
    if a.ncols() != n || mass.len() != n {
        return Err(Error::ShapeMismatch {
            what: "eigenproblem matrix / mass",
            expected: n,
            got: mass.len(),
        });
    }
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
        let (sub, subm) = if ncomp == 1 {
            (a.clone(), mass.to_vec())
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
                    indices.push(local[j]);
                    data.push(v);
                }
                indptr.push(indices.len());
            }
            (
                Csr::from_parts(nc, nc, indptr, indices, data)?,
                rows.iter().map(|&i| mass[i]).collect(),
            )
        };
        let (vals, vecs, r, eps) = solve_connected(&sub, &subm, kc, params)?;
        restarts += r;
        eps_used = eps_used.max(eps);
        for (q, &l) in vals.iter().enumerate() {
            all.push((l, c, q));
        }
        parts.push((rows, vecs, nc));
    }
    all.sort_by(|x, y| x.0.partial_cmp(&y.0).unwrap_or(core::cmp::Ordering::Equal));
    let mut values = Vec::with_capacity(k);
    let mut vectors = alloc::vec![T::ZERO; n * k];
    for (col, &(l, c, q)) in all.iter().take(k).enumerate() {
        values.push(if params.clip_negative { l.max(0.0) } else { l });
        let (rows, vecs, nc) = &parts[c];
        for (li, &gi) in rows.iter().enumerate() {
            vectors[gi * k + col] = vecs[q * nc + li];
        }
    }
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
/// (where a relative residual is undefined); `accuracy` uses `1e-8·max|λ|`.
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

/// `(max residual, max |ΦᴴMΦ − I|)` with [`residuals`] and a floor of `1e-8·max|λ|`.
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
    let (r, o) = residuals(a, diag_eps, mass, pairs, 1e-8 * lmax);
    (r.iter().fold(0.0f64, |m, &x| m.max(x)), o)
}

#[cfg(test)]
mod tests;
