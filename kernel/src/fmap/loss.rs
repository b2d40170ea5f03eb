//! The orthogonality loss DUO-FM puts on both maps: `L = ‖X Xᴴ − I‖²_F` for a square
//! `k × k` map `X` (real `C` or complex `Q`). With `E = X Xᴴ − I` (Hermitian),
//! `dL = 4 Re tr((E X)ᴴ dX)`, so the gradient (`∂L/∂Re X + i ∂L/∂Im X`) is `4 E X`.

use alloc::vec;
use alloc::vec::Vec;

use crate::scalar::Scalar;

/// `‖X Xᴴ − I‖²_F` and its gradient (`k × k`, row-major).
pub fn orthogonality<T: Scalar<Real = f64>>(x: &[T], k: usize) -> (f64, Vec<T>) {
    let mut e = vec![T::ZERO; k * k];
    let mut loss = 0.0;
    for i in 0..k {
        for j in 0..k {
            let mut s = if i == j { -T::ONE } else { T::ZERO };
            for p in 0..k {
                s += x[i * k + p] * x[j * k + p].conj();
            }
            e[i * k + j] = s;
            loss += s.abs2();
        }
    }
    let mut g = vec![T::ZERO; k * k];
    for i in 0..k {
        for j in 0..k {
            let mut s = T::ZERO;
            for p in 0..k {
                s += e[i * k + p] * x[p * k + j];
            }
            g[i * k + j] = s.scale(4.0);
        }
    }
    (loss, g)
}
