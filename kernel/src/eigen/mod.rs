//! Eigensolvers.
//!
//! - [`lanczos`]: a thick-restart block Lanczos method for the largest eigenvalues of an
//!   operator self-adjoint in the `M`-inner product `⟨x, y⟩_M = Σ conj(x_i) m_i y_i`,
//!   with full reorthogonalisation, written once for `f64` and `Complex64`;
//! - [`shift_invert`]: the operator `(A − σM)⁻¹ M` over a sparse [`Ldlt`](crate::sparse::Ldlt),
//!   whose largest eigenvalues `θ` give the eigenvalues `λ = σ + 1/θ` of `A φ = λ M φ`
//!   closest to `σ`;
//! - `refine`: one Rayleigh–Ritz step of approximate eigenvectors with a definite
//!   shift-invert factor;
//! - [`spectrum`]: the per-shape spectra DUO-FM needs (the `k` smallest eigenpairs of the
//!   cotan Laplacian with DiffusionNet's shift and retry policy, and of the connection
//!   Laplacian), split by connected components.

pub mod lanczos;
mod refine;
pub mod shift_invert;
pub mod spectrum;

pub use lanczos::{lanczos_largest, lanczos_req, LanczosInfo, LanczosParams, LinOp, Which};
pub use shift_invert::ShiftInvert;
pub use spectrum::{
    accuracy, generalized_smallest, generalized_smallest_with, EigenPairs, SpectrumParams,
};
pub(crate) mod kernels;
