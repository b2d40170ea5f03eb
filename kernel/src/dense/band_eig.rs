//! Eigenvalues and selected eigenvectors of a real symmetric *band* matrix.
//!
//! The projected matrix of a block Lanczos run with block size `b` is banded with
//! half-bandwidth `b` (block tridiagonal, the couplings upper triangular) up to rounding
//! noise from the full reorthogonalisation. For it:
//! 1. the band part is reduced to tridiagonal form by Givens rotations that chase each
//!    annihilated entry's bulge down the band (Rutishauser 1963, Schwarz 1968: bandwidth
//!    `k → k − 1` for `k = b, …, 2`), `O(n²b)`, the transformation not kept;
//! 2. the tridiagonal eigenvalues come from the implicit QL iteration of [`sym_eig`];
//! 3. each wanted eigenvector comes from inverse iteration on the band matrix itself
//!    (LU with partial pivoting of `B − λI`, `O(nb²)`; as LAPACK's `dstein` does on a
//!    tridiagonal: tiny pivots replaced by `ε‖B‖₁`, solves until the vector has grown twice, eigenvalues closer than `10ε|λ|` separated, each vector orthogonalised against
//!    the earlier wanted ones of its cluster — consecutive wanted eigenvalues less than
//!    `10⁻³‖B‖₁` apart).
//!
//! `O(n²b + n·b²·#wanted)` where the dense decomposition is `O(n³)`: for a 260 × 260
//! band-4 matrix and 128 eigenvectors, 8 ms instead of 10.5 ms for [`sym_eig`] on the
//! AMD EPYC test machine (the QL sweep, the band reduction and the 128 band LUs take
//! about 1.5 ms each).
//!
//! [`sym_eig`]: super::sym_eig

use super::sym_eig::tridiagonal_eigenvalues;
use crate::error::{Error, Result};

/// Entries outside the band up to this fraction of the largest one count as rounding noise.
const BAND_NOISE: f64 = 1e-12;

/// Scratch reals of [`band_eig`] for order `n` and half-bandwidth `b`.
pub fn band_eig_req(n: usize, b: usize) -> usize {
    2 * n * n + 2 * n + 1 + 2 * (n * (3 * b + 1) + 3 * n)
}

/// Whether the symmetric row-major `a` (`n × n`) is banded with half-bandwidth `b` up to
/// noise (entries with `|i − j| > b` at most [`BAND_NOISE`] times the largest entry).
pub fn is_banded(a: &[f64], n: usize, b: usize) -> bool {
    let amax = a[..n * n].iter().fold(0.0f64, |m, x| m.max(libm::fabs(*x)));
    let tol = BAND_NOISE * amax;
    (0..n).all(|i| (i + b + 1..n).all(|j| libm::fabs(a[i * n + j]) <= tol))
}

/// All eigenvalues (ascending, into `d`) of the band part (half-bandwidth `b`) of the
/// symmetric row-major `a`, and the unit eigenvectors of `d[j]` for the indices `j` in
/// `want` (as `f64`, any order, no repeats) as the rows of `out` (`want.len() × n`, row `q`
/// for `want[q]`). `work` holds [`band_eig_req`] reals. Entries outside the band are
/// ignored (check [`is_banded`] first). The same as [`band_eig_values`] followed by
/// [`band_eig_vectors`].
pub fn band_eig(
    a: &[f64],
    n: usize,
    b: usize,
    d: &mut [f64],
    want: &[f64],
    out: &mut [f64],
    work: &mut [f64],
) -> Result<()> {
    band_eig_values(a, n, b, d, work)?;
    band_eig_vectors(n, b, d, want, out, work, 1)
}

/// The eigenvalues of [`band_eig`] (ascending, into `d`); the scaled band stays in `work`
/// for [`band_eig_vectors`].
pub fn band_eig_values(
    a: &[f64],
    n: usize,
    b: usize,
    d: &mut [f64],
    work: &mut [f64],
) -> Result<()> {
    buffers_fit(
        a.len() >= n * n && d.len() >= n && work.len() >= band_eig_req(n, b),
        n,
        b,
        work.len(),
    )?;
    if n == 0 {
        return Ok(());
    }
    if a[..n * n].iter().any(|x| !x.is_finite()) {
        return Err(Error::NonFiniteResult {
            what: "matrix given to band_eig",
        });
    }
    let b = half_bandwidth(n, b)?;
    // The layout shared with `band_eig_vectors`: t (n²) | off (n) | mask (n) | exponent.
    let (t, rest) = work.split_at_mut(n * n);
    let (off, rest) = rest.split_at_mut(n);
    let (_, rest) = rest.split_at_mut(n);
    // The band part, scaled by a power of two bringing the largest entry into [0.5, 1)
    // (exact; as `sym_eig`, against under- and overflow of the squares); the exponent is
    // kept in the slot after `mask` (NaN for the zero matrix).
    let amax = a[..n * n].iter().fold(0.0f64, |m, v| m.max(libm::fabs(*v)));
    let last = 0;
    if amax == 0.0 {
        d[..n].fill(0.0);
        rest[last] = f64::NAN;
        return Ok(());
    }
    let exp = libm::frexp(amax).1;
    rest[last] = exp as f64;
    let fill_band = |t: &mut [f64]| {
        t.fill(0.0);
        for i in 0..n {
            for j in i.saturating_sub(b)..(i + b + 1).min(n) {
                t[i * n + j] = libm::ldexp(a[i * n + j], -exp);
            }
        }
    };
    // The reduction works in `t`, which then gets the band back.
    fill_band(t);
    tridiagonalize(t, n, b);
    for i in 0..n {
        d[i] = t[i * n + i];
        off[i] = if i + 1 < n { t[(i + 1) * n + i] } else { 0.0 };
    }
    tridiagonal_eigenvalues(&mut d[..n], off)?;
    fill_band(t);
    for v in d[..n].iter_mut() {
        *v = libm::ldexp(*v, exp);
    }
    Ok(())
}

/// The eigenvectors of [`band_eig`] for `want`, after [`band_eig_values`] (same `n`, `b`,
/// `d` and `work`). With `threads ≥ 2` the wanted eigenvalues are split at a gap between
/// clusters near the middle and the two halves solved on two threads (the same results:
/// no vector depends on another half's).
pub fn band_eig_vectors(
    n: usize,
    b: usize,
    d: &[f64],
    want: &[f64],
    out: &mut [f64],
    work: &mut [f64],
    threads: usize,
) -> Result<()> {
    let nw = want.len();
    buffers_fit(
        d.len() >= n && out.len() >= nw * n && work.len() >= band_eig_req(n, b) && nw <= n,
        n,
        b,
        work.len(),
    )?;
    if n == 0 {
        return Ok(());
    }
    let b = half_bandwidth(n, b)?;
    let (t, rest) = work.split_at_mut(n * n);
    let (_, rest) = rest.split_at_mut(n);
    let (mask, rest) = rest.split_at_mut(n);
    let (expw, rest) = rest.split_at_mut(1);
    let (rows, rest) = rest.split_at_mut(n * n);
    let per = n * (3 * b + 1) + 3 * n;
    let (s0, rest) = rest.split_at_mut(per);
    let (s1, _) = rest.split_at_mut(per);
    let exp = expw[0];
    if exp.is_nan() {
        // The zero matrix: every unit vector is an eigenvector.
        for (q, &j) in want.iter().enumerate() {
            let row = &mut out[q * n..(q + 1) * n];
            row.fill(0.0);
            row[(j as usize).min(n - 1)] = 1.0;
        }
        return Ok(());
    }
    let exp = exp as i32;
    let onenrm = (0..n).fold(0.0f64, |m, i| {
        m.max(t[i * n..(i + 1) * n].iter().map(|v| libm::fabs(*v)).sum())
    });
    // mask[j] = 1 + (position of j in `want`), 0 when not wanted.
    mask.fill(0.0);
    for (q, &j) in want.iter().enumerate() {
        let j = j as usize;
        if j >= n || mask[j] != 0.0 {
            return Err(Error::InvalidParameter {
                what: "band_eig: eigenvalue index out of range or repeated",
            });
        }
        mask[j] = (q + 1) as f64;
    }
    let c = Consts {
        n,
        b,
        exp,
        onenrm,
        ortol: 1e-3 * onenrm,
        dtpcrt: libm::sqrt(0.1 / n as f64),
        tiny: f64::EPSILON * onenrm.max(f64::MIN_POSITIVE),
    };
    // The split: the first wanted eigenvalue, past half of them, that starts a cluster.
    let scaled = |j: usize| libm::ldexp(d[j], -exp);
    let mut split = n;
    let (mut count, mut prev) = (0usize, None::<usize>);
    for j in (0..n).filter(|&j| mask[j] != 0.0) {
        if threads >= 2 && 2 * count >= nw {
            if let Some(p) = prev {
                if scaled(j) - scaled(p) > c.ortol {
                    split = j;
                    break;
                }
            }
        }
        count += 1;
        prev = Some(j);
    }
    let (rows0, rows1) = rows.split_at_mut(count * n);
    let (t, mask) = (&*t, &*mask);
    let (r0, r1) = crate::par::join(
        threads,
        || inverse_iterations(t, d, mask, 0..split, &c, rows0, s0),
        || inverse_iterations(t, d, mask, split..n, &c, rows1, s1),
    );
    r0?;
    r1?;
    // Into `out`, in the order of `want`.
    for (r, j) in (0..n).filter(|&j| mask[j] != 0.0).enumerate() {
        let q = mask[j] as usize - 1;
        out[q * n..(q + 1) * n].copy_from_slice(&rows[r * n..(r + 1) * n]);
    }
    Ok(())
}

/// Quantities shared by the inverse iterations of one matrix (scaled units).
struct Consts {
    n: usize,
    b: usize,
    exp: i32,
    onenrm: f64,
    ortol: f64,
    dtpcrt: f64,
    tiny: f64,
}

/// Inverse iteration for the wanted eigenvalues with indices in `range` (ascending), the
/// unit vectors into consecutive rows of `rows`; `scratch` holds `n(3b+1) + 3n` reals.
fn inverse_iterations(
    t: &[f64],
    d: &[f64],
    mask: &[f64],
    range: core::ops::Range<usize>,
    c: &Consts,
    rows: &mut [f64],
    scratch: &mut [f64],
) -> Result<()> {
    let (n, b) = (c.n, c.b);
    let eps = f64::EPSILON;
    let (lu, rest) = scratch.split_at_mut(n * (3 * b + 1));
    let (piv, rest) = rest.split_at_mut(2 * n);
    let (x, _) = rest.split_at_mut(n);
    // (first row of the current cluster, previous wanted eigenvalue).
    let mut cluster: Option<(usize, f64)> = None;
    let mut row = 0;
    for j in range.filter(|&j| mask[j] != 0.0) {
        let mut lam = libm::ldexp(d[j], -c.exp);
        let first = match cluster {
            Some((start, prev)) if lam - prev <= c.ortol => {
                let pertol = 10.0 * libm::fabs(eps * lam);
                if lam - prev < pertol {
                    lam = prev + pertol;
                }
                start
            }
            _ => row,
        };
        cluster = Some((first, lam));
        band_lu(t, n, b, lam, c.tiny, lu, piv);
        // A fixed pseudo-random start (LAPACK draws one too).
        let mut seed = 0x9E37_79B9_7F4A_7C15u64 ^ (j as u64).wrapping_mul(0xD134_2543_DE82_EF95);
        for xi in x.iter_mut() {
            seed = seed
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            *xi = (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0;
        }
        let unn = libm::fabs(lu[(n - 1) * (2 * b + 1)]);
        let mut grown = 0;
        for _ in 0..5 {
            let norm1: f64 = x.iter().map(|v| libm::fabs(*v)).sum();
            if norm1 == 0.0 || norm1.is_nan() {
                x.fill(0.0);
                x[j] = 1.0;
                continue;
            }
            let scale = c.onenrm.max(f64::MIN_POSITIVE) * unn.max(eps) / norm1;
            x.iter_mut().for_each(|v| *v *= scale);
            band_solve(lu, n, b, piv, x);
            // Against the earlier vectors of the cluster (rows first..row, normalised).
            for v in rows[first * n..row * n].chunks_exact(n) {
                let dotv: f64 = x.iter().zip(v).map(|(p, q)| p * q).sum();
                for (xi, &vi) in x.iter_mut().zip(v) {
                    *xi -= dotv * vi;
                }
            }
            let nrm = x.iter().fold(0.0f64, |m, v| m.max(libm::fabs(*v)));
            if nrm >= c.dtpcrt {
                grown += 1;
                if grown > 1 {
                    break;
                }
            }
        }
        let norm2 = libm::sqrt(x.iter().map(|v| v * v).sum::<f64>());
        if !(norm2 > 0.0 && norm2.is_finite()) {
            return Err(Error::NoConvergence {
                wanted: mask.iter().filter(|&&m| m != 0.0).count(),
                converged: 0,
                iterations: j,
            });
        }
        let jmax = (0..n).fold(0, |m, i| {
            if libm::fabs(x[i]) > libm::fabs(x[m]) {
                i
            } else {
                m
            }
        });
        let s = if x[jmax] < 0.0 {
            -1.0 / norm2
        } else {
            1.0 / norm2
        };
        for (o, &xi) in rows[row * n..(row + 1) * n].iter_mut().zip(x.iter()) {
            *o = xi * s;
        }
        row += 1;
    }
    Ok(())
}

/// `Ok` when `fit`, else the buffer-size error (reporting the workspace wanted and given).
fn buffers_fit(fit: bool, n: usize, b: usize, got: usize) -> Result<()> {
    if fit {
        return Ok(());
    }
    Err(Error::ShapeMismatch {
        what: "band_eig buffers",
        expected: band_eig_req(n, b),
        got,
    })
}

/// The half-bandwidth `b` checked against [`MAX_BAND`] and clamped to `1..=n`.
fn half_bandwidth(n: usize, b: usize) -> Result<usize> {
    if b > MAX_BAND {
        return Err(Error::InvalidParameter {
            what: "band_eig: half-bandwidth above MAX_BAND",
        });
    }
    Ok(b.clamp(1, n))
}

/// Reduces the symmetric band matrix `t` (row-major `n × n`, both triangles, zero outside
/// the half-bandwidth `b`) to tridiagonal form in place by Givens rotations `t ← G t Gᵀ`:
/// for `k = b, …, 2`, each entry `(j + k, j)` is zeroed by a rotation of rows and columns
/// `(j + k − 1, j + k)`, and the bulge it creates at `(j + 2k, j + k − 1)` is chased down
/// the band by rotations `k` rows apart. Each rotation touches only the indices within
/// `k + 1` of its plane.
#[inline(never)]
fn tridiagonalize(t: &mut [f64], n: usize, b: usize) {
    for k in (2..=b.min(n.saturating_sub(1))).rev() {
        for j in 0..n - k {
            // Zero (p, col) against (p − 1, col).
            let (mut p, mut col) = (j + k, j);
            while p < n {
                let (x, y) = (t[(p - 1) * n + col], t[p * n + col]);
                if y == 0.0 {
                    break;
                }
                let m = libm::fabs(x).max(libm::fabs(y));
                let r = if m > 1e-150 && m < 1e150 {
                    libm::sqrt(x * x + y * y)
                } else {
                    libm::hypot(x, y)
                };
                let (c, s) = (x / r, y / r);
                rotate_sym(t, n, p - 1, c, s, k);
                t[p * n + col] = 0.0;
                t[col * n + p] = 0.0;
                // The bulge at (p + k, p − 1).
                col = p - 1;
                p += k;
            }
        }
    }
}

/// `t ← G t Gᵀ` for the rotation `G` of the plane `(q, q + 1)`: rows `q, q + 1` become
/// `c·r_q + s·r_{q+1}` and `−s·r_q + c·r_{q+1}` (and the columns likewise), over the
/// indices within `k + 2` of the plane (where band and bulge can be nonzero).
fn rotate_sym(t: &mut [f64], n: usize, q: usize, c: f64, s: f64, k: usize) {
    let lo = q.saturating_sub(k + 1);
    let hi = (q + k + 3).min(n);
    // Rows q and q+1 (and symmetrically the columns), except the 2 × 2 block.
    for i in lo..hi {
        if i == q || i == q + 1 {
            continue;
        }
        let (x, y) = (t[q * n + i], t[(q + 1) * n + i]);
        let (u, v) = (c * x + s * y, c * y - s * x);
        t[q * n + i] = u;
        t[(q + 1) * n + i] = v;
        t[i * n + q] = u;
        t[i * n + q + 1] = v;
    }
    let (a, bq, d) = (t[q * n + q], t[q * n + q + 1], t[(q + 1) * n + q + 1]);
    let aa = c * c * a + 2.0 * c * s * bq + s * s * d;
    let dd = s * s * a - 2.0 * c * s * bq + c * c * d;
    let bb = (c * c - s * s) * bq + c * s * (d - a);
    t[q * n + q] = aa;
    t[(q + 1) * n + q + 1] = dd;
    t[q * n + q + 1] = bb;
    t[(q + 1) * n + q] = bb;
}

/// Calls `f::<B, {2B + 1}>(args)` for the half-bandwidth `b` (1 to [`MAX_BAND`], checked
/// by the public functions).
macro_rules! with_band {
    ($b:expr, $f:ident($($a:expr),*)) => {
        match $b {
            1 => $f::<1, 3>($($a),*),
            2 => $f::<2, 5>($($a),*),
            3 => $f::<3, 7>($($a),*),
            4 => $f::<4, 9>($($a),*),
            5 => $f::<5, 11>($($a),*),
            6 => $f::<6, 13>($($a),*),
            7 => $f::<7, 15>($($a),*),
            8 => $f::<8, 17>($($a),*),
            _ => unreachable!("band_eig checks b ≤ MAX_BAND"),
        }
    };
}

/// Widest band [`band_eig`] factors with its fixed-size window (wider bands take the
/// caller's dense path).
pub const MAX_BAND: usize = 8;

/// LU with partial pivoting of `t − λI` (`t` band with half-bandwidth `b ≤ MAX_BAND`),
/// eliminating in a window of the `b + 1` candidate rows, each held over the columns
/// `j..=j+2b` of step `j`. The factors, per row `j` (`w = 2b + 1` columns): `U`'s row
/// `lu[j·w..(j+1)·w]` (columns `j..=j+2b`; the row exchanges widen `U` to `2b`
/// superdiagonals), `b` multipliers in `lu[n·w + j·b..]`, and in `piv[2j]` the row exchanged
/// with `j`, in `piv[2j + 1]` the pivot's reciprocal. Pivots smaller than `tiny` become
/// `±tiny`.
fn band_lu(t: &[f64], n: usize, b: usize, lam: f64, tiny: f64, lu: &mut [f64], piv: &mut [f64]) {
    with_band!(b, band_lu_fixed(t, n, lam, tiny, lu, piv))
}

/// [`band_lu`] for a half-bandwidth `B` known at compile time (`W = 2B + 1`).
#[inline(always)]
fn band_lu_fixed<const B: usize, const W: usize>(
    t: &[f64],
    n: usize,
    lam: f64,
    tiny: f64,
    lu: &mut [f64],
    piv: &mut [f64],
) {
    let (ur, lr) = lu.split_at_mut(n * W);
    // Row i of t − λI (its columns i−B..=i+B from `first` on) into a window row whose
    // index 0 is column `first`.
    let load = |i: usize, first: usize| -> [f64; W] {
        let mut row = [0.0; W];
        if i < n {
            for c in i.saturating_sub(B).max(first)..(i + B + 1).min(n) {
                row[c - first] = t[i * n + c] - if c == i { lam } else { 0.0 };
            }
        }
        row
    };
    let mut win = [[0.0f64; W]; 9];
    for (r, row) in win.iter_mut().enumerate().take(B + 1) {
        *row = load(r, 0);
    }
    for j in 0..n {
        let km = B.min(n - 1 - j);
        let mut jp = 0;
        for r in 1..=km {
            if libm::fabs(win[r][0]) > libm::fabs(win[jp][0]) {
                jp = r;
            }
        }
        piv[2 * j] = (j + jp) as f64;
        win.swap(0, jp);
        let mut pivot = win[0][0];
        if libm::fabs(pivot) < tiny {
            pivot = libm::copysign(tiny, pivot);
            win[0][0] = pivot;
        }
        let inv = 1.0 / pivot;
        piv[2 * j + 1] = inv;
        let top = win[0];
        let mults = &mut lr[j * B..(j + 1) * B];
        for r in 1..=B {
            let l = if r <= km { win[r][0] * inv } else { 0.0 };
            mults[r - 1] = l;
            for c in 1..W {
                win[r][c] -= l * top[c];
            }
        }
        ur[j * W..(j + 1) * W].copy_from_slice(&top);
        // Next step: rows j+1..=j+B shift one column left, row j+B+1 comes in.
        for r in 0..B {
            let mut next = [0.0; W];
            next[..W - 1].copy_from_slice(&win[r + 1][1..]);
            win[r] = next;
        }
        win[B] = load(j + B + 1, j + 1);
    }
}

/// Solves `(t − λI) x = rhs` in place with the factors of [`band_lu`].
fn band_solve(lu: &[f64], n: usize, b: usize, piv: &[f64], x: &mut [f64]) {
    with_band!(b, band_solve_fixed(lu, n, piv, x))
}

/// [`band_solve`] for a half-bandwidth `B` known at compile time (`W = 2B + 1`).
#[inline(always)]
fn band_solve_fixed<const B: usize, const W: usize>(
    lu: &[f64],
    n: usize,
    piv: &[f64],
    x: &mut [f64],
) {
    let (ur, lr) = lu.split_at(n * W);
    // `x` padded by 2B zeros on the right: every row's sums have fixed length.
    let x = &mut x[..n];
    for j in 0..n {
        let p = piv[2 * j] as usize;
        if p != j {
            x.swap(j, p);
        }
        let xj = x[j];
        for (xr, &l) in x[j + 1..].iter_mut().zip(&lr[j * B..(j + 1) * B]) {
            *xr -= l * xj;
        }
    }
    for j in (0..n).rev() {
        // Four partial sums (independent chains).
        let u = &ur[j * W + 1..(j + 1) * W];
        let mut acc = [0.0f64; 4];
        for (t, (&ut, &xc)) in u.iter().zip(&x[j + 1..]).enumerate() {
            acc[t % 4] += ut * xc;
        }
        x[j] = (x[j] - ((acc[0] + acc[1]) + (acc[2] + acc[3]))) * piv[2 * j + 1];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dense::sym_eig;
    use alloc::vec::Vec;

    /// `band_eig` on `a` against `sym_eig`: eigenvalues to 1e-13 of the largest, the
    /// wanted vectors' residuals and mutual orthogonality at rounding level.
    fn check(a: &[f64], n: usize, b: usize, want: &[usize]) {
        let mut full = a.to_vec();
        let mut d0 = alloc::vec![0.0; n];
        let mut e = alloc::vec![0.0; n];
        sym_eig(&mut full, n, &mut d0, &mut e).unwrap();
        let mut d = alloc::vec![0.0; n];
        let wf: Vec<f64> = want.iter().map(|&j| j as f64).collect();
        let mut out = alloc::vec![f64::NAN; want.len() * n];
        let mut w = alloc::vec![0.0; band_eig_req(n, b)];
        band_eig(a, n, b, &mut d, &wf, &mut out, &mut w).unwrap();
        // Split in two halves (on two threads with the `parallel` feature): the same bits.
        let mut out2 = alloc::vec![f64::NAN; want.len() * n];
        band_eig_values(a, n, b, &mut d, &mut w).unwrap();
        band_eig_vectors(n, b, &d, &wf, &mut out2, &mut w, 2).unwrap();
        assert!(out
            .iter()
            .zip(&out2)
            .all(|(x, y)| x.to_bits() == y.to_bits()));
        let amax = a.iter().fold(0.0f64, |m, x| m.max(x.abs())).max(1e-300);
        for i in 0..n {
            assert!(
                (d[i] - d0[i]).abs() <= 1e-13 * amax,
                "n={n} b={b} i={i}: {} vs {}",
                d[i],
                d0[i]
            );
        }
        for (p, &j) in want.iter().enumerate() {
            let v = &out[p * n..(p + 1) * n];
            for i in 0..n {
                let av: f64 = (0..n).map(|k| a[i * n + k] * v[k]).sum();
                let r = (av - d[j] * v[i]).abs() / amax;
                assert!(r < 1e-13, "n={n} b={b} j={j}: residual {r:e}");
            }
            for (q, &jq) in want.iter().enumerate() {
                let g: f64 = (0..n).map(|r| v[r] * out[q * n + r]).sum();
                let target = if q == p { 1.0 } else { 0.0 };
                assert!((g - target).abs() < 1e-13, "n={n} b={b} ({j},{jq}): {g:e}");
            }
        }
    }

    #[test]
    fn band_matrices_match_the_dense_decomposition() {
        let mut s = 4242u64;
        let mut rnd = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for (n, b) in [
            (1usize, 1usize),
            (2, 1),
            (5, 4),
            (9, 2),
            (40, 1),
            (60, 4),
            (150, 4),
            (101, 3),
        ] {
            let mut a = alloc::vec![0.0; n * n];
            for i in 0..n {
                for j in 0..=i {
                    let x = if i - j <= b { rnd() } else { 1e-17 * rnd() };
                    a[i * n + j] = x;
                    a[j * n + i] = x;
                }
            }
            assert!(is_banded(&a, n, b));
            let want: Vec<usize> = (0..n).filter(|j| j % 3 != 1 || *j + 4 > n).rev().collect();
            check(&a, n, b, &want);
        }
        // Repeated eigenvalues: three equal tridiagonal blocks (and so a band matrix whose
        // eigenvalues all have multiplicity 3), and a diagonal matrix with a cluster.
        let n = 24;
        let mut a = alloc::vec![0.0; n * n];
        for blk in 0..3 {
            for i in 0..8usize {
                for j in 0..8usize {
                    let x = if i == j {
                        2.0
                    } else if i.abs_diff(j) == 1 {
                        -1.0
                    } else {
                        0.0
                    };
                    a[(blk * 8 + i) * n + blk * 8 + j] = x;
                }
            }
        }
        check(&a, n, 2, &(0..n).collect::<Vec<_>>());
        check(&a, n, 1, &[23, 0, 1, 2, 9, 10, 11]);
        let mut a = alloc::vec![0.0; 36];
        for (i, v) in [1.0, 1.0 + 1e-14, 1.0 + 2e-14, -3.0, 5.0, 1.0]
            .iter()
            .enumerate()
        {
            a[i * 6 + i] = *v;
        }
        check(&a, 6, 2, &[0, 1, 2, 3, 4, 5]);
        // The zero matrix.
        check(&alloc::vec![0.0; 16], 4, 2, &[0, 3]);
        // Not banded.
        let mut a = alloc::vec![0.0; 16];
        a[3] = 1.0;
        a[12] = 1.0;
        assert!(!is_banded(&a, 4, 2));
    }
}
