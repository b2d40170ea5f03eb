//! Fully connected layer `Y = X Wᵀ + b` (PyTorch `nn.Linear`; `W` is `out × in`,
//! row-major) and its backward pass:
//! `∂X = ∂Y W`, `∂W += ∂Yᵀ X`, `∂b += Σ_rows ∂Y`.
//!
//! The input may be given in parts, `X = [X₁, X₂, …]` (a column concatenation): the
//! product is then `Σ_p X_p W_pᵀ` over the matching column blocks `W_p` of `W`, so a
//! DiffusionNet block's `[x, x_d, g]` is never copied into one buffer.

use crate::dense::{gemm, MatMut, MatRef};
use crate::error::{Error, Result};
use crate::nn::NnFloat;

/// One column block of a layer's input: `n × cols` row-major.
pub type Part<'a, T> = (&'a [T], usize);

fn check_parts<T>(parts: &[Part<'_, T>], inp: usize) -> Result<()> {
    let total: usize = parts.iter().map(|p| p.1).sum();
    if total != inp {
        return Err(Error::ShapeMismatch {
            what: "linear layer input width",
            expected: inp,
            got: total,
        });
    }
    Ok(())
}

/// Forward: `y[n × out] = [parts] · wᵀ + b`.
#[allow(clippy::too_many_arguments)]
pub fn forward<T: NnFloat>(
    parts: &[Part<'_, T>],
    n: usize,
    w: &[T],
    b: Option<&[T]>,
    out: usize,
    inp: usize,
    y: &mut [T],
    work: &mut [T],
) -> Result<()> {
    check_parts(parts, inp)?;
    let mut beta = T::ZERO;
    if let Some(b) = b {
        for i in 0..n {
            y[i * out..i * out + out].copy_from_slice(&b[..out]);
        }
        beta = T::ONE;
    }
    let mut col = 0;
    for &(x, cols) in parts {
        let xm = MatRef::row_major(&x[..n * cols], n, cols)?;
        let wm = MatRef::new(&w[col..], out, cols, inp, 1)?.t();
        gemm(
            T::ONE,
            xm,
            wm,
            beta,
            MatMut::row_major(&mut y[..n * out], n, out)?,
            work,
        )?;
        beta = T::ONE;
        col += cols;
    }
    Ok(())
}

/// Backward: accumulates `dw += dyᵀ x` and `db += Σ dy`, and, for each part `p` with a
/// `dx[p]`, writes (`accumulate = false`) or adds `dx_p = dy · W_p`.
///
/// With `skip = Some(p)` the `∂W` block of part `p` is left to the caller, which computes it
/// from a cheaper, factored form of the part (DiffusionNet's block does so for the diffused
/// features, in the spectral basis); that part's data is then not read (it may be empty).
#[allow(clippy::too_many_arguments)]
pub fn backward<T: NnFloat>(
    parts: &[Part<'_, T>],
    skip: Option<usize>,
    n: usize,
    w: &[T],
    out: usize,
    inp: usize,
    dy: &[T],
    dw: &mut [T],
    db: &mut [T],
    dx: &mut [Option<&mut [T]>],
    accumulate: bool,
    work: &mut [T],
) -> Result<()> {
    check_parts(parts, inp)?;
    let dym = MatRef::row_major(&dy[..n * out], n, out)?;
    let mut col = 0;
    for (p, &(x, cols)) in parts.iter().enumerate() {
        if skip != Some(p) {
            let xm = MatRef::row_major(&x[..n * cols], n, cols)?;
            gemm(
                T::ONE,
                dym.t(),
                xm,
                T::ONE,
                MatMut::new(&mut dw[col..], out, cols, inp)?,
                work,
            )?;
        }
        if let Some(Some(d)) = dx.get_mut(p) {
            let wm = MatRef::new(&w[col..], out, cols, inp, 1)?;
            let beta = if accumulate { T::ONE } else { T::ZERO };
            gemm(
                T::ONE,
                dym,
                wm,
                beta,
                MatMut::row_major(&mut d[..n * cols], n, cols)?,
                work,
            )?;
        }
        col += cols;
    }
    for i in 0..n {
        for (s, &g) in db[..out].iter_mut().zip(&dy[i * out..i * out + out]) {
            *s += g;
        }
    }
    Ok(())
}
