//! The resolvent mask (Ren, Melzi, Ovsjanikov & Wonka 2019) DUO-FM regularizes `C` and `Q`
//! with. With `s = max(λ¹ ∪ λ²)` and `μ = (λ/s)^γ`:
//! ```text
//! D_ij = (μ²_i/(μ²_i² + 1) − μ¹_j/(μ¹_j² + 1))² + (1/(μ²_i² + 1) − 1/(μ¹_j² + 1))²
//!      = |1/(μ²_i − i) − 1/(μ¹_j − i)|²
//! ```
//! rows `i` index the target (shape 2), columns `j` the source (shape 1).

use alloc::vec::Vec;

use crate::error::{Error, Result};

/// The `k2 × k1` resolvent mask (row-major) for eigenvalues `evals1` (`k1`, source) and
/// `evals2` (`k2`, target). Negative eigenvalues are clipped to 0.
///
/// Errors: [`Error::InvalidParameter`] unless `γ` is finite and `≥ 0` (a negative `γ`
/// sends a zero eigenvalue to `μ = ∞`); [`Error::NonFiniteResult`] when the eigenvalues
/// are all zero or one is not finite.
pub fn resolvent_mask(evals1: &[f64], evals2: &[f64], gamma: f64) -> Result<Vec<f64>> {
    if !gamma.is_finite() || gamma < 0.0 {
        return Err(Error::InvalidParameter {
            what: "resolvent mask exponent gamma must be finite and non-negative",
        });
    }
    let s = evals1
        .iter()
        .chain(evals2)
        .fold(0.0f64, |m, &v| if v > m { v } else { m });
    if s.is_nan()
        || s <= 0.0
        || !s.is_finite()
        || !evals1.iter().chain(evals2).all(|v| v.is_finite())
    {
        return Err(Error::NonFiniteResult {
            what: "eigenvalues for the resolvent mask (all zero or not finite)",
        });
    }
    let mu = |l: f64| libm::pow(l.max(0.0) / s, gamma);
    let parts = |m: f64| (m / (m * m + 1.0), 1.0 / (m * m + 1.0));
    let p1: Vec<(f64, f64)> = evals1.iter().map(|&l| parts(mu(l))).collect();
    let mut d = Vec::with_capacity(evals1.len() * evals2.len());
    for &l2 in evals2 {
        let (re2, im2) = parts(mu(l2));
        for &(re1, im1) in &p1 {
            d.push((re2 - re1) * (re2 - re1) + (im2 - im1) * (im2 - im1));
        }
    }
    Ok(d)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Found by the `fmap_solve` fuzz target: a negative `γ` made `μ = 0^γ = ∞` for a zero
    /// eigenvalue and the mask came back with NaN entries.
    #[test]
    fn bad_gamma_is_an_error_not_nan() {
        let (e1, e2) = ([2e10, 0.0, 4e9], [-4e11, 1.7e10, -2e10]);
        for g in [-0.375, f64::NAN, f64::INFINITY] {
            let r = resolvent_mask(&e1, &e2, g);
            assert!(
                matches!(r, Err(Error::InvalidParameter { .. })),
                "{g}: {r:?}"
            );
        }
        for g in [0.0, 0.5, 1e6] {
            let d = resolvent_mask(&e1, &e2, g).unwrap();
            assert!(d.iter().all(|v| v.is_finite() && *v >= 0.0), "{g}: {d:?}");
        }
    }
}
