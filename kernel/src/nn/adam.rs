//! Adam (Kingma & Ba, ICLR 2015) exactly as PyTorch's `torch.optim.Adam` applies it
//! (no weight decay, no AMSGrad):
//! ```text
//! m ← β₁ m + (1 − β₁) g        v ← β₂ v + (1 − β₂) g²
//! p ← p − (lr / (1 − β₁ᵗ)) · m / (√v / √(1 − β₂ᵗ) + ε)
//! ```
//! DUO-FM's settings are the defaults: `lr = 1e-3`, `β = (0.9, 0.99)`, `ε = 1e-8`.

use alloc::vec;
use alloc::vec::Vec;

use crate::error::{Error, Result};
use crate::nn::NnFloat;

/// Adam state for one flat parameter vector.
#[derive(Clone, Debug)]
pub struct Adam<T> {
    /// Learning rate.
    pub lr: f64,
    /// First-moment decay.
    pub beta1: f64,
    /// Second-moment decay.
    pub beta2: f64,
    /// Denominator guard.
    pub eps: f64,
    /// Steps taken.
    pub t: u64,
    /// First moments.
    pub m: Vec<T>,
    /// Second moments.
    pub v: Vec<T>,
}

impl<T: NnFloat> Adam<T> {
    /// Fresh state for `len` parameters with DUO-FM's settings.
    pub fn new(len: usize) -> Self {
        Adam {
            lr: 1e-3,
            beta1: 0.9,
            beta2: 0.99,
            eps: 1e-8,
            t: 0,
            m: vec![T::ZERO; len],
            v: vec![T::ZERO; len],
        }
    }

    /// One update of `params` in place from `grads`.
    pub fn step(&mut self, params: &mut [T], grads: &[T]) -> Result<()> {
        if params.len() != self.m.len() || grads.len() != self.m.len() {
            return Err(Error::ShapeMismatch {
                what: "Adam parameter count",
                expected: self.m.len(),
                got: params.len(),
            });
        }
        if !grads.iter().all(|g| g.is_finite()) {
            return Err(Error::NonFiniteResult { what: "gradient" });
        }
        self.t += 1;
        let t = self.t as i32;
        let bc1 = 1.0 - libm::pow(self.beta1, t as f64);
        let bc2 = 1.0 - libm::pow(self.beta2, t as f64);
        let step = T::from_f64(self.lr / bc1);
        let inv_sqrt_bc2 = T::from_f64(1.0 / libm::sqrt(bc2));
        let (b1, b2) = (T::from_f64(self.beta1), T::from_f64(self.beta2));
        let (one_b1, one_b2) = (T::from_f64(1.0 - self.beta1), T::from_f64(1.0 - self.beta2));
        let eps = T::from_f64(self.eps);
        for i in 0..params.len() {
            let g = grads[i];
            let m = b1 * self.m[i] + one_b1 * g;
            let v = b2 * self.v[i] + one_b2 * g * g;
            self.m[i] = m;
            self.v[i] = v;
            params[i] -= step * m / (v.sqrt() * inv_sqrt_bc2 + eps);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Three steps against values worked out by hand from the formulas above.
    #[test]
    fn matches_the_reference_update() {
        let mut p = [1.0f64, -2.0];
        let mut a = Adam::<f64>::new(2);
        let gs = [[0.5, -1.0], [0.1, 0.2], [-0.3, 0.0]];
        let (mut m, mut v) = ([0.0f64; 2], [0.0f64; 2]);
        let mut q = p;
        for (t, g) in gs.iter().enumerate() {
            a.step(&mut p, g).unwrap();
            let t = (t + 1) as f64;
            for i in 0..2 {
                m[i] = 0.9 * m[i] + 0.1 * g[i];
                v[i] = 0.99 * v[i] + 0.01 * g[i] * g[i];
                let mh = m[i] / (1.0 - 0.9f64.powf(t));
                let vh = v[i] / (1.0 - 0.99f64.powf(t));
                q[i] -= 1e-3 * mh / (vh.sqrt() + 1e-8 * 1.0);
            }
        }
        // PyTorch's ε is added to √v/√bc2 (not to √v̂ after the step-size division), which
        // is the same expression as above.
        for i in 0..2 {
            assert!((p[i] - q[i]).abs() < 1e-15, "{} {}", p[i], q[i]);
        }
        assert!(a.step(&mut p, &[f64::NAN, 0.0]).is_err());
    }
}
