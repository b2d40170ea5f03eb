//! # duofm-kernel
//!
//! The numerical kernel of **duofm**, a Rust implementation of *Deep Orientation-Aware
//! Functional Maps* (DUO-FM, Donati, Corman & Ovsjanikov, CVPR 2022).
//!
//! The crate is `#![no_std]` + `alloc`: it runs on a microcontroller-class target, in a
//! browser (WebAssembly) and natively. Everything that depends on input returns
//! [`Result`]`<_, `[`Error`]`>`; no input file can make it panic.
//!
//! Layout (one concept per module):
//! - [`scalar`]: the [`Scalar`](scalar::Scalar) trait shared by real and complex code;
//! - [`sparse`]: compressed-row sparse matrices, nested-dissection ordering and the
//!   sparse LDLᴴ factorisation;
//! - [`dense`]: small dense kernels in caller memory (symmetric eigen-decomposition);
//! - [`eigen`]: the shift-invert block Lanczos eigensolver and the per-shape spectra;
//! - [`mesh`]: the triangle mesh, its topology report, clean-up and normalisation;
//! - [`io`]: readers (OFF, OBJ, PLY, STL) and writers (OFF, OBJ, PLY) over `&[u8]`, and
//!   NumPy `.npy`/`.npz` containers;
//! - [`geometry`]: the operators DUO-FM precomputes per shape (cotan Laplacian, masses,
//!   normals and tangent frames, DiffusionNet gradients, the vector-heat connection
//!   Laplacian and the complex 1-ring gradient);
//! - [`correspondence`]: vertex maps and their evaluation (exact k-d tree nearest
//!   neighbours, Dijkstra geodesics on the edge graph, `.vts` ground truth, geodesic
//!   error and mirror fraction);
//! - [`matching`]: a pair matched with a trained network (features, `C`, `T₁₂`, the
//!   orientation repair of broken maps), the glue every host shares;
//! - [`adapt`]: per-pair test-time adaptation of the network with the unsupervised loss.
#![cfg_attr(not(feature = "std"), no_std)]
#![warn(missing_docs)]
#![allow(clippy::needless_range_loop)]

extern crate alloc;
#[cfg(feature = "std")]
extern crate std;

pub mod adapt;
pub mod correspondence;
pub mod dense;
pub mod descriptors;
pub mod eigen;
pub mod error;
pub mod fmap;
pub mod geometry;
pub mod io;
pub mod matching;
pub mod mesh;
mod multiversion;
pub mod nn;
mod par;
pub mod precompute;
pub mod scalar;
mod small_sort;
pub mod sparse;
#[cfg(test)]
mod test_values;
pub mod train;

pub use error::{Error, Result};
pub use num_complex::Complex64;
