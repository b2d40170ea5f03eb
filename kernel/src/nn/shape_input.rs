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
        Ok(ShapeInput {
            n,
            k,
            evecs: conv(evecs),
            evals: evals.iter().map(|&x| T::from_f64(x.max(0.0))).collect(),
            mass: conv(mass),
            grad_x_t: gx.adjoint(),
            grad_y_t: gy.adjoint(),
            grad_x: gx,
            grad_y: gy,
        })
    }
}
