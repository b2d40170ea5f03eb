//! Rayleigh–Ritz refinement of approximate eigenvectors by one shift-invert step.
//!
//! Given `k` approximate eigenvectors `Φ` of `A φ = λ M φ` (`A` Hermitian, `M` diagonal
//! positive) and a factor of `A − σ₀M` with `σ₀` below the spectrum (definite, so well
//! conditioned when `σ₀` is not near an eigenvalue), the refined pairs are the Ritz pairs
//! of `A` on `Y = (A − σ₀M)⁻¹ M Φ`:
//! ```text
//! G = Yᴴ M Y,  B = Yᴴ A Y,  B z = μ G z   (G = L Lᴴ:  L⁻¹ B L⁻ᴴ w = μ w,  z = L⁻ᴴ w)
//! Φ' = Y z,    λ' = μ
//! ```
//! One step of subspace iteration damps an error component along an eigenvector `φ_e`
//! outside the wanted set by `(λ_j − σ₀)/(λ_e − σ₀)` relative to `φ_j`: the rounding
//! noise of a Lanczos run at an interior shift (spread over the high end of the spectrum)
//! is removed, and the Ritz step restores exact `M`-orthonormality and the best
//! eigenvalues the subspace holds (Saad, *Numerical Methods for Large Eigenvalue
//! Problems*, §5.1 and §4.3). Real scalars, or a single complex vector (the small
//! eigenproblem is real).
//!
//! The step can also *polish* a few pairs only: given `M`-orthonormal vectors `K` that are
//! already accurate, `Y` is `M`-orthogonalised against `K` (twice) before the Ritz step, so
//! the polished vectors stay orthogonal to `K` and the Ritz step needs only `span(Y)`.
//! With an interior shift `σ` inside the wanted set, the error components that the step
//! could amplify (eigenvalues near `σ`) are wanted directions, which `K` and `Y` span
//! together, while the high end of the spectrum is damped by `|λ_j − σ| / |λ_e − σ|`.

use super::kernels::{combine_gemm, gram};
use super::LinOp;
use crate::dense::{cholesky, gemm_req, sym_eig};
use crate::error::{Error, Result};
use crate::scalar::Scalar;
use crate::sparse::Csr;
use alloc::vec::Vec;

/// Columns of `M·Y` and `A·Y` formed at a time (memory: two `n × 16` blocks).
const COLUMN_BLOCK: usize = 16;

/// Refined `(eigenvalues ascending, column-major M-orthonormal vectors)` from the `k`
/// column-major vectors `phi`, with `op = (A − σ₀M)⁻¹ M` and `A + eps·I` the matrix;
/// `keep` (column-major, `M`-orthonormal, possibly empty) are vectors the refined ones are
/// kept `M`-orthogonal to (see the module docs).
/// With `threads ≥ 2` (and the `parallel` feature) the solves, the Gram matrices and the
/// final product are shared between two threads (the same results as on one).
#[allow(clippy::too_many_arguments)]
pub(crate) fn refine<T: Scalar<Real = f64>>(
    op: &(dyn LinOp<T> + Sync),
    a: &Csr<T>,
    eps: f64,
    mass: &[f64],
    phi: &[T],
    k: usize,
    keep: &[T],
    threads: usize,
) -> Result<(Vec<f64>, Vec<T>)> {
    // The small Gram matrices are formed real: exact for real scalars, and for complex
    // ones only when they are 1 × 1 (the real diagonal of a Hermitian matrix).
    if T::COMPLEX && k > 1 {
        return Err(Error::InvalidParameter {
            what: "Rayleigh-Ritz refinement of several complex vectors",
        });
    }
    let n = mass.len();
    // Blocks of 8 right-hand sides: the widest the LDLᵀ solve has a fixed-size kernel for
    // (3 % faster in all than blocks of 4 on a 5k-vertex shape, best of 8 runs).
    let b = 8usize.min(k.max(1));
    let mut y = alloc::vec![T::ZERO; n * k];
    // Y = OP Φ, the columns split between the threads at a multiple of the block.
    let half = if threads >= 2 {
        ((k / 2).div_ceil(b) * b).min(k)
    } else {
        k
    };
    let solve = |src: &[T], dst: &mut [T], cols: usize| -> Result<()> {
        let mut opw = alloc::vec![T::ZERO; op.work_len(b)];
        let mut c0 = 0;
        while c0 < cols {
            let bb = b.min(cols - c0);
            op.apply(
                &src[c0 * n..(c0 + bb) * n],
                &mut dst[c0 * n..(c0 + bb) * n],
                bb,
                &mut opw,
            )?;
            c0 += bb;
        }
        Ok(())
    };
    {
        let (y0, y1) = y.split_at_mut(half * n);
        let (p0, p1) = phi[..n * k].split_at(half * n);
        let (r0, r1) =
            crate::par::join(threads, || solve(p0, y0, half), || solve(p1, y1, k - half));
        r0?;
        r1?;
    }
    // Out of span(keep), twice (classical Gram–Schmidt; "twice is enough").
    if !keep.is_empty() {
        let g = keep.len() / n.max(1);
        let mut h = alloc::vec![T::ZERO; g];
        for c in 0..k {
            let col = &mut y[c * n..(c + 1) * n];
            for _pass in 0..2 {
                for (q, hq) in h.iter_mut().enumerate() {
                    *hq = super::lanczos::m_dot(&keep[q * n..(q + 1) * n], col, mass);
                }
                for (q, &hq) in h.iter().enumerate() {
                    for (v, &x) in col.iter_mut().zip(&keep[q * n..(q + 1) * n]) {
                        *v -= x * hq;
                    }
                }
            }
        }
    }
    // Unit M-norm columns, so that G is close to the identity.
    for c in 0..k {
        let col = &mut y[c * n..(c + 1) * n];
        let s = super::lanczos::m_norm(col, mass);
        if s.is_nan() || s <= 0.0 || s.is_infinite() {
            return Err(Error::NonFiniteResult {
                what: "refinement step",
            });
        }
        let inv = 1.0 / s;
        col.iter_mut().for_each(|v| *v = v.scale(inv));
    }
    // The upper triangles of G and B by column blocks (rows up to the block's last
    // column; both are symmetric): M·Y and A·Y are never held whole. With two threads,
    // each takes every other block into its own pair of matrices, summed afterwards.
    let cb = COLUMN_BLOCK.min(k);
    let stride = if threads >= 2 { 2 } else { 1 };
    let y_ref = &y;
    let part = |first: usize| -> Result<(Vec<f64>, Vec<f64>)> {
        let mut my = alloc::vec![T::ZERO; n * cb];
        let mut ay = alloc::vec![T::ZERO; n * cb];
        let mut work = alloc::vec![0.0; gemm_req()];
        // (Scratch of the complex Gram, which is formed through the projection kernel.)
        let mut h = alloc::vec![T::ZERO; if T::COMPLEX { k * cb } else { 0 }];
        let mut g = alloc::vec![0.0; k * k];
        let mut bm = alloc::vec![0.0; k * k];
        let mut c0 = first * cb;
        while c0 < k {
            let w = cb.min(k - c0);
            for c in 0..w {
                let yc = &y_ref[(c0 + c) * n..(c0 + c + 1) * n];
                let myc = &mut my[c * n..(c + 1) * n];
                for i in 0..n {
                    myc[i] = yc[i].scale(mass[i]);
                }
                let ayc = &mut ay[c * n..(c + 1) * n];
                a.mul_vec(yc, ayc)?;
                for i in 0..n {
                    ayc[i] += yc[i].scale(eps);
                }
            }
            let rows = c0 + w;
            gram(y_ref, &my, n, rows, w, &mut g[c0..], k, &mut h, &mut work)?;
            gram(y_ref, &ay, n, rows, w, &mut bm[c0..], k, &mut h, &mut work)?;
            c0 += stride * cb;
        }
        Ok((g, bm))
    };
    let (mut g, mut bm) = if stride == 2 {
        let (r0, r1) = crate::par::join(threads, || part(0), || part(1));
        let ((mut g, mut bm), (g1, b1)) = (r0?, r1?);
        g.iter_mut().zip(&g1).for_each(|(x, y)| *x += y);
        bm.iter_mut().zip(&b1).for_each(|(x, y)| *x += y);
        (g, bm)
    } else {
        part(0)?
    };
    // Mirror the upper triangles (the diagonal blocks were computed whole: average them).
    for i in 0..k {
        for j in 0..i {
            let (s, t) = if i / cb == j / cb {
                (
                    0.5 * (g[i * k + j] + g[j * k + i]),
                    0.5 * (bm[i * k + j] + bm[j * k + i]),
                )
            } else {
                (g[j * k + i], bm[j * k + i])
            };
            g[i * k + j] = s;
            g[j * k + i] = s;
            bm[i * k + j] = t;
            bm[j * k + i] = t;
        }
    }
    cholesky(&mut g, k)?; // lower triangle: L
                          // C = L⁻¹ B L⁻ᵀ: forward substitution on the columns of B, then on the rows.
    let lower = |g: &[f64], x: &mut [f64], stride: usize, off: usize| {
        for i in 0..k {
            let mut s = x[off + i * stride];
            for p in 0..i {
                s -= g[i * k + p] * x[off + p * stride];
            }
            x[off + i * stride] = s / g[i * k + i];
        }
    };
    for col in 0..k {
        lower(&g, &mut bm, k, col);
    }
    for row in 0..k {
        lower(&g, &mut bm, 1, row * k);
    }
    for i in 0..k {
        for j in 0..i {
            let s = 0.5 * (bm[i * k + j] + bm[j * k + i]);
            bm[i * k + j] = s;
            bm[j * k + i] = s;
        }
    }
    let mut mu = alloc::vec![0.0; k];
    let mut e = alloc::vec![0.0; k];
    sym_eig(&mut bm, k, &mut mu, &mut e)?;
    // Z = L⁻ᵀ W (back substitution on each column of W), stored transposed for the GEMM.
    let mut zt = alloc::vec![0.0; k * k];
    for q in 0..k {
        let z = &mut zt[q * k..(q + 1) * k];
        for i in 0..k {
            z[i] = bm[i * k + q];
        }
        for i in (0..k).rev() {
            let mut s = z[i];
            for p in i + 1..k {
                s -= g[p * k + i] * z[p];
            }
            z[i] = s / g[i * k + i];
        }
    }
    let mut out = alloc::vec![T::ZERO; n * k];
    // One product over all rows (two workspaces: the GEMM splits it between two threads).
    let mut work = alloc::vec![0.0; gemm_req() * threads.clamp(1, 2)];
    combine_gemm(&y, n, k, &zt, k, &mut out, n, 0, n, &mut work)?;
    Ok((mu, out))
}
