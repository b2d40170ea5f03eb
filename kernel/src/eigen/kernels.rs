//! Dense kernels of the Lanczos iteration on column-major blocks of vectors, processed in
//! row chunks that stay in cache, with a runtime-selected AVX2 build on x86-64 (std
//! feature) and the portable build everywhere else.
//!
//! - [`project`]: `H = Vᴴ X` (`p × b`), `p` basis columns against `b` vectors;
//! - [`subtract`]: `X ← X − V H`;
//! - [`combine`]: `Y[:, q] = Σ_i V[:, i] · S[i, col_of(q)]` (Ritz vectors, restarts).
//!
//! Each basis column is read once per chunk and reused for all `b` (or four output)
//! vectors, so memory traffic on `V` is one pass per call.

use crate::scalar::Scalar;

/// Rows per chunk.
pub(crate) const CHUNK: usize = 256;

#[inline(always)]
fn project_impl<T: Scalar<Real = f64>>(
    v: &[T],
    n: usize,
    p: usize,
    x: &[T],
    b: usize,
    h: &mut [T],
) {
    h[..p * b].fill(T::ZERO);
    let mut r0 = 0;
    while r0 < n {
        let r1 = (r0 + CHUNK).min(n);
        let len = r1 - r0;
        for i in 0..p {
            let vi = &v[i * n + r0..i * n + r1];
            for c in 0..b {
                let w = &x[c * n + r0..c * n + r1];
                let mut acc = [T::ZERO; 8];
                let mut q = 0;
                while q + 8 <= len {
                    for t in 0..8 {
                        acc[t] += vi[q + t].conj() * w[q + t];
                    }
                    q += 8;
                }
                while q < len {
                    acc[0] += vi[q].conj() * w[q];
                    q += 1;
                }
                let s = ((acc[0] + acc[1]) + (acc[2] + acc[3]))
                    + ((acc[4] + acc[5]) + (acc[6] + acc[7]));
                h[i * b + c] += s;
            }
        }
        r0 = r1;
    }
}

#[inline(always)]
fn subtract_impl<T: Scalar<Real = f64>>(
    v: &[T],
    n: usize,
    p: usize,
    h: &[T],
    b: usize,
    x: &mut [T],
) {
    let mut r0 = 0;
    while r0 < n {
        let r1 = (r0 + CHUNK).min(n);
        for i in 0..p {
            let vi = &v[i * n + r0..i * n + r1];
            for c in 0..b {
                let coef = h[i * b + c];
                if coef == T::ZERO {
                    continue;
                }
                let wc = &mut x[c * n + r0..c * n + r1];
                for (a, &y) in wc.iter_mut().zip(vi) {
                    *a -= y * coef;
                }
            }
        }
        r0 = r1;
    }
}

/// `out[q*out_ld..]` (for the chunk) `= Σ_i V[i][chunk] · s[i*ld + col_of(q)]`, four outputs
/// at a time so that each `V` chunk is read once per four.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn combine_impl<T: Scalar<Real = f64>, F: Fn(usize) -> usize>(
    v: &[T],
    n: usize,
    m: usize,
    s: &[f64],
    ld: usize,
    ncols: usize,
    col_of: &F,
    out: &mut [T],
    out_ld: usize,
    r0: usize,
    r1: usize,
) {
    let rows = r1 - r0;
    let mut q = 0;
    while q < ncols {
        let qn = (ncols - q).min(4);
        for t in 0..qn {
            out[(q + t) * out_ld..(q + t) * out_ld + rows].fill(T::ZERO);
        }
        for i in 0..m {
            let vi = &v[i * n + r0..i * n + r1];
            let mut c = [0.0f64; 4];
            for t in 0..qn {
                c[t] = s[i * ld + col_of(q + t)];
            }
            if qn == 4 {
                let (o0, rest) = out[q * out_ld..].split_at_mut(out_ld);
                let (o1, rest) = rest.split_at_mut(out_ld);
                let (o2, rest) = rest.split_at_mut(out_ld);
                let o3 = &mut rest[..rows];
                for r in 0..rows {
                    let x = vi[r];
                    o0[r] += x.scale(c[0]);
                    o1[r] += x.scale(c[1]);
                    o2[r] += x.scale(c[2]);
                    o3[r] += x.scale(c[3]);
                }
            } else {
                for t in 0..qn {
                    let o = &mut out[(q + t) * out_ld..(q + t) * out_ld + rows];
                    for r in 0..rows {
                        o[r] += vi[r].scale(c[t]);
                    }
                }
            }
        }
        q += qn;
    }
}

#[cfg(all(feature = "std", target_arch = "x86_64"))]
mod avx2 {
    use super::*;
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn project<T: Scalar<Real = f64>>(
        v: &[T],
        n: usize,
        p: usize,
        x: &[T],
        b: usize,
        h: &mut [T],
    ) {
        project_impl(v, n, p, x, b, h)
    }
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn subtract<T: Scalar<Real = f64>>(
        v: &[T],
        n: usize,
        p: usize,
        h: &[T],
        b: usize,
        x: &mut [T],
    ) {
        subtract_impl(v, n, p, h, b, x)
    }
    #[target_feature(enable = "avx2")]
    #[allow(clippy::too_many_arguments)]
    pub(super) unsafe fn combine<T: Scalar<Real = f64>, F: Fn(usize) -> usize>(
        v: &[T],
        n: usize,
        m: usize,
        s: &[f64],
        ld: usize,
        ncols: usize,
        col_of: &F,
        out: &mut [T],
        out_ld: usize,
        r0: usize,
        r1: usize,
    ) {
        combine_impl(v, n, m, s, ld, ncols, col_of, out, out_ld, r0, r1)
    }
    pub(super) fn available() -> bool {
        std::is_x86_feature_detected!("avx2")
    }
}

/// `h[i*b + c] = Σ_r conj(V[i][r]) · x[c][r]` for `i < p`.
pub(crate) fn project<T: Scalar<Real = f64>>(
    v: &[T],
    n: usize,
    p: usize,
    x: &[T],
    b: usize,
    h: &mut [T],
) {
    #[cfg(all(feature = "std", target_arch = "x86_64"))]
    if avx2::available() {
        // SAFETY: the CPU supports AVX2 (checked at run time).
        return unsafe { avx2::project(v, n, p, x, b, h) };
    }
    project_impl(v, n, p, x, b, h)
}

/// `x[c] -= Σ_i V[i] h[i*b + c]`.
pub(crate) fn subtract<T: Scalar<Real = f64>>(
    v: &[T],
    n: usize,
    p: usize,
    h: &[T],
    b: usize,
    x: &mut [T],
) {
    #[cfg(all(feature = "std", target_arch = "x86_64"))]
    if avx2::available() {
        // SAFETY: the CPU supports AVX2 (checked at run time).
        return unsafe { avx2::subtract(v, n, p, h, b, x) };
    }
    subtract_impl(v, n, p, h, b, x)
}

/// Chunk `[r0, r1)` of `Y[:, q] = Σ_{i<m} V[:, i] · s[i*ld + col_of(q)]`, written to
/// `out[q*out_ld ..]` (chunk-local rows).
#[allow(clippy::too_many_arguments)]
pub(crate) fn combine<T: Scalar<Real = f64>, F: Fn(usize) -> usize>(
    v: &[T],
    n: usize,
    m: usize,
    s: &[f64],
    ld: usize,
    ncols: usize,
    col_of: &F,
    out: &mut [T],
    out_ld: usize,
    r0: usize,
    r1: usize,
) {
    #[cfg(all(feature = "std", target_arch = "x86_64"))]
    if avx2::available() {
        // SAFETY: the CPU supports AVX2 (checked at run time).
        return unsafe { avx2::combine(v, n, m, s, ld, ncols, col_of, out, out_ld, r0, r1) };
    }
    combine_impl(v, n, m, s, ld, ncols, col_of, out, out_ld, r0, r1)
}
