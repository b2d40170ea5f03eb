//! Spatial gradient features (DiffusionNet's `SpatialGradientFeatures` with rotations).
//!
//! The gradients of the diffused features form one complex number per vertex and channel,
//! `v = g_x + i g_y = ∇_c x_d` with the complex gradient operator `∇_c = ∇_x + i ∇_y`
//! (`n × n`, sparse). A complex-linear map `W = A_re + i A_im` (`C × C`) mixes channels,
//! and the feature is the real part of `conj(v)·(W v)`:
//! ```text
//! b = v Wᵀ:  b_re = g_x A_reᵀ − g_y A_imᵀ,   b_im = g_y A_reᵀ + g_x A_imᵀ
//! g = tanh(g_x ⊙ b_re + g_y ⊙ b_im)
//! ```
//! The gradient acts on the vertices and `W` on the channels, so the two commute:
//! `b = ∇_c (x_d Wᵀ)`. The dense work is one real product `Z = x_d W_catᵀ = [Z_re Z_im]`
//! (`n × C` by `C × 2C`, with `W_cat = [A_re; A_im]` stored back to back) instead of a
//! complex `n × C` by `C × C` product, and the sparse `∇_c` applied to the complex `Z`:
//! ```text
//! b_re = ∇_x Z_re − ∇_y Z_im,   b_im = ∇_y Z_re + ∇_x Z_im
//! ```
//! Backward, with `d = ∂g ⊙ (1 − g²)`, `u = ∂b_re = d ⊙ g_x`, `w = ∂b_im = d ⊙ g_y`:
//! ```text
//! ∂Z = ∇_cᴴ (u + i w):  ∂Z_re = ∇_xᵀ u + ∇_yᵀ w,   ∂Z_im = ∇_xᵀ w − ∇_yᵀ u
//! ∂W_cat += ∂Zᵀ x_d
//! ∂x_d   += ∇_xᵀ (d ⊙ b_re) + ∇_yᵀ (d ⊙ b_im) + ∂Z W_cat
//! ```
//! Dense products over all vertices: two `n C²` forward (one `Z`) and four backward
//! (`∂W_cat`, `∂Z W_cat`), against three and seven for the complex product taken after the
//! gradient even with Gauss's three-multiplication trick. The price is the sparse `∇_c`
//! applied to `2C` channels forward and backward, a few per cent of the dense work.

use crate::dense::{gemm, MatMut, MatRef};
use crate::error::{Error, Result};
use crate::multiversion::multiversion;
use crate::nn::spmm::{spmm_add2, spmm_complex, spmm_pair};
use crate::nn::{NnFloat, ShapeInput};

fn check_len<T>(v: &[T], len: usize, what: &'static str) -> Result<()> {
    if v.len() < len {
        return Err(Error::ShapeMismatch {
            what,
            expected: len,
            got: v.len(),
        });
    }
    Ok(())
}

/// Forward. `xd` (`n × c`, stride `ldd`) → `g` (stride `ldg`). Keeps `gxy = [g_x; g_y]`
/// (`2n × c`) and `b = [b_re b_im]` (`n × 2c`, row `i` holding both halves) for the
/// backward pass; `z` (`n × 2c`) and `work` are scratch.
#[allow(clippy::too_many_arguments)]
pub fn forward<T: NnFloat>(
    s: &ShapeInput<T>,
    wcat: &[T],
    xd: &[T],
    ldd: usize,
    c: usize,
    gxy: &mut [T],
    b: &mut [T],
    g: &mut [T],
    ldg: usize,
    z: &mut [T],
    work: &mut [T],
) -> Result<()> {
    let n = s.n;
    let nc = n * c;
    check_len(
        wcat,
        2 * c * c,
        "gradient-feature weights [A_re; A_im] (2C × C)",
    )?;
    check_len(gxy, 2 * nc, "gradient-feature tape [g_x; g_y] (2n × C)")?;
    check_len(b, 2 * nc, "gradient-feature tape b (n × 2C)")?;
    check_len(z, 2 * nc, "gradient-feature scratch Z (n × 2C)")?;
    // Z = x_d W_catᵀ.
    gemm(
        T::ONE,
        MatRef::new(xd, n, c, ldd, 1)?,
        MatRef::row_major(&wcat[..2 * c * c], 2 * c, c)?.t(),
        T::ZERO,
        MatMut::row_major(&mut z[..2 * nc], n, 2 * c)?,
        work,
    )?;
    let (gx, gy) = gxy[..2 * nc].split_at_mut(nc);
    spmm_pair(&s.grad_x, &s.grad_y, xd, ldd, c, gx, gy)?;
    spmm_complex(
        &s.grad_x,
        &s.grad_y,
        false,
        &z[..2 * nc],
        c,
        &mut b[..2 * nc],
        2 * c,
    )?;
    features(gxy, b, g, ldg, n, c);
    Ok(())
}

/// The sparse part of the backward pass from `∂g` (stride `lddg`): writes row `i` of `out`
/// (stride `ldo ≥ 3c`) as `[r ∂Z_re ∂Z_im]`, with `r = ∇_xᵀ (d ⊙ b_re) + ∇_yᵀ (d ⊙ b_im)`
/// the part of `∂x_d` that does not go through `Z`. The rest is `∂W_cat += ∂Zᵀ x_d` and
/// `∂x_d += ∂Z W_cat` ([`backward`]), which a caller that knows `x_d = Φ K` can take in the
/// spectral basis instead (DiffusionNet's block does). `gxy`, `b` and `g` are the forward
/// pass's; `dy` (`4n × c`) is scratch.
#[allow(clippy::too_many_arguments)]
pub fn backward_sparse<T: NnFloat>(
    s: &ShapeInput<T>,
    gxy: &[T],
    b: &[T],
    g: &[T],
    ldg: usize,
    dg: &[T],
    lddg: usize,
    c: usize,
    out: &mut [T],
    ldo: usize,
    dy: &mut [T],
) -> Result<()> {
    let nc = s.n * c;
    check_len(gxy, 2 * nc, "gradient-feature tape [g_x; g_y] (2n × C)")?;
    check_len(b, 2 * nc, "gradient-feature tape b (n × 2C)")?;
    check_len(dy, 4 * nc, "gradient-feature scratch (4n × C)")?;
    if ldo < 3 * c || out.len() < c {
        return Err(Error::ShapeMismatch {
            what: "gradient-feature backward output (n × 3C)",
            expected: 3 * c,
            got: ldo,
        });
    }
    // dy = [[u w] (n × 2C); d ⊙ b_re; d ⊙ b_im].
    let (uw, rest) = dy[..4 * nc].split_at_mut(2 * nc);
    let (pre, pim) = rest.split_at_mut(nc);
    backward_elementwise(gxy, b, g, ldg, dg, lddg, uw, pre, pim, s.n, c);
    spmm_add2(&s.grad_x_t, &s.grad_y_t, pre, pim, c, out, ldo, false)?;
    spmm_complex(&s.grad_x_t, &s.grad_y_t, true, uw, c, &mut out[c..], ldo)
}

/// Backward from `∂g` (stride `lddg`): accumulates `∂W_cat`, and accumulates (`accumulate`)
/// or writes `∂x_d` (stride `lddx`). `xd`, `gxy`, `b` and `g` are the forward pass's;
/// `dy` (`4n × c`), `dz` (`n × 3c`) and `work` are scratch.
#[allow(clippy::too_many_arguments)]
pub fn backward<T: NnFloat>(
    s: &ShapeInput<T>,
    wcat: &[T],
    xd: &[T],
    ldd: usize,
    gxy: &[T],
    b: &[T],
    g: &[T],
    ldg: usize,
    dg: &[T],
    lddg: usize,
    c: usize,
    dwcat: &mut [T],
    dxd: &mut [T],
    lddx: usize,
    accumulate: bool,
    dy: &mut [T],
    dz: &mut [T],
    work: &mut [T],
) -> Result<()> {
    let n = s.n;
    let c3 = 3 * c;
    check_len(
        wcat,
        2 * c * c,
        "gradient-feature weights [A_re; A_im] (2C × C)",
    )?;
    check_len(
        dwcat,
        2 * c * c,
        "gradient-feature weight gradient (2C × C)",
    )?;
    check_len(dz, n * c3, "gradient-feature scratch [r ∂Z] (n × 3C)")?;
    let dz = &mut dz[..n * c3];
    backward_sparse(s, gxy, b, g, ldg, dg, lddg, c, dz, c3, dy)?;
    check_len(dxd, (n - 1) * lddx + c, "∂x_d (n × C)")?;
    for i in 0..n {
        let (o, r) = (&mut dxd[i * lddx..i * lddx + c], &dz[i * c3..i * c3 + c]);
        if accumulate {
            o.iter_mut().zip(r).for_each(|(o, &v)| *o += v);
        } else {
            o.copy_from_slice(r);
        }
    }
    let dzm = MatRef::new(&dz[c..], n, 2 * c, c3, 1)?;
    // ∂W_cat += ∂Zᵀ x_d.
    gemm(
        T::ONE,
        dzm.t(),
        MatRef::new(xd, n, c, ldd, 1)?,
        T::ONE,
        MatMut::row_major(&mut dwcat[..2 * c * c], 2 * c, c)?,
        work,
    )?;
    // ∂x_d += ∂Z W_cat.
    gemm(
        T::ONE,
        dzm,
        MatRef::row_major(&wcat[..2 * c * c], 2 * c, c)?,
        T::ONE,
        MatMut::new(dxd, n, c, lddx)?,
        work,
    )
}

multiversion! {
    /// `g = tanh(g_x ⊙ b_re + g_y ⊙ b_im)`.
    fn features<T: NnFloat>(
        gxy: &[T], b: &[T], g: &mut [T], ldg: usize, n: usize, c: usize,
    ) => features_impl
}

/// The body of [`features`].
#[inline(always)]
fn features_impl<T: NnFloat>(gxy: &[T], b: &[T], g: &mut [T], ldg: usize, n: usize, c: usize) {
    let nc = n * c;
    for i in 0..n {
        let (gxi, gyi) = (&gxy[i * c..i * c + c], &gxy[nc + i * c..nc + i * c + c]);
        let (bre, bim) = b[2 * i * c..2 * i * c + 2 * c].split_at(c);
        let gi = &mut g[i * ldg..i * ldg + c];
        for ch in 0..c {
            gi[ch] = (gxi[ch] * bre[ch] + gyi[ch] * bim[ch]).tanh();
        }
    }
}

multiversion! {
    /// The element-wise part of the backward pass: `d = ∂g ⊙ (1 − g²)`,
    /// `[u w] = [d ⊙ g_x, d ⊙ g_y]` (rows of `2c`), `d ⊙ b_re` and `d ⊙ b_im`.
    fn backward_elementwise<T: NnFloat>(
        gxy: &[T], b: &[T], g: &[T], ldg: usize, dg: &[T], lddg: usize,
        uw: &mut [T], pre: &mut [T], pim: &mut [T], n: usize, c: usize,
    ) => backward_elementwise_impl
}

/// The body of [`backward_elementwise`].
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn backward_elementwise_impl<T: NnFloat>(
    gxy: &[T],
    b: &[T],
    g: &[T],
    ldg: usize,
    dg: &[T],
    lddg: usize,
    uw: &mut [T],
    pre: &mut [T],
    pim: &mut [T],
    n: usize,
    c: usize,
) {
    let nc = n * c;
    for i in 0..n {
        let r = i * c..i * c + c;
        let gi = &g[i * ldg..i * ldg + c];
        let dgi = &dg[i * lddg..i * lddg + c];
        let (gxi, gyi) = (&gxy[r.clone()], &gxy[nc + i * c..nc + i * c + c]);
        let (bre, bim) = b[2 * i * c..2 * i * c + 2 * c].split_at(c);
        let (ui, wi) = uw[2 * i * c..2 * i * c + 2 * c].split_at_mut(c);
        let (pri, pii) = (&mut pre[r.clone()], &mut pim[r]);
        for ch in 0..c {
            let dd = dgi[ch] * (T::ONE - gi[ch] * gi[ch]);
            ui[ch] = dd * gxi[ch];
            wi[ch] = dd * gyi[ch];
            pri[ch] = dd * bre[ch];
            pii[ch] = dd * bim[ch];
        }
    }
}
