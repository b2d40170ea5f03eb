//! Spatial gradient features (DiffusionNet's `SpatialGradientFeatures` with rotations).
//!
//! The gradients of the diffused features form one complex number per vertex and channel,
//! `v = g_x + i g_y` with `g_x = ∇_x x_d`, `g_y = ∇_y x_d`. A complex-linear map
//! `W = A_re + i A_im` mixes channels, and the feature is the real part of `conj(v)·(W v)`:
//! ```text
//! b_re = g_x A_reᵀ − g_y A_imᵀ,   b_im = g_y A_reᵀ + g_x A_imᵀ
//! g    = tanh(g_x ⊙ b_re + g_y ⊙ b_im)
//! ```
//! Fused form: with `X = [g_x; g_y]` (`2n × C`) and `W_cat = [A_re; A_im]` (`2C × C`, the two
//! weights stored back to back), one product `Y = X W_catᵀ` (`2n × 2C`) holds all four
//! blocks: `b_re = Y₀₀ − Y₁₁`, `b_im = Y₁₀ + Y₀₁`. The backward pass mirrors it:
//! `∂Y₀₀ = ∂b_re`, `∂Y₁₁ = −∂b_re`, `∂Y₁₀ = ∂Y₀₁ = ∂b_im`, then `∂X += ∂Y W_cat`,
//! `∂W_cat += ∂Yᵀ X`, and `∂x_d += ∇_xᵀ ∂g_x + ∇_yᵀ ∂g_y`.

use crate::dense::{gemm, MatMut, MatRef};
use crate::error::Result;
use crate::nn::spmm::spmm;
use crate::nn::{NnFloat, ShapeInput};

/// Forward. `xd` (`n × c`, stride `ldd`) → `g` (stride `ldg`). Keeps `gxy` (`2n × c`) and
/// `y` (`2n × 2c`) for the backward pass.
#[allow(clippy::too_many_arguments)]
pub fn forward<T: NnFloat>(
    s: &ShapeInput<T>,
    wcat: &[T],
    xd: &[T],
    ldd: usize,
    c: usize,
    gxy: &mut [T],
    y: &mut [T],
    g: &mut [T],
    ldg: usize,
    work: &mut [T],
) -> Result<()> {
    let n = s.n;
    let (gx, gy) = gxy[..2 * n * c].split_at_mut(n * c);
    spmm(&s.grad_x, xd, ldd, c, gx, c, false)?;
    spmm(&s.grad_y, xd, ldd, c, gy, c, false)?;
    gemm(
        T::ONE,
        MatRef::row_major(&gxy[..2 * n * c], 2 * n, c)?,
        MatRef::row_major(&wcat[..2 * c * c], 2 * c, c)?.t(),
        T::ZERO,
        MatMut::row_major(&mut y[..4 * n * c], 2 * n, 2 * c)?,
        work,
    )?;
    let w2 = 2 * c;
    for i in 0..n {
        let (y0, y1) = (&y[i * w2..i * w2 + w2], &y[(n + i) * w2..(n + i) * w2 + w2]);
        let (gxi, gyi) = (&gxy[i * c..i * c + c], &gxy[(n + i) * c..(n + i) * c + c]);
        for ch in 0..c {
            let bre = y0[ch] - y1[c + ch];
            let bim = y1[ch] + y0[c + ch];
            g[i * ldg + ch] = gxi[ch] * bre + gyi[ch] * bim;
        }
        for v in &mut g[i * ldg..i * ldg + c] {
            *v = v.tanh();
        }
    }
    Ok(())
}

/// Backward from `∂g` (stride `lddg`): accumulates `∂W_cat` and `∂x_d` (stride `lddx`).
/// `dy` (`2n × 2c`) and `dgxy` (`2n × c`) are scratch.
#[allow(clippy::too_many_arguments)]
pub fn backward<T: NnFloat>(
    s: &ShapeInput<T>,
    wcat: &[T],
    gxy: &[T],
    y: &[T],
    g: &[T],
    ldg: usize,
    dg: &[T],
    lddg: usize,
    c: usize,
    dwcat: &mut [T],
    dxd: &mut [T],
    lddx: usize,
    dy: &mut [T],
    dgxy: &mut [T],
    work: &mut [T],
) -> Result<()> {
    let n = s.n;
    let w2 = 2 * c;
    for i in 0..n {
        for ch in 0..c {
            let gi = g[i * ldg + ch];
            let dd = dg[i * lddg + ch] * (T::ONE - gi * gi);
            let y00 = y[i * w2 + ch];
            let y01 = y[i * w2 + c + ch];
            let y10 = y[(n + i) * w2 + ch];
            let y11 = y[(n + i) * w2 + c + ch];
            let bre = y00 - y11;
            let bim = y10 + y01;
            let gx = gxy[i * c + ch];
            let gy = gxy[(n + i) * c + ch];
            dgxy[i * c + ch] = dd * bre;
            dgxy[(n + i) * c + ch] = dd * bim;
            let dbre = dd * gx;
            let dbim = dd * gy;
            dy[i * w2 + ch] = dbre;
            dy[(n + i) * w2 + c + ch] = -dbre;
            dy[(n + i) * w2 + ch] = dbim;
            dy[i * w2 + c + ch] = dbim;
        }
    }
    let dym = MatRef::row_major(&dy[..4 * n * c], 2 * n, 2 * c)?;
    gemm(
        T::ONE,
        dym,
        MatRef::row_major(&wcat[..2 * c * c], 2 * c, c)?,
        T::ONE,
        MatMut::row_major(&mut dgxy[..2 * n * c], 2 * n, c)?,
        work,
    )?;
    gemm(
        T::ONE,
        dym.t(),
        MatRef::row_major(&gxy[..2 * n * c], 2 * n, c)?,
        T::ONE,
        MatMut::row_major(&mut dwcat[..2 * c * c], 2 * c, c)?,
        work,
    )?;
    let (dgx, dgy) = dgxy[..2 * n * c].split_at(n * c);
    spmm(&s.grad_x_t, dgx, c, c, dxd, lddx, true)?;
    spmm(&s.grad_y_t, dgy, c, c, dxd, lddx, true)?;
    Ok(())
}
