//! DiffusionNet (Sharp et al., ACM TOG 2022) exactly as DUO-FM instantiates it, with a
//! hand-written backward pass for every layer, and the Adam optimiser.
//!
//! Each layer keeps its forward and backward side by side in one file:
//! - [`linear`]: `Y = X Wᵀ + b` (PyTorch's `(out, in)` weight layout);
//! - [`spmm`]: sparse × dense products with the gradient operators;
//! - [`diffusion`]: learned spectral diffusion `Φ (e^{−λ t} ⊙ Φᵀ M x)`;
//! - [`gradient_features`]: `tanh(Re(conj(v) ⊙ (A_re + i A_im) v))` on the gradients
//!   `v = ∇_x + i ∇_y` of the diffused features;
//! - [`block`]: one DiffusionNet block (diffusion, gradient features, MLP, residual);
//! - [`network`]: the whole network, its [`Tape`](network::Tape) of activations, and the
//!   parameter layout named like PyTorch's `state_dict`;
//! - [`adam`]: Adam (Kingma & Ba 2015) as PyTorch implements it;
//! - [`rng`]: the seeded generator behind initialisation and dropout masks;
//! - [`fast_math`]: a vectorisable `f32` `tanh`;
//! - [`shape_input`]: one shape's precomputed operators converted to the network's scalar.
//! - [`weights`]: loading and saving the parameters as safetensors under PyTorch names.
//!
//! Parameters and activations are `f32` as in the reference; everything is generic over
//! [`NnFloat`], and the `f64` instantiation is what the finite-difference gradient checks
//! run on. The dense products go through [`crate::dense::gemm`].

pub mod adam;
pub mod block;
pub mod diffusion;
pub mod fast_math;
pub mod gradient_features;
pub mod linear;
pub mod network;
pub mod rng;
pub mod shape_input;
pub mod spmm;
pub mod weights;

pub use adam::Adam;
pub use network::{DiffusionNet, Mode, NetConfig, Tape};
pub use shape_input::ShapeInput;

use crate::dense::GemmScalar;

/// Scalars the network runs on (`f32` for speed, `f64` for gradient checks).
pub trait NnFloat: GemmScalar {
    /// `eˣ`.
    fn exp(self) -> Self;
    /// `tanh x`.
    fn tanh(self) -> Self;
    /// The larger of two values.
    fn max(self, other: Self) -> Self;
    /// `0` for a subnormal value (below the smallest normal magnitude), else the value.
    /// Arithmetic on subnormals is one to two orders of magnitude slower on x86 (and in
    /// wasm engines); the diffusion layer's `e^{−λt}` underflows into them once the learned
    /// times grow, which made a trained network's dense products 2× slower.
    fn flush_subnormal(self) -> Self;
}

// With `std` the platform's libm (glibc's is several times faster than the portable
// `libm` crate for `tanhf`); without it the `libm` crate.
impl NnFloat for f32 {
    #[inline]
    fn exp(self) -> f32 {
        #[cfg(feature = "std")]
        return f32::exp(self);
        #[cfg(not(feature = "std"))]
        return libm::expf(self);
    }
    #[inline(always)]
    fn tanh(self) -> f32 {
        fast_math::tanh_f32(self)
    }
    #[inline]
    fn max(self, other: f32) -> f32 {
        if self >= other {
            self
        } else {
            other
        }
    }
    #[inline(always)]
    fn flush_subnormal(self) -> f32 {
        if self.abs() < f32::MIN_POSITIVE {
            0.0
        } else {
            self
        }
    }
}

impl NnFloat for f64 {
    #[inline]
    fn exp(self) -> f64 {
        #[cfg(feature = "std")]
        return f64::exp(self);
        #[cfg(not(feature = "std"))]
        return libm::exp(self);
    }
    #[inline]
    fn tanh(self) -> f64 {
        #[cfg(feature = "std")]
        return f64::tanh(self);
        #[cfg(not(feature = "std"))]
        return libm::tanh(self);
    }
    #[inline]
    fn max(self, other: f64) -> f64 {
        if self >= other {
            self
        } else {
            other
        }
    }
    #[inline(always)]
    fn flush_subnormal(self) -> f64 {
        if self.abs() < f64::MIN_POSITIVE {
            0.0
        } else {
            self
        }
    }
}

#[cfg(test)]
mod flush_tests {
    use super::NnFloat;

    #[test]
    fn subnormals_flush_to_zero_and_nothing_else_changes() {
        let sub32 = f32::MIN_POSITIVE / 4.0;
        assert!(sub32 > 0.0 && !sub32.is_normal());
        assert_eq!(sub32.flush_subnormal(), 0.0);
        assert_eq!((-sub32).flush_subnormal(), 0.0);
        for x in [f32::MIN_POSITIVE, -1.5, 3e38, 0.0] {
            assert_eq!(x.flush_subnormal(), x);
        }
        assert!(f32::NAN.flush_subnormal().is_nan());
        assert_eq!(f32::INFINITY.flush_subnormal(), f32::INFINITY);
        let sub64 = f64::MIN_POSITIVE / 8.0;
        assert_eq!(sub64.flush_subnormal(), 0.0);
        assert_eq!(1e-300f64.flush_subnormal(), 1e-300);
        // What made a trained network slow: e^{−λt} underflowing in f32.
        assert!(!(-100.0f32).exp().is_normal());
        assert_eq!(((-100.0f32).exp() * 0.5).flush_subnormal(), 0.0);
    }
}
