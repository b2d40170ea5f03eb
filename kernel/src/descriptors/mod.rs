//! Per-vertex shape descriptors.
//!
//! - [`wks`]: the Wave Kernel Signature exactly as DUO-FM's `auto_WKS` computes it (the
//!   network's input).
//! - [`orientation`]: fields `⟨n × ∇f, ∇h⟩` of pairs of features, which change sign under
//!   a reflection (orientation-aware matching).

pub mod orientation;
pub mod wks;

pub use orientation::{orientation_descriptors, OrientationParams};
pub use wks::{shape_wks, wks, WksParams};
