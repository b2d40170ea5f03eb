//! One DiffusionNet block, forward and backward:
//! ```text
//! x_d  = diffusion(x)                     (learned spectral diffusion)
//! g    = gradient_features(x_d)           (tanh of complex-linear gradient products)
//! h    = [x, x_d, g]                       (n × 3C, never materialised: the first MLP
//!                                           layer reads its three parts)
//! y    = Lin(3C→H₁) ReLU Drop Lin(H₁→H₂) ReLU Drop … Lin(→C)
//! out  = y + x                             (residual)
//! ```
//! Dropout (probability `p`, scaling kept units by `1/(1−p)` as PyTorch does) sits before
//! every MLP linear layer but the first, and only in training mode.
//!
//! The backward pass never forms `∂x_d` on the vertices: `x_d = Φ K` with
//! `K = e^{−λt} ⊙ x_s`, and the diffusion's backward only needs `∂S = Φᵀ ∂x_d`, so the
//! shares that reach `x_d` through a weight are taken in the spectral basis:
//! - the first MLP layer's (`T = Φᵀ ∂z`, `∂W_d = Tᵀ K`, `∂S ∋ T W_d`);
//! - the gradient features' (`[R P] = Φᵀ [r ∂Z]` with `r` their sparse share and `∂Z` the
//!   gradient of `Z = x_d W_catᵀ`, see [`gradient_features`]: `∂S ∋ R + P W_cat`,
//!   `∂W_cat = Pᵀ K`).
//!
//! Three products over all vertices fewer per block than the plain backward.

use alloc::vec;
use alloc::vec::Vec;

use crate::dense::{gemm, MatMut, MatRef};
use crate::error::Result;
use crate::multiversion::multiversion;
use crate::nn::rng::Rng;
use crate::nn::{diffusion, gradient_features, linear, NnFloat, ShapeInput};

/// Where one block's parameters live in the flat parameter vector.
#[derive(Clone, Debug)]
pub struct BlockLayout {
    /// Offset of `diffusion.diffusion_time` (`C`).
    pub time: usize,
    /// Offset of `gradient_features.A_re.weight` (`C × C`), followed directly by
    /// `A_im.weight`.
    pub a: usize,
    /// MLP layers: (weight offset, out, in); the bias (`out`) follows the weight.
    pub mlp: Vec<(usize, usize, usize)>,
}

/// Activations one block keeps for its backward pass (sized for `n` vertices).
#[derive(Clone, Debug, Default)]
pub struct BlockTape<T> {
    /// Block input `x`, `n × C`.
    pub x: Vec<T>,
    /// Diffused features `x_d`, `n × C`.
    pub xd: Vec<T>,
    /// Gradient features `g`, `n × C`.
    pub g: Vec<T>,
    /// Spectral coefficients `Φᵀ M x`, `k × C`.
    pub xs: Vec<T>,
    /// `[∇_x x_d; ∇_y x_d]`, `2n × C`.
    pub gxy: Vec<T>,
    /// The gradient features' complex product `b = [b_re b_im]`, `n × 2C` (see
    /// [`gradient_features`]).
    pub b: Vec<T>,
    /// Outputs of the hidden MLP layers after bias, ReLU and dropout: the inputs of the
    /// following layers. The backward pass needs nothing else: an entry is non-zero
    /// exactly where the ReLU passed and dropout kept the unit (kept units are scaled by
    /// `1/(1−p) ≥ 1`, so a positive activation stays positive).
    pub dropped: Vec<Vec<T>>,
}

/// Scratch shared by all blocks (sized for `n` vertices).
#[derive(Clone, Debug, Default)]
pub struct Scratch<T> {
    /// `n × C`.
    pub nc: Vec<T>,
    /// `k × C`.
    pub ks: Vec<T>,
    /// `k × max(H, C)` (the first MLP layer's gradient in the spectral basis).
    pub ko: Vec<T>,
    /// `k × C`: the diffused coefficients `K = e^{−λt} ⊙ x_s` (`x_d = Φ K`).
    pub kd: Vec<T>,
    /// `k × 3C`: `Φᵀ [r ∂Z]` (see `dxz`).
    pub kz: Vec<T>,
    /// `∂g`, `n × C`.
    pub dg: Vec<T>,
    /// `4n × C` (the gradient features' `Z` forward, their element-wise products
    /// backward).
    pub dy: Vec<T>,
    /// `n × 3C`: rows `[r ∂Z_re ∂Z_im]`, the gradient features' sparse share `r` of
    /// `∂x_d` and their `∂Z`.
    pub dxz: Vec<T>,
    /// Two `n × max(H)` gradient buffers.
    pub dh: [Vec<T>; 2],
    /// GEMM packing buffer.
    pub work: Vec<T>,
}

fn grow<T: NnFloat>(v: &mut Vec<T>, len: usize) {
    if v.len() < len {
        v.resize(len, T::ZERO);
    }
}

impl<T: NnFloat> BlockTape<T> {
    /// Makes room for `n` vertices and `k` eigenpairs (grows only).
    pub fn prepare(&mut self, n: usize, k: usize, c: usize, hidden: &[usize]) {
        grow(&mut self.x, n * c);
        grow(&mut self.xd, n * c);
        grow(&mut self.g, n * c);
        grow(&mut self.xs, k * c);
        grow(&mut self.gxy, 2 * n * c);
        grow(&mut self.b, 2 * n * c);
        if self.dropped.len() != hidden.len() {
            self.dropped = vec![Vec::new(); hidden.len()];
        }
        for (l, &h) in hidden.iter().enumerate() {
            grow(&mut self.dropped[l], n * h);
        }
    }
}

impl<T: NnFloat> Scratch<T> {
    /// Makes room for `n` vertices (grows only), with GEMM workspace for `threads` threads
    /// (more than one only matters with the `parallel` feature). The buffers only the
    /// backward pass reads are made only with `backward` (an inference-mode forward never
    /// touches them).
    pub fn prepare(
        &mut self,
        n: usize,
        k: usize,
        c: usize,
        hmax: usize,
        threads: usize,
        backward: bool,
    ) {
        grow(&mut self.nc, n * c);
        grow(&mut self.ks, k * c);
        grow(&mut self.dy, 4 * n * c);
        if backward {
            grow(&mut self.ko, k * hmax.max(c));
            grow(&mut self.kd, k * c);
            grow(&mut self.kz, 3 * k * c);
            grow(&mut self.dg, n * c);
            grow(&mut self.dxz, 3 * n * c);
            for d in &mut self.dh {
                grow(d, n * hmax.max(c));
            }
        }
        let w = crate::dense::gemm_req() * threads.max(1);
        if self.work.len() != w {
            self.work.resize(w, T::ZERO);
        }
    }

    /// Elements held (all buffers).
    pub fn elements(&self) -> usize {
        [
            &self.nc,
            &self.ks,
            &self.ko,
            &self.kd,
            &self.kz,
            &self.dg,
            &self.dy,
            &self.dxz,
            &self.dh[0],
            &self.dh[1],
            &self.work,
        ]
        .iter()
        .map(|v| v.len())
        .sum()
    }
}

impl<T: NnFloat> BlockTape<T> {
    /// Elements held (all buffers).
    pub fn elements(&self) -> usize {
        [&self.x, &self.xd, &self.g, &self.xs, &self.gxy, &self.b]
            .iter()
            .map(|v| v.len())
            .sum::<usize>()
            + self.dropped.iter().map(|v| v.len()).sum::<usize>()
    }
}

/// Forward of one block. The block input is `tape.x` (already written); the output goes
/// to `out` (`n × C`). `dropout` is `Some((p, rng))` in training mode.
#[allow(clippy::too_many_arguments)]
pub fn forward<T: NnFloat>(
    s: &ShapeInput<T>,
    params: &[T],
    lay: &BlockLayout,
    c: usize,
    tape: &mut BlockTape<T>,
    scratch: &mut Scratch<T>,
    mut dropout: Option<(f64, &mut Rng)>,
    out: &mut [T],
) -> Result<()> {
    let n = s.n;
    let times = &params[lay.time..lay.time + c];
    diffusion::forward(
        s,
        times,
        &tape.x,
        c,
        c,
        &mut tape.xs,
        &mut tape.xd,
        c,
        &mut scratch.nc,
        &mut scratch.ks,
        &mut scratch.work,
    )?;
    let wcat = &params[lay.a..lay.a + 2 * c * c];
    gradient_features::forward(
        s,
        wcat,
        &tape.xd,
        c,
        c,
        &mut tape.gxy,
        &mut tape.b,
        &mut tape.g,
        c,
        &mut scratch.dy,
        &mut scratch.work,
    )?;
    let nl = lay.mlp.len();
    for (l, &(wo, o, i)) in lay.mlp.iter().enumerate() {
        let w = &params[wo..wo + o * i];
        let b = &params[wo + o * i..wo + o * i + o];
        let (prev, here) = tape.dropped.split_at_mut(l);
        let cat = [(&tape.x[..], c), (&tape.xd[..], c), (&tape.g[..], c)];
        let single = if l > 0 {
            [(&prev[l - 1][..], i)]
        } else {
            [(&tape.x[..], 0)]
        };
        let parts: &[linear::Part<'_, T>] = if l == 0 { &cat } else { &single };
        if l + 1 < nl {
            // Bias, ReLU and dropout in one pass over the product, in place.
            let d = &mut here[0][..n * o];
            linear::forward(parts, n, w, None, o, i, d, &mut scratch.work)?;
            match dropout.as_mut() {
                Some((p, rng)) => {
                    let keep = T::from_f64(1.0 / (1.0 - *p));
                    bias_relu_dropout(d, b, o, keep, Rng::keep_threshold(*p), rng);
                    rng.skip((n * o) as u64);
                }
                None => bias_relu(d, b, o),
            }
        } else {
            // Bias and residual in one pass.
            linear::forward(parts, n, w, None, o, i, out, &mut scratch.work)?;
            for (orow, xrow) in out[..n * c]
                .chunks_exact_mut(c)
                .zip(tape.x[..n * c].chunks_exact(c))
            {
                for ((v, &bv), &xv) in orow.iter_mut().zip(b).zip(xrow) {
                    *v += bv + xv;
                }
            }
        }
    }
    Ok(())
}

/// Backward of one block from `dout` (`n × C`): accumulates parameter gradients into
/// `grads` (same layout as `params`) and writes `∂x_in` into `dx` (`n × C`).
#[allow(clippy::too_many_arguments)]
pub fn backward<T: NnFloat>(
    s: &ShapeInput<T>,
    params: &[T],
    lay: &BlockLayout,
    c: usize,
    tape: &BlockTape<T>,
    dropout: Option<f64>,
    scratch: &mut Scratch<T>,
    dout: &[T],
    grads: &mut [T],
    dx: &mut [T],
) -> Result<()> {
    let n = s.n;
    let nl = lay.mlp.len();
    let times = &params[lay.time..lay.time + c];
    // Scale of the units dropout kept (1 in evaluation mode).
    let keep = T::from_f64(dropout.map_or(1.0, |p| 1.0 / (1.0 - p)));
    // MLP, last layer first. `∂(layer output)` is `dout` for the last layer, then
    // alternates between the two scratch buffers.
    let [dh0, dh1] = &mut scratch.dh;
    let (mut cur, mut nxt) = (dh0, dh1);
    for l in (0..nl).rev() {
        let (wo, o, i) = lay.mlp[l];
        let w = &params[wo..wo + o * i];
        let (dw, db) = grads[wo..wo + o * i + o].split_at_mut(o * i);
        let dy: &[T] = if l + 1 == nl {
            &dout[..n * o]
        } else {
            &cur[..n * o]
        };
        if l > 0 {
            let parts = [(&tape.dropped[l - 1][..], i)];
            linear::backward(
                &parts,
                None,
                n,
                w,
                o,
                i,
                dy,
                dw,
                db,
                &mut [Some(&mut nxt[..])],
                false,
                &mut scratch.work,
            )?;
            // Through dropout and ReLU of hidden layer l−1: the unit passed both exactly
            // where its output is non-zero.
            let a = &tape.dropped[l - 1][..n * i];
            for (dv, &av) in nxt[..n * i].iter_mut().zip(a) {
                *dv = if av > T::ZERO { *dv * keep } else { T::ZERO };
            }
            core::mem::swap(&mut cur, &mut nxt);
        } else {
            // The diffused features' share of this layer is taken in the spectral basis:
            // with `x_d = Φ K` (`K = e^{−λt} ⊙ x_s`, k × C) and `T = Φᵀ ∂z` (k × o),
            // `∂W_d = ∂zᵀ x_d = Tᵀ K` and its part of `∂S = Φᵀ ∂x_d` is `T W_d`; so
            // neither `∂z W_d` (n × C) nor `∂zᵀ x_d` is formed (one n-row product
            // fewer than the plain backward, the same result up to rounding).
            let parts = [(&tape.x[..], c), (&tape.xd[..], c), (&tape.g[..], c)];
            linear::backward(
                &parts,
                Some(1),
                n,
                w,
                o,
                i,
                dy,
                dw,
                db,
                &mut [Some(&mut dx[..n * c]), None, Some(&mut scratch.dg[..])],
                false,
                &mut scratch.work,
            )?;
            let k = s.k;
            let phi = MatRef::row_major(&s.evecs, n, k)?;
            let t = &mut scratch.ko[..k * o];
            gemm(
                T::ONE,
                phi.t(),
                MatRef::row_major(&dy[..n * o], n, o)?,
                T::ZERO,
                MatMut::row_major(t, k, o)?,
                &mut scratch.work,
            )?;
            let kd = &mut scratch.kd[..k * c];
            diffusion::decayed(s, times, &tape.xs, c, kd);
            gemm(
                T::ONE,
                MatRef::row_major(t, k, o)?.t(),
                MatRef::row_major(kd, k, c)?,
                T::ONE,
                MatMut::new(&mut dw[c..], o, c, i)?,
                &mut scratch.work,
            )?;
            gemm(
                T::ONE,
                MatRef::row_major(t, k, o)?,
                MatRef::new(&w[c..], o, c, i, 1)?,
                T::ZERO,
                MatMut::row_major(&mut scratch.ks[..k * c], k, c)?,
                &mut scratch.work,
            )?;
        }
    }
    // Residual.
    for (d, &g) in dx[..n * c].iter_mut().zip(&dout[..n * c]) {
        *d += g;
    }
    // Gradient features: their sparse share `r` of ∂x_d and ∂Z, side by side.
    let c3 = 3 * c;
    gradient_features::backward_sparse(
        s,
        &tape.gxy,
        &tape.b,
        &tape.g,
        c,
        &scratch.dg,
        c,
        c,
        &mut scratch.dxz[..n * c3],
        c3,
        &mut scratch.dy,
    )?;
    // With x_d = Φ K, the rest of the gradient features' backward is taken in the spectral
    // basis: [R P] = Φᵀ [r ∂Z] (k × 3C), then ∂S += R + P W_cat and ∂W_cat += Pᵀ K — in
    // place of ∂Zᵀ x_d and ∂Z W_cat over all vertices (two n-row products fewer).
    let k = s.k;
    let kz = &mut scratch.kz[..k * c3];
    gemm(
        T::ONE,
        MatRef::row_major(&s.evecs, n, k)?.t(),
        MatRef::row_major(&scratch.dxz[..n * c3], n, c3)?,
        T::ZERO,
        MatMut::row_major(kz, k, c3)?,
        &mut scratch.work,
    )?;
    let ds = &mut scratch.ks[..k * c];
    for (drow, zrow) in ds.chunks_exact_mut(c).zip(kz.chunks_exact(c3)) {
        for (d, &z) in drow.iter_mut().zip(&zrow[..c]) {
            *d += z;
        }
    }
    let pm = MatRef::new(&kz[c..], k, 2 * c, c3, 1)?;
    let wcat = &params[lay.a..lay.a + 2 * c * c];
    gemm(
        T::ONE,
        pm,
        MatRef::row_major(wcat, 2 * c, c)?,
        T::ONE,
        MatMut::row_major(&mut *ds, k, c)?,
        &mut scratch.work,
    )?;
    gemm(
        T::ONE,
        pm.t(),
        MatRef::row_major(&scratch.kd[..k * c], k, c)?,
        T::ONE,
        MatMut::row_major(&mut grads[lay.a..lay.a + 2 * c * c], 2 * c, c)?,
        &mut scratch.work,
    )?;
    diffusion::backward_spectral(
        s,
        times,
        &tape.xs,
        c,
        ds,
        &mut grads[lay.time..lay.time + c],
        dx,
        c,
        &mut scratch.nc,
        &mut scratch.work,
    )
}

multiversion! {
    /// `v ← max(v + b, 0)` on every row of `d` (width `o`).
    fn bias_relu<T: NnFloat>(d: &mut [T], b: &[T], o: usize) => bias_relu_impl
}

/// The body of [`bias_relu`].
#[inline(always)]
fn bias_relu_impl<T: NnFloat>(d: &mut [T], b: &[T], o: usize) {
    for row in d.chunks_exact_mut(o) {
        for (v, &bv) in row.iter_mut().zip(b) {
            *v = (*v + bv).max(T::ZERO);
        }
    }
}

multiversion! {
    /// `v ← keep · max(v + b, 0)` or `0` (dropped), the `i`-th element of `d` drawing the
    /// `i`-th value of `rng`'s stream (which is not advanced here).
    fn bias_relu_dropout<T: NnFloat>(
        d: &mut [T], b: &[T], o: usize, keep: T, thr: u64, rng: &Rng,
    ) => bias_relu_dropout_impl
}

/// The body of [`bias_relu_dropout`].
#[inline(always)]
fn bias_relu_dropout_impl<T: NnFloat>(
    d: &mut [T],
    b: &[T],
    o: usize,
    keep: T,
    thr: u64,
    rng: &Rng,
) {
    for (r, row) in d.chunks_exact_mut(o).enumerate() {
        let base = (r * o) as u64;
        for (j, (v, &bv)) in row.iter_mut().zip(b).enumerate() {
            let a = (*v + bv).max(T::ZERO);
            *v = if rng.keep_at(thr, base + j as u64) {
                a * keep
            } else {
                T::ZERO
            };
        }
    }
}
