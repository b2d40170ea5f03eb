//! Small dense linear algebra in caller-provided memory.
//!
//! - [`sym_eig`]: eigen-decomposition of a real symmetric matrix (Householder
//!   tridiagonalisation followed by implicit QL with Wilkinson shifts — the EISPACK
//!   `tred2`/`tql2` pair), used for the Rayleigh–Ritz step of the Lanczos eigensolver.
//! - [`band_eig`]: all eigenvalues and selected eigenvectors of a symmetric band matrix
//!   (Givens band reduction, QL, inverse iteration): the same step when the projected
//!   matrix is banded, as it is without restarts.
//! - [`cholesky`]: dense Hermitian Cholesky factorisation and solve (real or complex).
//! - [`gemm`]: the packed, cache-blocked matrix multiply on strided views with SIMD
//!   micro-kernels (AVX-512, AVX2+FMA, wasm simd128, portable) that DiffusionNet runs on.
//! - [`ordered`]: register-tiled products whose sums keep a fixed order (the same bits on
//!   every platform), for ZoomOut.

mod band_eig;
mod cholesky;
pub mod gemm;
pub(crate) mod ordered;
mod sym_eig;

pub use band_eig::{
    band_eig, band_eig_req, band_eig_values, band_eig_vectors, is_banded, MAX_BAND,
};
pub use cholesky::{cholesky, cholesky_solve};
pub use gemm::{gemm, gemm_req, gemm_req_for, GemmScalar, MatMut, MatRef};
pub use sym_eig::{sym_eig, sym_eig_req};
