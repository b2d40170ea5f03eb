//! The regularized functional-map solve of GeomFmaps/DUO-FM, one row at a time
//! (digest §4a, §4b), for real (`C`) and complex Hermitian (`Q`) scalars alike.
//!
//! Given descriptor coefficients `A` (`k1 × d`, source) and `B` (`k2 × d`, target) and a
//! mask `D` (`k2 × k1`), each row of the map minimises `‖X A − B‖² + λ Σ_j D_ij |X_ij|²`:
//! ```text
//! H = A Aᴴ,  R = B Aᴴ,  M_i = H + λ diag(D[i,:])
//! X[i,:] = R[i,:] M_i⁻¹      ⇔   M_i x_i = conj(R[i,:])ᵀ,  X[i,:] = conj(x_i)ᵀ
//! ```
//! Backward (gradients `G = ∂L/∂Re + i ∂L/∂Im`), per row, with `z_i = M_i⁻¹ conj(G_X[i,:])ᵀ`:
//! `G_R[i,:] = conj(z_i)ᵀ`, `G_H −= z_i X[i,:]` (outer product), then
//! `G_A = (G_H + G_Hᴴ) A + G_Rᴴ B` and `G_B = G_R A`. Each `M_i` is factorised once
//! (Cholesky) in the forward pass and reused by the backward pass.

use alloc::vec;
use alloc::vec::Vec;

use crate::dense::{cholesky, cholesky_solve};
use crate::error::{Error, Result};
use crate::scalar::Scalar;

/// The solved map and the factorisations its backward pass reuses.
#[derive(Clone, Debug)]
pub struct RegularizedSolve<T> {
    /// Rows (target basis size).
    pub k2: usize,
    /// Columns (source basis size).
    pub k1: usize,
    /// The map `X` (`k2 × k1`, row-major).
    pub x: Vec<T>,
    /// Cholesky factors of every `M_i` (`k2 · k1 · k1`).
    factors: Vec<T>,
}

/// `X Yᴴ` for row-major `x` (`r1 × d`) and `y` (`r2 × d`).
fn mul_adjoint<T: Scalar<Real = f64>>(x: &[T], r1: usize, y: &[T], r2: usize, d: usize) -> Vec<T> {
    let mut out = vec![T::ZERO; r1 * r2];
    for i in 0..r1 {
        for j in 0..r2 {
            let mut s = T::ZERO;
            for p in 0..d {
                s += x[i * d + p] * y[j * d + p].conj();
            }
            out[i * r2 + j] = s;
        }
    }
    out
}

impl<T: Scalar<Real = f64>> RegularizedSolve<T> {
    /// Solves for the map. `a` is `k1 × d`, `b` is `k2 × d`, `mask` is `k2 × k1`.
    pub fn forward(
        a: &[T],
        b: &[T],
        k1: usize,
        k2: usize,
        d: usize,
        mask: &[f64],
        lambda: f64,
    ) -> Result<Self> {
        if a.len() != k1 * d || b.len() != k2 * d || mask.len() != k1 * k2 {
            return Err(Error::ShapeMismatch {
                what: "regularized solve operands",
                expected: k1 * d,
                got: a.len(),
            });
        }
        if !a.iter().chain(b).all(|v| v.is_finite()) {
            return Err(Error::NonFiniteResult {
                what: "descriptor coefficients",
            });
        }
        let h = mul_adjoint(a, k1, a, k1, d);
        let r = mul_adjoint(b, k2, a, k1, d);
        let mut factors = vec![T::ZERO; k2 * k1 * k1];
        let mut x = vec![T::ZERO; k2 * k1];
        let mut rhs = vec![T::ZERO; k1];
        for i in 0..k2 {
            let m = &mut factors[i * k1 * k1..(i + 1) * k1 * k1];
            m.copy_from_slice(&h);
            for j in 0..k1 {
                m[j * k1 + j] += T::from_real(lambda * mask[i * k1 + j]);
            }
            cholesky(m, k1)?;
            for j in 0..k1 {
                rhs[j] = r[i * k1 + j].conj();
            }
            cholesky_solve(m, k1, &mut rhs);
            for j in 0..k1 {
                x[i * k1 + j] = rhs[j].conj();
            }
        }
        Ok(RegularizedSolve { k2, k1, x, factors })
    }

    /// Gradients `(G_A, G_B)` from `G_X`; `a`, `b` as given to [`forward`](Self::forward).
    pub fn backward(&self, a: &[T], b: &[T], d: usize, gx: &[T]) -> (Vec<T>, Vec<T>) {
        let (k1, k2) = (self.k1, self.k2);
        let mut gh = vec![T::ZERO; k1 * k1];
        let mut gr = vec![T::ZERO; k2 * k1];
        let mut z = vec![T::ZERO; k1];
        for i in 0..k2 {
            let l = &self.factors[i * k1 * k1..(i + 1) * k1 * k1];
            for j in 0..k1 {
                z[j] = gx[i * k1 + j].conj();
            }
            cholesky_solve(l, k1, &mut z);
            for j in 0..k1 {
                gr[i * k1 + j] = z[j].conj();
                for q in 0..k1 {
                    gh[j * k1 + q] -= z[j] * self.x[i * k1 + q];
                }
            }
        }
        // G_A = (G_H + G_Hᴴ) A + G_Rᴴ B ;  G_B = G_R A.
        let mut ga = vec![T::ZERO; k1 * d];
        for j in 0..k1 {
            for q in 0..k1 {
                let s = gh[j * k1 + q] + gh[q * k1 + j].conj();
                let arow = &a[q * d..(q + 1) * d];
                for (o, &v) in ga[j * d..(j + 1) * d].iter_mut().zip(arow) {
                    *o += s * v;
                }
            }
            for i in 0..k2 {
                let s = gr[i * k1 + j].conj();
                let brow = &b[i * d..(i + 1) * d];
                for (o, &v) in ga[j * d..(j + 1) * d].iter_mut().zip(brow) {
                    *o += s * v;
                }
            }
        }
        let mut gb = vec![T::ZERO; k2 * d];
        for i in 0..k2 {
            for j in 0..k1 {
                let s = gr[i * k1 + j];
                let arow = &a[j * d..(j + 1) * d];
                for (o, &v) in gb[i * d..(i + 1) * d].iter_mut().zip(arow) {
                    *o += s * v;
                }
            }
        }
        (ga, gb)
    }
}
