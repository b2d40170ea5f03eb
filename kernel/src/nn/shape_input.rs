//! One shape's precomputed operators, converted once to the network's scalar type: the
//! `k` Laplacian eigenpairs (Φ, λ) with the lumped mass `M`, and the DiffusionNet gradient
//! operators `∇_x`, `∇_y` with their transposes for the backward pass. `∇_x` and `∇_y`
//! always share one sparsity pattern (the operators of `duofm spectrum` do; others are
//! padded with explicit zeros to the union of their patterns), so the network applies both
//! in one pass over it ([`crate::nn::spmm`]).

use alloc::vec::Vec;

use crate::error::{Error, Result};
use crate::nn::spmm::same_pattern;
use crate::nn::NnFloat;
use crate::sparse::{Csr, Triplets};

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
        let (gx, gy) = if same_pattern(grad_x, grad_y) {
            (grad_x.map(T::from_f64), grad_y.map(T::from_f64))
        } else {
            let (ux, uy) = (on_union(grad_x, grad_y), on_union(grad_y, grad_x));
            (ux.map(T::from_f64), uy.map(T::from_f64))
        };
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
        Ok(ShapeInput {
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

/// `a` on the union of the sparsity patterns of `a` and `b` (same shape), with explicit
/// zeros where only `b` has entries.
fn on_union(a: &Csr<f64>, b: &Csr<f64>) -> Csr<f64> {
    let mut t = Triplets::with_capacity(a.nrows(), a.ncols(), a.nnz() + b.nnz());
    for i in 0..a.nrows() {
        let (ja, va) = a.row(i);
        for (&j, &v) in ja.iter().zip(va) {
            t.push(i, j, v);
        }
        for &j in b.row(i).0 {
            t.push(i, j, 0.0);
        }
    }
    t.into_csr()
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

    /// Gradient operators with different patterns are padded to their union, values kept.
    #[test]
    fn gradient_patterns_are_unified() {
        let gx = Csr::from_parts(2, 2, vec![0, 1, 2], vec![0, 1], vec![1.0, 2.0]).unwrap();
        let gy = Csr::from_parts(2, 2, vec![0, 2, 2], vec![0, 1], vec![3.0, 4.0]).unwrap();
        let (evecs, evals, mass) = ([1.0, 0.0, 0.0, 1.0], [0.0, 1.0], [0.5, 0.5]);
        let s = ShapeInput::<f64>::from_f64(&evecs, &evals, &mass, &gx, &gy).unwrap();
        assert!(same_pattern(&s.grad_x, &s.grad_y));
        assert!(same_pattern(&s.grad_x_t, &s.grad_y_t));
        assert_eq!(s.grad_x.nnz(), 3);
        for (i, j) in [(0, 0), (0, 1), (1, 0), (1, 1)] {
            assert_eq!(
                s.grad_x.get(i, j).unwrap_or(0.0),
                gx.get(i, j).unwrap_or(0.0)
            );
            assert_eq!(
                s.grad_y.get(i, j).unwrap_or(0.0),
                gy.get(i, j).unwrap_or(0.0)
            );
        }
    }
}
