//! Spatial gradient features (DiffusionNet's `SpatialGradientFeatures` with rotations).
//!
//! The gradients of the diffused features form one complex number per vertex and channel,
//! `v = g_x + i g_y` with `g_x = ∇_x x_d`, `g_y = ∇_y x_d`. A complex-linear map
//! `W = A_re + i A_im` mixes channels, and the feature is the real part of `conj(v)·(W v)`:
//! ```text
//! b_re = g_x A_reᵀ − g_y A_imᵀ,   b_im = g_y A_reᵀ + g_x A_imᵀ
//! g    = tanh(g_x ⊙ b_re + g_y ⊙ b_im)
//! ```
//! The complex product `b = v Wᵀ` takes three real products instead of four (Gauss's
//! trick, the "3M" complex GEMM):
//! ```text
//! P₁ = g_x A_reᵀ,  P₂ = g_y A_imᵀ,  P₃ = (g_x + g_y)(A_re + A_im)ᵀ
//! b_re = P₁ − P₂,  b_im = P₃ − P₁ − P₂
//! ```
//! Backward, with `d = ∂g ⊙ (1 − g²)`, `u = ∂b_re = d ⊙ g_x`, `w = ∂b_im = d ⊙ g_y`:
//! ```text
//! ∂g_x = d ⊙ b_re + u A_re + w A_im,   ∂g_y = d ⊙ b_im + w A_re − u A_im
//! ∂A_re += uᵀg_x + wᵀg_y,              ∂A_im += wᵀg_x − uᵀg_y
//!        = T₁ + T₂                            = T₃ − T₁ + T₂
//! T₁ = uᵀg_x,  T₂ = wᵀg_y,  T₃ = (u + w)ᵀ(g_x − g_y)        (3M again)
//! ∂x_d += ∇_xᵀ ∂g_x + ∇_yᵀ ∂g_y
//! ```
//! (`∂g_x` takes one product `[u w]·[A_re; A_im]` with the two weights stored back to back
//! as `W_cat`, `2C × C`.)

use crate::dense::{gemm, MatMut, MatRef};
use crate::error::{Error, Result};
use crate::multiversion::multiversion;
use crate::nn::spmm::{spmm, spmm_add2, spmm_pair};
use crate::nn::{NnFloat, ShapeInput};

/// Elements of the small scratch (`cc` argument) both passes need for width `c`.
pub fn small_req(c: usize) -> usize {
    3 * c * c
}

fn check_small<T>(cc: &[T], c: usize) -> Result<()> {
    if cc.len() < small_req(c) {
        return Err(Error::ShapeMismatch {
            what: "gradient-feature scratch (3 C²)",
            expected: small_req(c),
            got: cc.len(),
        });
    }
    Ok(())
}

/// `[g_x; g_y] = [∇_x; ∇_y] x_d` into `gxy` (`2n × c`) and `g_x + g_y` into `gs` (`n × c`).
fn gradients<T: NnFloat>(
    s: &ShapeInput<T>,
    xd: &[T],
    ldd: usize,
    c: usize,
    gxy: &mut [T],
    gs: &mut [T],
) -> Result<()> {
    let n = s.n;
    let (gx, gy) = gxy[..2 * n * c].split_at_mut(n * c);
    if s.grad_pattern_shared {
        return spmm_pair(&s.grad_x, &s.grad_y, xd, ldd, c, gx, gy, gs);
    }
    spmm(&s.grad_x, xd, ldd, c, gx, c, false)?;
    spmm(&s.grad_y, xd, ldd, c, gy, c, false)?;
    for ((o, &a), &b) in gs[..n * c].iter_mut().zip(&*gx).zip(&*gy) {
        *o = a + b;
    }
    Ok(())
}

/// Forward. `xd` (`n × c`, stride `ldd`) → `g` (stride `ldg`). Keeps `gxy = [g_x; g_y]`
/// (`2n × c`) and `y = [P₁; P₂; P₃; g_x + g_y]` (`4n × c`) for the backward pass; `cc`
/// is scratch of [`small_req`]`(c)` elements.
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
    cc: &mut [T],
    work: &mut [T],
) -> Result<()> {
    let n = s.n;
    let nc = n * c;
    check_small(cc, c)?;
    let (p12, rest) = y[..4 * nc].split_at_mut(2 * nc);
    let (p3, gs) = rest.split_at_mut(nc);
    gradients(s, xd, ldd, c, gxy, gs)?;
    let (are, aim) = wcat[..2 * c * c].split_at(c * c);
    let wsum = &mut cc[..c * c];
    for ((o, &a), &b) in wsum.iter_mut().zip(are).zip(aim) {
        *o = a + b;
    }
    let (p1, p2) = p12.split_at_mut(nc);
    let prod = |x: &[T], wt: &[T], out: &mut [T], work: &mut [T]| {
        gemm(
            T::ONE,
            MatRef::row_major(&x[..nc], n, c)?,
            MatRef::row_major(&wt[..c * c], c, c)?.t(),
            T::ZERO,
            MatMut::row_major(&mut out[..nc], n, c)?,
            work,
        )
    };
    prod(&gxy[..nc], are, p1, work)?;
    prod(&gxy[nc..2 * nc], aim, p2, work)?;
    prod(gs, wsum, p3, work)?;
    features(p1, p2, p3, gxy, g, ldg, n, c);
    Ok(())
}

/// Backward from `∂g` (stride `lddg`): accumulates `∂W_cat`, and accumulates (`accumulate`)
/// or writes `∂x_d` (stride `lddx`).
/// `dy` (`4n × c`), `dgxy` (`2n × c`) and `cc` ([`small_req`]`(c)`) are scratch.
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
    accumulate: bool,
    dy: &mut [T],
    dgxy: &mut [T],
    cc: &mut [T],
    work: &mut [T],
) -> Result<()> {
    let n = s.n;
    let nc = n * c;
    let w2 = 2 * c;
    check_small(cc, c)?;
    // dy = [[u w] (n × 2C); u + w; g_x − g_y].
    let (uw, rest) = dy[..4 * nc].split_at_mut(2 * nc);
    let (su, dgd) = rest.split_at_mut(nc);
    {
        let (dgx, dgy) = dgxy[..2 * nc].split_at_mut(nc);
        let (p1, p2, p3) = (&y[..nc], &y[nc..2 * nc], &y[2 * nc..3 * nc]);
        backward_elementwise(
            p1, p2, p3, gxy, g, ldg, dg, lddg, uw, su, dgd, dgx, dgy, n, c,
        );
    }
    let (are, aim) = wcat[..2 * c * c].split_at(c * c);
    let um = MatRef::new(&uw[..], n, c, w2, 1)?;
    let wm = MatRef::new(&uw[c..], n, c, w2, 1)?;
    {
        let (dgx, dgy) = dgxy[..2 * nc].split_at_mut(nc);
        // ∂g_x += [u w]·[A_re; A_im].
        gemm(
            T::ONE,
            MatRef::row_major(&uw[..], n, w2)?,
            MatRef::row_major(&wcat[..2 * c * c], w2, c)?,
            T::ONE,
            MatMut::row_major(dgx, n, c)?,
            work,
        )?;
        // ∂g_y += w A_re − u A_im.
        gemm(
            T::ONE,
            wm,
            MatRef::row_major(are, c, c)?,
            T::ONE,
            MatMut::row_major(&mut *dgy, n, c)?,
            work,
        )?;
        gemm(
            -T::ONE,
            um,
            MatRef::row_major(aim, c, c)?,
            T::ONE,
            MatMut::row_major(dgy, n, c)?,
            work,
        )?;
    }
    // T₁ = uᵀg_x, T₂ = wᵀg_y, T₃ = (u + w)ᵀ(g_x − g_y).
    let (t1, t23) = cc[..3 * c * c].split_at_mut(c * c);
    let (t2, t3) = t23.split_at_mut(c * c);
    let long = |a: MatRef<'_, T>, b: &[T], out: &mut [T], work: &mut [T]| {
        gemm(
            T::ONE,
            a.t(),
            MatRef::row_major(&b[..nc], n, c)?,
            T::ZERO,
            MatMut::row_major(&mut out[..c * c], c, c)?,
            work,
        )
    };
    long(um, &gxy[..nc], t1, work)?;
    long(wm, &gxy[nc..2 * nc], t2, work)?;
    long(MatRef::row_major(&su[..], n, c)?, dgd, t3, work)?;
    let (dare, daim) = dwcat[..2 * c * c].split_at_mut(c * c);
    for ((o, &a), &b) in dare.iter_mut().zip(&*t1).zip(&*t2) {
        *o += a + b;
    }
    for (((o, &a), &b), &d) in daim.iter_mut().zip(&*t1).zip(&*t2).zip(&*t3) {
        *o += d - a + b;
    }
    let (dgx, dgy) = dgxy[..2 * nc].split_at(nc);
    if s.grad_pattern_shared {
        return spmm_add2(&s.grad_x_t, &s.grad_y_t, dgx, dgy, c, dxd, lddx, accumulate);
    }
    spmm(&s.grad_x_t, dgx, c, c, dxd, lddx, accumulate)?;
    spmm(&s.grad_y_t, dgy, c, c, dxd, lddx, true)
}

multiversion! {
    /// `g = tanh(g_x ⊙ b_re + g_y ⊙ b_im)` with `b_re = P₁ − P₂`, `b_im = P₃ − P₁ − P₂`.
    fn features<T: NnFloat>(
        p1: &[T], p2: &[T], p3: &[T], gxy: &[T], g: &mut [T], ldg: usize, n: usize, c: usize,
    ) => features_impl
}

/// The body of [`features`].
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn features_impl<T: NnFloat>(
    p1: &[T],
    p2: &[T],
    p3: &[T],
    gxy: &[T],
    g: &mut [T],
    ldg: usize,
    n: usize,
    c: usize,
) {
    let nc = n * c;
    for i in 0..n {
        let r = i * c..i * c + c;
        let (a, b, d) = (&p1[r.clone()], &p2[r.clone()], &p3[r.clone()]);
        let (gxi, gyi) = (&gxy[r.clone()], &gxy[nc + i * c..nc + i * c + c]);
        let gi = &mut g[i * ldg..i * ldg + c];
        for ch in 0..c {
            let bre = a[ch] - b[ch];
            let bim = d[ch] - a[ch] - b[ch];
            gi[ch] = (gxi[ch] * bre + gyi[ch] * bim).tanh();
        }
    }
}

multiversion! {
    /// The element-wise part of the backward pass: `d = ∂g ⊙ (1 − g²)`, `∂g_x = d ⊙ b_re`,
    /// `∂g_y = d ⊙ b_im`, `[u w] = [d ⊙ g_x, d ⊙ g_y]`, `u + w` and `g_x − g_y`.
    fn backward_elementwise<T: NnFloat>(
        p1: &[T], p2: &[T], p3: &[T], gxy: &[T], g: &[T], ldg: usize, dg: &[T], lddg: usize,
        uw: &mut [T], su: &mut [T], dgd: &mut [T], dgx: &mut [T], dgy: &mut [T],
        n: usize, c: usize,
    ) => backward_elementwise_impl
}

/// The body of [`backward_elementwise`].
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn backward_elementwise_impl<T: NnFloat>(
    p1: &[T],
    p2: &[T],
    p3: &[T],
    gxy: &[T],
    g: &[T],
    ldg: usize,
    dg: &[T],
    lddg: usize,
    uw: &mut [T],
    su: &mut [T],
    dgd: &mut [T],
    dgx: &mut [T],
    dgy: &mut [T],
    n: usize,
    c: usize,
) {
    let nc = n * c;
    let w2 = 2 * c;
    for i in 0..n {
        let r = i * c..i * c + c;
        let gi = &g[i * ldg..i * ldg + c];
        let dgi = &dg[i * lddg..i * lddg + c];
        let (gxi, gyi) = (&gxy[r.clone()], &gxy[nc + i * c..nc + i * c + c]);
        let (a, b, d) = (&p1[r.clone()], &p2[r.clone()], &p3[r.clone()]);
        let (ui, wi) = uw[i * w2..i * w2 + w2].split_at_mut(c);
        let (sui, dgdi) = (&mut su[r.clone()], &mut dgd[r.clone()]);
        let (dxi, dyi) = (&mut dgx[r.clone()], &mut dgy[r]);
        for ch in 0..c {
            let dd = dgi[ch] * (T::ONE - gi[ch] * gi[ch]);
            let bre = a[ch] - b[ch];
            let bim = d[ch] - a[ch] - b[ch];
            let (x, z) = (gxi[ch], gyi[ch]);
            dxi[ch] = dd * bre;
            dyi[ch] = dd * bim;
            let (u, w) = (dd * x, dd * z);
            ui[ch] = u;
            wi[ch] = w;
            sui[ch] = u + w;
            dgdi[ch] = x - z;
        }
    }
}
