//! The shift-invert operator `OP = (A − σM)⁻¹ M` for `A φ = λ M φ` with diagonal `M`.
//!
//! `OP` is self-adjoint in the `M`-inner product; its eigenvalue `θ` belongs to
//! `λ = σ + 1/θ` with the same eigenvector, so the largest `θ` are the `λ` nearest `σ`
//! from above. `A − σM` is factored once ([`Ldlt`]), each application is one block solve.

use super::LinOp;
use crate::error::Result;
use crate::scalar::Scalar;
use crate::sparse::{Csr, Ldlt, LdltSymbolic};
use alloc::vec::Vec;

/// `(A − σM)⁻¹ M` as a [`LinOp`].
pub struct ShiftInvert<T: Scalar<Real = f64>> {
    factor: Ldlt<T>,
    mass: Vec<f64>,
}

impl<T: Scalar<Real = f64>> ShiftInvert<T> {
    /// Factors `A + diag(extra) − σ·diag(mass)` (the analysis `sym` is reused).
    pub fn new(
        sym: LdltSymbolic,
        a: &Csr<T>,
        mass: &[f64],
        sigma: f64,
        extra: f64,
    ) -> Result<Self> {
        let shift: Vec<f64> = mass.iter().map(|&m| extra - sigma * m).collect();
        let factor = Ldlt::factor(sym, a, Some(&shift))?;
        Ok(ShiftInvert {
            factor,
            mass: mass.to_vec(),
        })
    }

    /// The factorisation (for its inertia and size).
    pub fn factor(&self) -> &Ldlt<T> {
        &self.factor
    }

    /// Gives back the symbolic analysis.
    pub fn into_symbolic(self) -> LdltSymbolic {
        self.factor.into_symbolic()
    }
}

impl<T: Scalar<Real = f64>> LinOp<T> for ShiftInvert<T> {
    fn n(&self) -> usize {
        self.mass.len()
    }
    fn work_len(&self, b: usize) -> usize {
        self.mass.len() * b
    }
    fn apply(&self, x: &[T], y: &mut [T], b: usize, work: &mut [T]) -> Result<()> {
        self.factor
            .solve_columns_scaled(x, &self.mass, y, b, work)?;
        Ok(())
    }
}
