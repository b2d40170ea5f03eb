//! One shape's precomputed operators, converted once to the network's scalar type: the
//! `k` Laplacian eigenpairs (Φ, λ) with the lumped mass `M`, and the DiffusionNet gradient
//! operators `∇_x`, `∇_y` with their transposes for the backward pass.

use alloc::vec::Vec;

use crate::error::{Error, Result};
use crate::nn::NnFloat;
use crate::sparse::Csr;

/// The operators a DiffusionNet forward/backward pass reads.
#[derive(Clone, Debug)]
pub struct ShapeInput<T> {
    /// Vertices.
    pub n: usize,
    /// Eigenpairs.
    pub k: usize,
    /// `Φ`, `n × k` row-major, `ΦᵀMΦ = I`.
    pub evecs: Vec<T>,
    /// `λ`, ascending, `≥ 0`.
    pub evals: Vec<T>,
    /// Lumped mass (the diagonal of `M`).
    pub mass: Vec<T>,
    /// `∇_x` (`n × n`).
    pub grad_x: Csr<T>,
    /// `∇_y`.
    pub grad_y: Csr<T>,
    /// `∇_xᵀ`.
    pub grad_x_t: Csr<T>,
    /// `∇_yᵀ`.
    pub grad_y_t: Csr<T>,
    /// Whether `∇_x` and `∇_y` have one sparsity pattern (as the operators of
    /// `duofm spectrum` do), so both apply in one pass ([`crate::nn::spmm::spmm_pair`]).
    pub grad_pattern_shared: bool,
}

impl<T: NnFloat> ShapeInput<T> {
    /// Converts `f64` operators (as `duofm spectrum` computes them) to `T`.
    ///
    /// Errors if the sizes disagree or any value is not finite.
    pub fn from_f64(
        evecs: &[f64],
        evals: &[f64],
        mass: &[f64],
        grad_x: &Csr<f64>,
        grad_y: &Csr<f64>,
    ) -> Result<Self> {
        let n = mass.len();
        let k = evals.len();
        if n == 0 {
            return Err(Error::EmptyMesh);
        }
        if evecs.len() != n * k {
            return Err(Error::ShapeMismatch {
                what: "evecs (n × k)",
                expected: n * k,
                got: evecs.len(),
            });
        }
        for g in [grad_x, grad_y] {
            if g.nrows() != n || g.ncols() != n {
                return Err(Error::ShapeMismatch {
                    what: "gradient operator (n × n)",
                    expected: n,
                    got: g.nrows(),
                });
            }
            if !g.all_finite() {
                return Err(Error::NonFiniteResult {
                    what: "gradient operator",
                });
            }
        }
        if !evecs.iter().chain(evals).chain(mass).all(|v| v.is_finite()) {
            return Err(Error::NonFiniteResult {
                what: "eigenpairs or mass",
            });
        }
        let conv = |v: &[f64]| v.iter().map(|&x| T::from_f64(x)).collect::<Vec<T>>();
        let gx = grad_x.map(T::from_f64);
        let gy = grad_y.map(T::from_f64);
        // Finite f64 values beyond T's range (f32: 3.4e38) convert to infinity.
        let (evecs, mass) = (conv(evecs), conv(mass));
        if !(evecs.iter().chain(&mass).all(|v| v.is_finite())
            && evals.iter().all(|&x| T::from_f64(x.max(0.0)).is_finite())
            && gx.all_finite()
            && gy.all_finite())
        {
            return Err(Error::NonFiniteResult {
                what: "operators converted to the network's precision (values too large)",
            });
        }
        let (gxt, gyt) = (gx.adjoint(), gy.adjoint());
        let grad_pattern_shared =
            crate::nn::spmm::same_pattern(&gx, &gy) && crate::nn::spmm::same_pattern(&gxt, &gyt);
        Ok(ShapeInput {
            grad_pattern_shared,
            n,
            k,
            evecs,
            evals: evals.iter().map(|&x| T::from_f64(x.max(0.0))).collect(),
            mass,
            grad_x_t: gxt,
            grad_y_t: gyt,
            grad_x: gx,
            grad_y: gy,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use alloc::vec;

    /// Found by the `shape_npz` fuzz target: finite `f64` operators beyond `f32`'s range
    /// became infinite `f32` network inputs without an error.
    #[test]
    fn values_beyond_f32_are_an_error() {
        let id = Csr::from_parts(2, 2, vec![0, 1, 2], vec![0, 1], vec![1.0, 1.0]).unwrap();
        let (evecs, evals, mass) = ([1.0, 0.0, 0.0, 1.0], [0.0, 1.0], [0.5, 0.5]);
        assert!(ShapeInput::<f32>::from_f64(&evecs, &evals, &mass, &id, &id).is_ok());
        let big = [1e39, 0.0, 0.0, 1.0];
        let r = ShapeInput::<f32>::from_f64(&big, &evals, &mass, &id, &id);
        assert!(matches!(r, Err(Error::NonFiniteResult { .. })), "{r:?}");
        let r = ShapeInput::<f32>::from_f64(&evecs, &[0.0, 1e40], &mass, &id, &id);
        assert!(matches!(r, Err(Error::NonFiniteResult { .. })), "{r:?}");
        let g = Csr::from_parts(2, 2, vec![0, 1, 2], vec![0, 1], vec![1e39, 1.0]).unwrap();
        let r = ShapeInput::<f32>::from_f64(&evecs, &evals, &mass, &g, &id);
        assert!(matches!(r, Err(Error::NonFiniteResult { .. })), "{r:?}");
        // f64 keeps them.
        assert!(ShapeInput::<f64>::from_f64(&big, &evals, &mass, &g, &id).is_ok());
    }
}
