//! Per-vertex shape descriptors used as network input.
//!
//! - [`wks`]: the Wave Kernel Signature exactly as DUO-FM's `auto_WKS` computes it.

pub mod wks;

pub use wks::{wks, WksParams};
