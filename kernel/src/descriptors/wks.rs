//! Wave Kernel Signature (Aubry, Schlickewei & Cremers 2011) in the automatic form of
//! DUO-FM's `auto_WKS` (identical to pyFM's), digest §3:
//!
//! 1. `e_min = log |λ|₍₁₎` (second smallest), `e_max = log |λ|₍k−1₎` (largest);
//! 2. `σ = 7 (e_max − e_min) / E`, then `e_min += 2σ`, `e_max −= 2σ`;
//! 3. energies `e_t = linspace(e_min, e_max, E)`;
//! 4. eigenpairs with `λ ≤ 1e-5` are dropped;
//! 5. `WKS(x, t) = Σ_k φ_k(x)² g_tk / Σ_k g_tk`, `g_tk = exp(−(e_t − log λ_k)² / (2σ²))`.
//!
//! Evaluated as one product `(Φ ⊙ Φ) Wᵀ` with the normalised weights `W` (`E × k`).

use alloc::vec;
use alloc::vec::Vec;

use crate::dense::{gemm, gemm_req, MatMut, MatRef};
use crate::error::{Error, Result};
use crate::io::shape_npz::ShapeData;

/// WKS settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WksParams {
    /// Number of energies `E` (DUO-FM: 128).
    pub n_energies: usize,
    /// Eigenvalues at or below this are dropped (DUO-FM: `1e-5`).
    pub min_eval: f64,
}

impl Default for WksParams {
    fn default() -> Self {
        WksParams {
            n_energies: 128,
            min_eval: 1e-5,
        }
    }
}

/// The WKS of a precomputed shape with the default settings (the network's input and the
/// descriptors of the repair's solves): [`wks`] on its spectrum.
pub fn shape_wks(d: &ShapeData) -> Result<Vec<f64>> {
    wks(&d.evals, &d.evecs, d.n(), &WksParams::default())
}

/// The WKS of every vertex: `n × E`, row-major. `evecs` is `n × k` row-major.
pub fn wks(evals: &[f64], evecs: &[f64], n: usize, p: &WksParams) -> Result<Vec<f64>> {
    let k = evals.len();
    if evecs.len() != n * k {
        return Err(Error::ShapeMismatch {
            what: "evecs (n × k)",
            expected: n * k,
            got: evecs.len(),
        });
    }
    if k < 3 || p.n_energies < 2 {
        return Err(Error::InvalidParameter {
            what: "WKS needs at least 3 eigenpairs and 2 energies",
        });
    }
    if !evals.iter().chain(evecs).all(|v| v.is_finite()) {
        return Err(Error::NonFiniteResult {
            what: "eigenpairs for WKS",
        });
    }
    let mut abs: Vec<f64> = evals.iter().map(|l| l.abs()).collect();
    abs.sort_by(|a, b| a.total_cmp(b));
    if abs[1] <= 0.0 {
        return Err(Error::Degenerate {
            what: "WKS: the second eigenvalue is zero (several components?)",
            index: 1,
        });
    }
    let ne = p.n_energies;
    let (mut e_min, mut e_max) = (libm::log(abs[1]), libm::log(abs[k - 1]));
    let sigma = 7.0 * (e_max - e_min) / ne as f64;
    e_min += 2.0 * sigma;
    e_max -= 2.0 * sigma;
    if sigma.is_nan() || sigma <= 0.0 {
        return Err(Error::Degenerate {
            what: "WKS: all eigenvalues are equal",
            index: 0,
        });
    }
    let keep: Vec<usize> = (0..k).filter(|&i| evals[i] > p.min_eval).collect();
    let kk = keep.len();
    if kk == 0 {
        return Err(Error::Degenerate {
            what: "WKS: no eigenvalue above the cut-off",
            index: 0,
        });
    }
    // Normalised weights W[t, j] = g_tj / Σ_j g_tj.
    let mut w = vec![0.0f64; ne * kk];
    for t in 0..ne {
        let e = e_min + (e_max - e_min) * t as f64 / (ne - 1) as f64;
        let row = &mut w[t * kk..(t + 1) * kk];
        let mut s = 0.0;
        for (j, &q) in keep.iter().enumerate() {
            let d = e - libm::log(evals[q]);
            row[j] = libm::exp(-d * d / (2.0 * sigma * sigma));
            s += row[j];
        }
        if s > 0.0 {
            for v in row.iter_mut() {
                *v /= s;
            }
        }
    }
    let mut sq = vec![0.0f64; n * kk];
    for i in 0..n {
        for (j, &q) in keep.iter().enumerate() {
            let v = evecs[i * k + q];
            sq[i * kk + j] = v * v;
        }
    }
    let mut out = vec![0.0f64; n * ne];
    let mut work = vec![0.0f64; gemm_req()];
    gemm(
        1.0,
        MatRef::row_major(&sq, n, kk)?,
        MatRef::row_major(&w, ne, kk)?.t(),
        0.0,
        MatMut::row_major(&mut out, n, ne)?,
        &mut work,
    )?;
    // Finite eigenvectors above ~1e154 square to infinity.
    if !out.iter().all(|v| v.is_finite()) {
        return Err(Error::NonFiniteResult {
            what: "WKS descriptors (eigenvector entries too large)",
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Found by the `shape_npz` fuzz target: a finite eigenvector entry of 1e300 squared
    /// to infinity and the descriptors came back infinite with `Ok`.
    #[test]
    fn huge_eigenvectors_are_an_error_not_infinity() {
        let evals = [0.0625, 6.25, 6.875];
        let mut evecs = [1.25, 1.3125, 0.0, 1.375, 1.4375, 0.5];
        let p = WksParams::default();
        assert!(wks(&evals, &evecs, 2, &p)
            .unwrap()
            .iter()
            .all(|v| v.is_finite()));
        evecs[5] = 1e300;
        let r = wks(&evals, &evecs, 2, &p);
        assert!(matches!(r, Err(Error::NonFiniteResult { .. })), "{r:?}");
    }
}
