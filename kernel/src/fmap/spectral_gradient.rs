//! The spectral gradient operator of DUO-FM (digest §4b.5): `S = pinv(Ψ) G_c`, a dense
//! `k_Q × n` complex matrix that takes a real function's complex vertex gradient
//! `G_c f` to its coefficients in the connection-Laplacian basis `Ψ` (`n × k_Q`).
//! The pseudo-inverse is the unweighted Moore–Penrose one, `(ΨᴴΨ)⁻¹ Ψᴴ`, as in the
//! reference; `ΨᴴΨ` is factorised by Cholesky.

use alloc::vec;
use alloc::vec::Vec;

use crate::dense::{cholesky, cholesky_solve};
use crate::error::{Error, Result};
use crate::sparse::Csr;
use crate::Complex64;

/// `S = (ΨᴴΨ)⁻¹ Ψᴴ G_c`, row-major `kq × n`. `psi` is `n × kq` row-major.
pub fn spectral_gradient(
    psi: &[Complex64],
    kq: usize,
    grad_c: &Csr<Complex64>,
) -> Result<Vec<Complex64>> {
    let n = grad_c.nrows();
    if grad_c.ncols() != n || psi.len() != n * kq {
        return Err(Error::ShapeMismatch {
            what: "cevecs vs complex gradient",
            expected: n * kq,
            got: psi.len(),
        });
    }
    let zero = Complex64::new(0.0, 0.0);
    // P = Ψᴴ G_c (kq × n): row i of G_c scatters conj(Ψ[i, q]) · G_c[i, j] into P[q, j].
    let mut p = vec![zero; kq * n];
    for i in 0..n {
        let (cols, vals) = grad_c.row(i);
        for q in 0..kq {
            let w = psi[i * kq + q].conj();
            for (&j, &v) in cols.iter().zip(vals) {
                p[q * n + j] += w * v;
            }
        }
    }
    let mut g = vec![zero; kq * kq];
    for i in 0..n {
        for a in 0..kq {
            let pa = psi[i * kq + a].conj();
            for b in 0..kq {
                g[a * kq + b] += pa * psi[i * kq + b];
            }
        }
    }
    cholesky(&mut g, kq)?;
    let mut col = vec![zero; kq];
    for j in 0..n {
        for q in 0..kq {
            col[q] = p[q * n + j];
        }
        cholesky_solve(&g, kq, &mut col);
        for q in 0..kq {
            p[q * n + j] = col[q];
        }
    }
    // A nearly rank-deficient Ψ (tiny pivots) or huge entries can overflow.
    if !p.iter().all(|z| z.re.is_finite() && z.im.is_finite()) {
        return Err(Error::NonFiniteResult {
            what: "spectral gradient operator (the complex basis is nearly rank deficient or too large)",
        });
    }
    Ok(p)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Found by the `shape_npz` fuzz target (through `TrainShape::new`): a small basis and
    /// a large gradient overflowed `S` and it came back infinite with `Ok`.
    #[test]
    fn overflowing_operator_is_an_error() {
        let c = |x: f64| Complex64::new(x, 0.0);
        let g = Csr::from_parts(1, 1, vec![0, 1], vec![0], vec![c(1e300)]).unwrap();
        let s = spectral_gradient(&[c(1.0)], 1, &g).unwrap();
        assert_eq!(s, vec![c(1e300)]);
        let r = spectral_gradient(&[c(1e-10)], 1, &g);
        assert!(matches!(r, Err(Error::NonFiniteResult { .. })), "{r:?}");
    }
}
