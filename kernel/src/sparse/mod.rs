//! Sparse matrices.
//!
//! - [`Csr`]: compressed sparse row storage, generic over a [`Scalar`](crate::scalar::Scalar)
//!   (real or complex), with products against vectors and dense row-major blocks;
//! - [`Triplets`]: a coordinate-format builder whose duplicates are summed when converted;
//! - [`ordering`]: fill-reducing orderings (nested dissection);
//! - [`ldlt`]: sparse LDLᴴ factorisation (symbolic / numeric / solve).
//!
//! Explicitly stored zeros are kept: the *pattern* of a matrix is meaningful (DiffusionNet
//! reads the mesh edges off the pattern of the cotan Laplacian).

mod csr;
pub mod ldlt;
pub mod ordering;
mod triplets;

pub use csr::Csr;
pub use ldlt::{Ldlt, LdltSymbolic};
pub use triplets::Triplets;
