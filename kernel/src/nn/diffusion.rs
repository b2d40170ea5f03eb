//! Learned spectral diffusion (DiffusionNet's `LearnedTimeDiffusion`, spectral mode).
//!
//! Per channel `c` with diffusion time `t_c` (clamped below at `1e-8`, as the reference
//! clamps the parameter in place before every forward):
//! ```text
//! x_s  = Φᵀ (M x)                       (k × C spectral coefficients)
//! x_d  = Φ (e^{−λ t} ⊙ x_s)              (n × C)
//! ```
//! Backward, from `∂x_d`: `∂S = Φᵀ ∂x_d`, `∂t_c = −Σ_k λ_k e^{−λ_k t_c} x_s[k,c] ∂S[k,c]`,
//! `∂x = M Φ (e^{−λ t} ⊙ ∂S)`. A caller that has `∂x_d` in the spectral basis starts from
//! `∂S` ([`backward_spectral`]).

use crate::dense::{gemm, MatMut, MatRef};
use crate::error::Result;
use crate::nn::{NnFloat, ShapeInput};

/// Lower clamp of the diffusion times.
pub const MIN_TIME: f64 = 1e-8;

#[inline]
fn clamp<T: NnFloat>(t: T) -> T {
    t.max(T::from_f64(MIN_TIME))
}

/// Forward. `x` is `n × c` with row stride `ldx`; `xs` (`k × c`) receives the spectral
/// coefficients (kept for the backward pass); `xd` (stride `ldd`) the diffused features.
/// `mx` (`n × c`) and `ks` (`k × c`) are scratch.
#[allow(clippy::too_many_arguments)]
pub fn forward<T: NnFloat>(
    s: &ShapeInput<T>,
    times: &[T],
    x: &[T],
    ldx: usize,
    c: usize,
    xs: &mut [T],
    xd: &mut [T],
    ldd: usize,
    mx: &mut [T],
    ks: &mut [T],
    work: &mut [T],
) -> Result<()> {
    let (n, k) = (s.n, s.k);
    for i in 0..n {
        let m = s.mass[i];
        for (o, &v) in mx[i * c..i * c + c]
            .iter_mut()
            .zip(&x[i * ldx..i * ldx + c])
        {
            *o = m * v;
        }
    }
    let phi = MatRef::row_major(&s.evecs, n, k)?;
    gemm(
        T::ONE,
        phi.t(),
        MatRef::row_major(&mx[..n * c], n, c)?,
        T::ZERO,
        MatMut::row_major(&mut xs[..k * c], k, c)?,
        work,
    )?;
    decayed(s, times, xs, c, ks);
    gemm(
        T::ONE,
        phi,
        MatRef::row_major(&ks[..k * c], k, c)?,
        T::ZERO,
        MatMut::new(xd, n, c, ldd)?,
        work,
    )
}

/// The diffused spectral coefficients `e^{−λt} ⊙ x_s` (`k × c`) into `out`, as the forward
/// pass multiplies them by `Φ` (so `x_d = Φ · out`).
pub fn decayed<T: NnFloat>(s: &ShapeInput<T>, times: &[T], xs: &[T], c: usize, out: &mut [T]) {
    for q in 0..s.k {
        let lam = s.evals[q];
        for ch in 0..c {
            // Terms below the smallest normal number are dropped (they are < 1e-38 and
            // would make the next product crawl; see `NnFloat::flush_subnormal`).
            out[q * c + ch] =
                ((-(lam * clamp(times[ch]))).exp() * xs[q * c + ch]).flush_subnormal();
        }
    }
}

/// Backward. Accumulates `∂t` into `dtimes` and `∂x` into `dx` (stride `lddx`).
/// `ks` (`k × c`) and `nc` (`n × c`) are scratch.
#[allow(clippy::too_many_arguments)]
pub fn backward<T: NnFloat>(
    s: &ShapeInput<T>,
    times: &[T],
    xs: &[T],
    c: usize,
    dxd: &[T],
    lddxd: usize,
    dtimes: &mut [T],
    dx: &mut [T],
    lddx: usize,
    ks: &mut [T],
    nc: &mut [T],
    work: &mut [T],
) -> Result<()> {
    let (n, k) = (s.n, s.k);
    gemm(
        T::ONE,
        MatRef::row_major(&s.evecs, n, k)?.t(),
        MatRef::new(dxd, n, c, lddxd, 1)?,
        T::ZERO,
        MatMut::row_major(&mut ks[..k * c], k, c)?,
        work,
    )?;
    backward_spectral(s, times, xs, c, ks, dtimes, dx, lddx, nc, work)
}

/// Backward from `∂S = Φᵀ ∂x_d` (`k × c`, in `ds`, overwritten), for callers that have
/// `∂x_d` only in the spectral basis (DiffusionNet's block takes the first MLP layer's and
/// the gradient features' shares there). Accumulates `∂t` into `dtimes` and `∂x` into `dx`
/// (stride `lddx`); `nc` (`n × c`) is scratch.
#[allow(clippy::too_many_arguments)]
pub fn backward_spectral<T: NnFloat>(
    s: &ShapeInput<T>,
    times: &[T],
    xs: &[T],
    c: usize,
    ds: &mut [T],
    dtimes: &mut [T],
    dx: &mut [T],
    lddx: usize,
    nc: &mut [T],
    work: &mut [T],
) -> Result<()> {
    let (n, k) = (s.n, s.k);
    let phi = MatRef::row_major(&s.evecs, n, k)?;
    for q in 0..k {
        let lam = s.evals[q];
        for ch in 0..c {
            let coef = (-(lam * clamp(times[ch]))).exp();
            let d = ds[q * c + ch];
            // The gradient is taken at the clamped time, as in the reference (which
            // clamps the parameter itself before the forward pass).
            dtimes[ch] -= lam * coef * xs[q * c + ch] * d;
            ds[q * c + ch] = (coef * d).flush_subnormal();
        }
    }
    gemm(
        T::ONE,
        phi,
        MatRef::row_major(&ds[..k * c], k, c)?,
        T::ZERO,
        MatMut::row_major(&mut nc[..n * c], n, c)?,
        work,
    )?;
    for i in 0..n {
        let m = s.mass[i];
        for (o, &v) in dx[i * lddx..i * lddx + c]
            .iter_mut()
            .zip(&nc[i * c..i * c + c])
        {
            *o += m * v;
        }
    }
    Ok(())
}
