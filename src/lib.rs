//! `duofm` as a library: what `duofm match` does to two meshes, for the hosts that embed it
//! (the command-line tool, the C library in `capi/`, the Python package in `python/`).
//!
//! - [`archive`]: a mesh's whole precomputation as the bytes of the `.npz` contract;
//! - [`load`]: a mesh read from a file or given as arrays, cleaned and normalised;
//! - [`npz_out`]: kernel arrays into an `.npz` with the project's naming contract;
//! - [`multires`]: the working mesh of a large one (simplified) and the way back;
//! - [`pipeline`]: the model and the kernel's matching glue with shape-named messages;
//! - [`matcher`]: a pair matched in memory, its map in the files' vertex order;
//! - [`report`]: a map's health report and its bounds.
//!
//! The numerics live in the `no_std` kernel, `duofm_kernel`.
#![warn(missing_docs)]

pub mod adapt;
pub mod archive;
pub mod load;
pub mod matcher;
pub mod multires;
pub mod npz_out;
pub mod pipeline;
pub mod report;
