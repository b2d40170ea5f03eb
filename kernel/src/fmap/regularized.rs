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
    ///
    /// Errors: [`Error::ShapeMismatch`] for operands of the wrong size,
    /// [`Error::NonFiniteResult`] for non-finite `a`/`b` or a map that overflows, and
    /// [`Error::NotPositiveDefinite`] when some `M_i` is not (numerically) positive definite
    /// (a NaN or infinite `λ·D` included).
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
        // A positive but tiny pivot, or a huge `B Aᴴ`, can overflow the solve.
        if !x.iter().all(|v| v.is_finite()) {
            return Err(Error::NonFiniteResult {
                what: "functional map (the regularized system is too ill-conditioned or its values too large)",
            });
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Complex64;
    use proptest::prelude::*;

    fn norm<T: Scalar<Real = f64>>(v: &[T]) -> f64 {
        v.iter().map(|z| z.abs2()).sum::<f64>().sqrt()
    }

    /// Checks that every row of `X` satisfies `X[i,:] M_i = R[i,:]`, `M_i = AAᴴ + λ diag(D[i,:])`,
    /// to the backward error of a Cholesky solve (`c n² ε (‖M_i‖ ‖X[i,:]‖ + ‖R[i,:]‖)`),
    /// and that `backward` is the adjoint of the linear map `B ↦ X`.
    #[allow(clippy::too_many_arguments)]
    fn check<T: Scalar<Real = f64>>(
        a: &[T],
        b: &[T],
        k1: usize,
        k2: usize,
        d: usize,
        mask: &[f64],
        lambda: f64,
        gx: &[T],
        db: &[T],
    ) -> core::result::Result<(), TestCaseError> {
        let sol = RegularizedSolve::forward(a, b, k1, k2, d, mask, lambda).unwrap();
        prop_assert!(sol.x.iter().all(|v| v.is_finite()));
        let h = mul_adjoint(a, k1, a, k1, d);
        let r = mul_adjoint(b, k2, a, k1, d);
        for i in 0..k2 {
            let mut m = h.clone();
            for j in 0..k1 {
                m[j * k1 + j] += T::from_real(lambda * mask[i * k1 + j]);
            }
            let xi = &sol.x[i * k1..(i + 1) * k1];
            let ri = &r[i * k1..(i + 1) * k1];
            let res: Vec<T> = (0..k1)
                .map(|q| {
                    let mut z = -ri[q];
                    for j in 0..k1 {
                        z += xi[j] * m[j * k1 + q];
                    }
                    z
                })
                .collect();
            let tol = 16.0 * ((3 * k1 + 2) * (k1 + 1)) as f64 * f64::EPSILON;
            let bound = tol * (norm(&m) * norm(xi) + norm(ri));
            prop_assert!(
                norm(&res) <= bound,
                "row {}: residual {:e} > {:e}",
                i,
                norm(&res),
                bound
            );
        }
        // Adjoint: Re⟨G_X, X(δB)⟩ = Re⟨G_B, δB⟩ (X is linear in B).
        let (_, gb) = sol.backward(a, b, d, gx);
        let dx = RegularizedSolve::forward(a, db, k1, k2, d, mask, lambda)
            .unwrap()
            .x;
        let dot = |g: &[T], v: &[T]| {
            g.iter()
                .zip(v)
                .map(|(g, v)| (g.conj() * *v).re())
                .sum::<f64>()
        };
        let (lhs, rhs) = (dot(gx, &dx), dot(&gb, db));
        let scale = norm(gx) * norm(&dx) + norm(&gb) * norm(db);
        prop_assert!(
            (lhs - rhs).abs() <= 1e-9 * scale + 1e-300,
            "adjoint: {:e} vs {:e}",
            lhs,
            rhs
        );
        Ok(())
    }

    /// Sizes, then `A`, `B`, `δB`, `G_X` (as (re, im) pairs), a positive mask and `λ > 0`.
    #[allow(clippy::type_complexity)]
    fn case() -> impl Strategy<
        Value = (
            (usize, usize, usize),
            (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>),
            Vec<f64>,
            f64,
        ),
    > {
        (1usize..=6, 1usize..=6, 0usize..=8).prop_flat_map(|(k1, k2, d)| {
            let v = |n: usize| prop::collection::vec(-10.0f64..10.0, 2 * n);
            (
                Just((k1, k2, d)),
                (v(k1 * d), v(k2 * d), v(k2 * d), v(k1 * k2)),
                prop::collection::vec(0.1f64..2.0, k1 * k2),
                0.01f64..100.0,
            )
        })
    }

    fn real(v: &[f64]) -> Vec<f64> {
        v.chunks_exact(2).map(|c| c[0]).collect()
    }

    fn cplx(v: &[f64]) -> Vec<Complex64> {
        v.chunks_exact(2)
            .map(|c| Complex64::new(c[0], c[1]))
            .collect()
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

        #[test]
        fn real_solve_satisfies_normal_equations(
            ((k1, k2, d), (a, b, db, gx), mask, lambda) in case()
        ) {
            check(&real(&a), &real(&b), k1, k2, d, &mask, lambda, &real(&gx), &real(&db))?;
        }

        #[test]
        fn complex_solve_satisfies_normal_equations(
            ((k1, k2, d), (a, b, db, gx), mask, lambda) in case()
        ) {
            check(&cplx(&a), &cplx(&b), k1, k2, d, &mask, lambda, &cplx(&gx), &cplx(&db))?;
        }
    }

    /// Found by the `fmap_solve` fuzz target: a finite but huge `B Aᴴ` overflowed the
    /// solve, and the map came back infinite with `Ok`.
    #[test]
    fn overflowing_map_is_an_error() {
        let a = [1e10f64, 0.0];
        let b = [1e300f64, 1e300];
        let r = RegularizedSolve::forward(&a, &b, 1, 1, 2, &[1.0], 1.0);
        assert!(matches!(r, Err(Error::NonFiniteResult { .. })), "{r:?}");
        let a = [Complex64::new(1e10, 1e10)];
        let b = [Complex64::new(1e300, -1e300)];
        let r = RegularizedSolve::forward(&a, &b, 1, 1, 1, &[1.0], 1.0);
        assert!(matches!(r, Err(Error::NonFiniteResult { .. })), "{r:?}");
        // Moderate values of the same shape still solve.
        assert!(
            RegularizedSolve::forward(&[1.0f64, 0.0], &[2.0, 3.0], 1, 1, 2, &[1.0], 1.0).is_ok()
        );
    }
}
