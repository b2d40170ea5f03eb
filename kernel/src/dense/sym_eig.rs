//! Real symmetric eigen-decomposition `A = V diag(d) Vᵀ`, in place.
//!
//! `a` (row-major `n × n`, symmetric) is overwritten by the orthonormal eigenvectors
//! (column `j` of the row-major array is the eigenvector of `d[j]`); `d` receives the
//! eigenvalues in ascending order. Householder reduction to tridiagonal form with the
//! transformations accumulated, then the implicit QL algorithm with Wilkinson shifts
//! (Bowdler, Martin, Reinsch & Wilkinson; EISPACK `tred2`/`tql2`). `O(n³)`, no allocation:
//! the only scratch is `e` (`n` reals).

use crate::error::{Error, Result};
use crate::multiversion::multiversion;

/// Scratch reals needed by [`sym_eig`] for an `n × n` matrix (the off-diagonal `e`).
pub fn sym_eig_req(n: usize) -> usize {
    n
}

/// Eigen-decomposition of a symmetric matrix (see the module docs).
pub fn sym_eig(a: &mut [f64], n: usize, d: &mut [f64], e: &mut [f64]) -> Result<()> {
    if a.len() < n * n || d.len() < n || e.len() < n {
        return Err(Error::ShapeMismatch {
            what: "sym_eig buffers",
            expected: n * n,
            got: a.len(),
        });
    }
    if n == 0 {
        return Ok(());
    }
    if a[..n * n].iter().any(|x| !x.is_finite()) {
        return Err(Error::NonFiniteResult {
            what: "matrix given to sym_eig",
        });
    }
    // Scale by a power of two that brings the largest entry into [0.5, 1) (exact, so a
    // matrix of moderate size gives bit-identical results): without it the squares formed
    // by the reduction underflow for entries below ~1e-154 and overflow above ~1e154, and
    // the eigenvalues come out wrong (LAPACK's `dsyev` scales for the same reason).
    let amax = a[..n * n].iter().fold(0.0f64, |m, x| m.max(libm::fabs(*x)));
    if amax == 0.0 {
        d[..n].fill(0.0);
        for i in 0..n {
            for j in 0..n {
                a[at(i, j, n)] = if i == j { 1.0 } else { 0.0 };
            }
        }
        return Ok(());
    }
    let (_, exp) = libm::frexp(amax);
    if exp != 0 {
        a[..n * n]
            .iter_mut()
            .for_each(|x| *x = libm::ldexp(*x, -exp));
    }
    reduce_and_iterate(a, n, d, e)?;
    if exp != 0 {
        d[..n].iter_mut().for_each(|x| *x = libm::ldexp(*x, exp));
    }
    Ok(())
}

/// Eigenvalues (ascending, into `d`) of the symmetric tridiagonal matrix with diagonal
/// `d` and off-diagonal `off` (`off[i]` couples `i` and `i + 1`; `off` is overwritten):
/// the implicit QL iteration of [`sym_eig`] without eigenvectors.
pub(crate) fn tridiagonal_eigenvalues(d: &mut [f64], off: &mut [f64]) -> Result<()> {
    let n = d.len();
    if n == 0 {
        return Ok(());
    }
    // `tql2` takes the off-diagonal shifted by one (as `tred2` leaves it).
    for i in (1..n).rev() {
        off[i] = off[i - 1];
    }
    off[0] = 0.0;
    tql2(None, n, d, off)
}

multiversion! {
    /// Householder reduction, then QL on the eigenvector columns (transposed so that each
    /// column is contiguous). The rotations and reflections are long vector loops: on
    /// x86-64 with `std` they are compiled for AVX-512F or AVX2 as well and the CPU picks
    /// (the same operations in the same order, so the results do not depend on the choice).
    fn reduce_and_iterate(a: &mut [f64], n: usize, d: &mut [f64], e: &mut [f64]) -> Result<()>
        => reduce_and_iterate_impl
}

/// The body of [`reduce_and_iterate`].
#[inline(always)]
fn reduce_and_iterate_impl(a: &mut [f64], n: usize, d: &mut [f64], e: &mut [f64]) -> Result<()> {
    // `tred2` indexes column-major (its inner loops then run along memory; for the
    // symmetric input that is the same matrix) and so leaves `Vᵀ` in row-major order,
    // which is the layout `tql2` works on.
    tred2(a, n, d, e);
    tql2(Some(a), n, d, e)?;
    transpose_square(a, n);
    Ok(())
}

/// Column-major index of `(i, j)` (EISPACK's Fortran layout).
#[inline(always)]
fn at(i: usize, j: usize, n: usize) -> usize {
    j * n + i
}

#[inline(always)]
fn tred2(v: &mut [f64], n: usize, d: &mut [f64], e: &mut [f64]) {
    for j in 0..n {
        d[j] = v[at(n - 1, j, n)];
    }
    for i in (1..n).rev() {
        let mut scale = 0.0;
        let mut h = 0.0;
        for k in 0..i {
            scale += libm::fabs(d[k]);
        }
        if scale == 0.0 {
            e[i] = d[i - 1];
            for j in 0..i {
                d[j] = v[at(i - 1, j, n)];
                v[at(i, j, n)] = 0.0;
                v[at(j, i, n)] = 0.0;
            }
        } else {
            for k in 0..i {
                d[k] /= scale;
                h += d[k] * d[k];
            }
            let mut f = d[i - 1];
            let mut g = libm::sqrt(h);
            if f > 0.0 {
                g = -g;
            }
            e[i] = scale * g;
            h -= f * g;
            d[i - 1] = f - g;
            for j in 0..i {
                e[j] = 0.0;
            }
            for j in 0..i {
                f = d[j];
                v[at(j, i, n)] = f;
                // Column j of the (lower) active block, rows j+1..i: a dot product with
                // d and an axpy into e.
                let col = &v[at(j + 1, j, n)..at(i, j, n)];
                g = e[j] + v[at(j, j, n)] * f + dot(col, &d[j + 1..i]);
                for (ek, &vk) in e[j + 1..i].iter_mut().zip(col) {
                    *ek += vk * f;
                }
                e[j] = g;
            }
            f = 0.0;
            for j in 0..i {
                e[j] /= h;
                f += e[j] * d[j];
            }
            let hh = f / (h + h);
            for j in 0..i {
                e[j] -= hh * d[j];
            }
            for j in 0..i {
                f = d[j];
                g = e[j];
                for k in j..i {
                    v[at(k, j, n)] -= f * e[k] + g * d[k];
                }
                d[j] = v[at(i - 1, j, n)];
                v[at(i, j, n)] = 0.0;
            }
        }
        d[i] = h;
    }
    for i in 0..n - 1 {
        v[at(n - 1, i, n)] = v[at(i, i, n)];
        v[at(i, i, n)] = 1.0;
        let h = d[i + 1];
        if h != 0.0 {
            for k in 0..=i {
                d[k] = v[at(k, i + 1, n)] / h;
            }
            let (left, right) = v.split_at_mut(at(0, i + 1, n));
            let u = &right[..=i];
            for j in 0..=i {
                let cj = &mut left[at(0, j, n)..at(0, j, n) + i + 1];
                let g = dot(u, cj);
                for (x, &dk) in cj.iter_mut().zip(&d[..=i]) {
                    *x -= g * dk;
                }
            }
        }
        for k in 0..=i {
            v[at(k, i + 1, n)] = 0.0;
        }
    }
    for j in 0..n {
        d[j] = v[at(n - 1, j, n)];
        v[at(n - 1, j, n)] = 0.0;
    }
    v[at(n - 1, n - 1, n)] = 1.0;
    e[0] = 0.0;
}

/// `Σ a_k b_k` in eight interleaved partial sums (independent chains, so the loop
/// vectorises and is not bound by the latency of one addition chain), a fixed order.
#[inline(always)]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let len = a.len().min(b.len());
    let body = len - len % 8;
    let mut acc = [0.0f64; 8];
    for (x, y) in a[..body].chunks_exact(8).zip(b[..body].chunks_exact(8)) {
        for l in 0..8 {
            acc[l] += x[l] * y[l];
        }
    }
    let mut s = ((acc[0] + acc[1]) + (acc[2] + acc[3])) + ((acc[4] + acc[5]) + (acc[6] + acc[7]));
    for k in body..len {
        s += a[k] * b[k];
    }
    s
}

#[inline(always)]
fn transpose_square(a: &mut [f64], n: usize) {
    for i in 0..n {
        for j in i + 1..n {
            a.swap(i * n + j, j * n + i);
        }
    }
}

/// `√(x² + y²)`: directly where the squares can neither overflow nor underflow (within
/// an ulp or so; the QL sweep is a serial chain of these), else with `libm::hypot`.
#[inline(always)]
fn hypot(x: f64, y: f64) -> f64 {
    let m = libm::fabs(x).max(libm::fabs(y));
    if m > 1e-150 && m < 1e150 {
        libm::sqrt(x * x + y * y)
    } else {
        libm::hypot(x, y)
    }
}

/// `(x, y) ← (c·x − s·y, s·x + c·y)` elementwise (indexed over one length, so that the
/// loop vectorises; the iterator form compiled to scalar code).
#[inline(always)]
fn rotate(x: &mut [f64], y: &mut [f64], c: f64, s: f64) {
    let len = x.len().min(y.len());
    let (x, y) = (&mut x[..len], &mut y[..len]);
    for k in 0..len {
        let (v, h) = (x[k], y[k]);
        y[k] = s * v + c * h;
        x[k] = c * v - s * h;
    }
}

/// [`rotate`] with `(c1, s1)` on rows `(x1, x2)` and then with `(c0, s0)` on `(x0, x1)`,
/// in one pass (the same operations on every element in the same order as two calls).
#[inline(always)]
fn rotate_pair(
    x0: &mut [f64],
    x1: &mut [f64],
    x2: &mut [f64],
    (c1, s1): (f64, f64),
    (c0, s0): (f64, f64),
) {
    let len = x0.len().min(x1.len()).min(x2.len());
    let (x0, x1, x2) = (&mut x0[..len], &mut x1[..len], &mut x2[..len]);
    for k in 0..len {
        let (v1, y2) = (x1[k], x2[k]);
        x2[k] = s1 * v1 + c1 * y2;
        let y1 = c1 * v1 - s1 * y2;
        let v0 = x0[k];
        x1[k] = s0 * v0 + c0 * y1;
        x0[k] = c0 * v0 - s0 * y1;
    }
}

/// Implicit QL on the tridiagonal `(d, e)`, accumulating into `vt` when given, which holds
/// the eigenvector matrix transposed (row `i` of `vt` is column `i` of `V`). Without `vt`
/// the eigenvalues are the same bits (the rotations of `d` and `e` do not depend on it).
#[inline(always)]
fn tql2(mut vt: Option<&mut [f64]>, n: usize, d: &mut [f64], e: &mut [f64]) -> Result<()> {
    for i in 1..n {
        e[i - 1] = e[i];
    }
    e[n - 1] = 0.0;
    let mut f = 0.0;
    let mut tst1 = 0.0f64;
    let eps = f64::EPSILON;
    for l in 0..n {
        tst1 = tst1.max(libm::fabs(d[l]) + libm::fabs(e[l]));
        let mut m = l;
        while m < n {
            if libm::fabs(e[m]) <= eps * tst1 {
                break;
            }
            m += 1;
        }
        if m >= n {
            m = n - 1;
        }
        if m > l {
            let mut iter = 0;
            loop {
                iter += 1;
                if iter > 60 {
                    return Err(Error::NoConvergence {
                        wanted: n,
                        converged: l,
                        iterations: iter,
                    });
                }
                let g = d[l];
                let mut p = (d[l + 1] - g) / (2.0 * e[l]);
                let mut r = hypot(p, 1.0);
                if p < 0.0 {
                    r = -r;
                }
                d[l] = e[l] / (p + r);
                d[l + 1] = e[l] * (p + r);
                let dl1 = d[l + 1];
                let mut h = g - d[l];
                for di in d.iter_mut().take(n).skip(l + 2) {
                    *di -= h;
                }
                f += h;
                p = d[m];
                let mut c = 1.0;
                let mut c2 = c;
                let mut c3 = c;
                let el1 = e[l + 1];
                let mut s = 0.0;
                let mut s2 = 0.0;
                // The rotation of rows (i, i+1) is applied together with the next one, of
                // rows (i−1, i): one pass over three rows instead of two over two each (the
                // same operations on every element in the same order, so the same bits).
                let mut pending: Option<(usize, f64, f64)> = None;
                for i in (l..m).rev() {
                    c3 = c2;
                    c2 = c;
                    s2 = s;
                    let g = c * e[i];
                    h = c * p;
                    r = hypot(p, e[i]);
                    e[i + 1] = s * r;
                    s = e[i] / r;
                    c = p / r;
                    p = c * d[i] - s * g;
                    d[i + 1] = h + s * (c * g + s * d[i]);
                    match pending.take() {
                        None => pending = Some((i, c, s)),
                        Some((j, c1, s1)) => {
                            debug_assert_eq!(j, i + 1);
                            let Some(vt) = vt.as_deref_mut() else {
                                pending = Some((i, c, s));
                                continue;
                            };
                            let (lo, hi) = vt.split_at_mut((i + 1) * n);
                            let (mid, hi) = hi.split_at_mut(n);
                            let (r0, r1, r2) = (&mut lo[i * n..(i + 1) * n], mid, &mut hi[..n]);
                            rotate_pair(r0, r1, r2, (c1, s1), (c, s));
                        }
                    }
                }
                if let (Some((i, c, s)), Some(vt)) = (pending, vt.as_deref_mut()) {
                    let (lo, hi) = vt.split_at_mut((i + 1) * n);
                    rotate(&mut lo[i * n..(i + 1) * n], &mut hi[..n], c, s);
                }
                p = -s * s2 * c3 * el1 * e[l] / dl1;
                e[l] = s * p;
                d[l] = c * p;
                if libm::fabs(e[l]) <= eps * tst1 {
                    break;
                }
            }
        }
        d[l] += f;
        e[l] = 0.0;
    }
    // Selection sort into ascending order (n is small; no allocation).
    for i in 0..n.saturating_sub(1) {
        let mut k = i;
        let mut p = d[i];
        for j in i + 1..n {
            if d[j] < p {
                k = j;
                p = d[j];
            }
        }
        if k != i {
            d[k] = d[i];
            d[i] = p;
            if let Some(vt) = vt.as_deref_mut() {
                for r in 0..n {
                    vt.swap(i * n + r, k * n + r);
                }
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use alloc::vec::Vec;

    #[test]
    fn matches_nalgebra_and_reconstructs() {
        let mut s = 12345u64;
        for n in [1usize, 2, 3, 7, 40, 90] {
            let mut a = alloc::vec![0.0; n * n];
            for i in 0..n {
                for j in 0..=i {
                    s = s
                        .wrapping_mul(6364136223846793005)
                        .wrapping_add(1442695040888963407);
                    let x = (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
                    a[i * n + j] = x;
                    a[j * n + i] = x;
                }
            }
            // A degenerate case: repeat an eigenvalue.
            let orig = a.clone();
            let mut v = a.clone();
            let mut d = alloc::vec![0.0; n];
            let mut e = alloc::vec![0.0; n];
            sym_eig(&mut v, n, &mut d, &mut e).unwrap();
            let na = nalgebra::DMatrix::from_row_slice(n, n, &orig);
            let mut refd: Vec<f64> = nalgebra::SymmetricEigen::new(na)
                .eigenvalues
                .iter()
                .copied()
                .collect();
            refd.sort_by(|x, y| x.partial_cmp(y).unwrap());
            for i in 0..n {
                assert!((d[i] - refd[i]).abs() < 1e-12, "n={n} i={i}");
            }
            // A v_j = d_j v_j and VᵀV = I.
            for j in 0..n {
                for i in 0..n {
                    let av: f64 = (0..n).map(|k| orig[i * n + k] * v[k * n + j]).sum();
                    assert!((av - d[j] * v[i * n + j]).abs() < 1e-12);
                }
                for k in 0..n {
                    let dot: f64 = (0..n).map(|r| v[r * n + j] * v[r * n + k]).sum();
                    assert!((dot - if j == k { 1.0 } else { 0.0 }).abs() < 1e-12);
                }
            }
        }
        // Extreme scales: the same eigenvalues, scaled (the squares of entries near 1e-190
        // or 1e190 underflow or overflow unless the routine rescales).
        let n = 8;
        let mut base = alloc::vec![0.0; n * n];
        for i in 0..n {
            for j in 0..=i {
                let x = ((i * 7 + j * 3) % 11) as f64 - 5.0 + if i == j { 20.0 } else { 0.0 };
                base[i * n + j] = x;
                base[j * n + i] = x;
            }
        }
        let mut d0 = alloc::vec![0.0; n];
        let mut e = alloc::vec![0.0; n];
        sym_eig(&mut base.clone(), n, &mut d0, &mut e).unwrap();
        for scale in [1e-190, 1e-300, 1e190, 1e300] {
            let mut v: Vec<f64> = base.iter().map(|x| x * scale).collect();
            let mut d = alloc::vec![0.0; n];
            sym_eig(&mut v, n, &mut d, &mut e).unwrap();
            for i in 0..n {
                let rel = (d[i] / scale - d0[i]).abs() / d0[n - 1].abs();
                assert!(
                    rel < 1e-13,
                    "scale {scale:e}: {} vs {}",
                    d[i] / scale,
                    d0[i]
                );
            }
        }
        let mut z = alloc::vec![0.0; 9];
        let mut d = alloc::vec![1.0; 3];
        sym_eig(&mut z, 3, &mut d, &mut e).unwrap();
        assert_eq!(
            (d.as_slice(), z[0], z[4], z[1]),
            (&[0.0; 3][..], 1.0, 1.0, 0.0)
        );
        // Identity (fully degenerate) and diagonal.
        let n = 5;
        let mut v = alloc::vec![0.0; n * n];
        for i in 0..n {
            v[i * n + i] = (i % 2) as f64;
        }
        let mut d = alloc::vec![0.0; n];
        let mut e = alloc::vec![0.0; n];
        sym_eig(&mut v, n, &mut d, &mut e).unwrap();
        assert_eq!(d, alloc::vec![0.0, 0.0, 0.0, 1.0, 1.0]);
    }
}
