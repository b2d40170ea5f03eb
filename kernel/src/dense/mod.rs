//! Small dense linear algebra in caller-provided memory.
//!
//! - [`sym_eig`]: eigen-decomposition of a real symmetric matrix (Householder
//!   tridiagonalisation followed by implicit QL with Wilkinson shifts — the EISPACK
//!   `tred2`/`tql2` pair), used for the Rayleigh–Ritz step of the Lanczos eigensolver.

mod sym_eig;

pub use sym_eig::{sym_eig, sym_eig_req};
