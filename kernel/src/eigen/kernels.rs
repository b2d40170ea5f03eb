//! Dense kernels of the Lanczos iteration on column-major blocks of vectors, processed in
//! row chunks that stay in cache. On x86-64 with the `std` feature the CPU is queried at
//! run time: real `f64` blocks of four vectors use AVX-512F kernels register-blocked over
//! four basis columns where the CPU has them, and AVX2+FMA kernels where it has not (the
//! projection register-blocked over two basis columns, the subtraction summing each group
//! of eight basis columns' correction of an 8-row tile in registers; an AMD EPYC without
//! AVX-512, 5k-vertex FAUST_r, 128 pairs: `duofm spectrum` in all, medians of interleaved
//! runs, 0.181 → 0.155 s and 0.116 → 0.113 s); other real blocks explicit AVX2+FMA kernels
//! (four vectors per pass over a basis column), complex ones the portable code compiled
//! for AVX-512 or AVX2 ([`multiversion!`](crate::multiversion)); wasm32 with `simd128` has
//! the same explicit kernels in `simd128` (one driver, [`project_blocks`] /
//! [`subtract_blocks`], over both instruction sets' inner loops); everything else (and
//! `no_std`) uses the portable code.
//!
//! - [`project`]: `H = Vᴴ X` (`p × b`), `p` basis columns against `b` vectors;
//! - [`subtract`]: `X ← X − V H`;
//! - [`combine_gemm`]: `Y[:, q] = Σ_i V[:, i] · S[i, col_of(q)]` (Ritz vectors, restarts).
//!
//! In `project` and `subtract` each basis column is read once per chunk and reused for all
//! `b` vectors, so memory traffic on `V` is one pass per call. `combine_gemm` is a packed
//! matrix product ([`crate::dense::gemm`], with its AVX-512 / AVX2 / `simd128` `f64`
//! micro-kernels): `Yᵀ = S_selᵀ Vᵀ` on a row chunk, complex `V` read as interleaved reals
//! (`S` is real), so the thick restart's `V S` (`2 n m l` flops) runs at GEMM speed.

use crate::dense::gemm::{gemm, MatMut, MatRef};
use crate::error::Result;
use crate::multiversion::multiversion;
use crate::scalar::Scalar;

/// Scalars of `x` as reals: `f64` itself, or a complex number's `(re, im)` pairs.
fn reals<T: Scalar<Real = f64>>(x: &[T]) -> &[f64] {
    let f = if T::COMPLEX { 2 } else { 1 };
    // Every `Scalar` with `Real = f64` in this crate is `f64` or `Complex64` (`repr(C)`,
    // two `f64`); the asserts keep that assumption checked.
    assert!(
        core::mem::size_of::<T>() == 8 * f && core::mem::align_of::<T>() == 8,
        "scalar layout"
    );
    // SAFETY: T is f64 or a repr(C) pair of f64 (checked size and alignment above).
    unsafe { core::slice::from_raw_parts(x.as_ptr() as *const f64, x.len() * f) }
}

fn reals_mut<T: Scalar<Real = f64>>(x: &mut [T]) -> &mut [f64] {
    let f = if T::COMPLEX { 2 } else { 1 };
    assert!(
        core::mem::size_of::<T>() == 8 * f && core::mem::align_of::<T>() == 8,
        "scalar layout"
    );
    // SAFETY: as in `reals`.
    unsafe { core::slice::from_raw_parts_mut(x.as_mut_ptr() as *mut f64, x.len() * f) }
}

/// Rows `[r0, r1)` of `Y[:, q] = Σ_{i<m} V[:, i] · sel[q·m + i]` (`q < ncols`; `sel` is the
/// chosen columns of `S`, transposed: `ncols × m` row-major), written to `out[q·out_ld ..]`
/// (chunk-local rows). `work` holds [`crate::dense::gemm_req`] reals.
#[allow(clippy::too_many_arguments)]
pub(crate) fn combine_gemm<T: Scalar<Real = f64>>(
    v: &[T],
    n: usize,
    m: usize,
    sel: &[f64],
    ncols: usize,
    out: &mut [T],
    out_ld: usize,
    r0: usize,
    r1: usize,
    work: &mut [f64],
) -> Result<()> {
    let f = if T::COMPLEX { 2 } else { 1 };
    let (vr, or) = (reals(v), reals_mut(out));
    let rows = f * (r1 - r0);
    let b = MatRef::new(&vr[f * r0..], m, rows, f * n, 1)?;
    let a = MatRef::row_major(&sel[..ncols * m], ncols, m)?;
    let c = MatMut::new(or, ncols, rows, f * out_ld)?;
    gemm(1.0, a, b, 0.0, c, work)
}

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

multiversion! {
    /// [`project_impl`] compiled for the CPU's instruction set.
    fn project_auto<T: Scalar<Real = f64>>(
        v: &[T], n: usize, p: usize, x: &[T], b: usize, h: &mut [T],
    ) => project_impl
}

multiversion! {
    /// [`subtract_impl`] compiled for the CPU's instruction set.
    fn subtract_auto<T: Scalar<Real = f64>>(
        v: &[T], n: usize, p: usize, h: &[T], b: usize, x: &mut [T],
    ) => subtract_impl
}

/// The two inner loops of the explicit real-`f64` kernels, one implementation per
/// instruction set; [`project_blocks`] and [`subtract_blocks`] drive them.
#[cfg(any(
    all(feature = "std", target_arch = "x86_64"),
    all(target_arch = "wasm32", target_feature = "simd128")
))]
trait Dot4Axpy4 {
    /// `out[c] = Σ_r a[r]·x_c[r]` for the first `nx` of up to 4 vectors `x_c` of length
    /// `len`.
    ///
    /// # Safety
    /// `a` and each of the first `nx` pointers of `xs` must be readable for `len` values,
    /// and the CPU must support the implementation's instructions.
    unsafe fn dot4(a: *const f64, xs: [*const f64; 4], nx: usize, len: usize, out: &mut [f64; 4]);
    /// `y_c[r] += coef[c]·a[r]` for the first `ny` of up to 4 vectors `y_c` of length `len`.
    ///
    /// # Safety
    /// `a` must be readable and the first `ny` pointers of `ys` writable for `len` values,
    /// not overlapping `a`; the CPU must support the implementation's instructions.
    unsafe fn axpy4(a: *const f64, ys: [*mut f64; 4], coef: [f64; 4], ny: usize, len: usize);
}

/// `h[i*b + c] = V_iᵀ x_c` with `K`'s inner loops: each basis column is read once per row
/// chunk for four vectors at a time.
///
/// # Safety
/// The CPU must support `K`'s instructions.
#[cfg(any(
    all(feature = "std", target_arch = "x86_64"),
    all(target_arch = "wasm32", target_feature = "simd128")
))]
#[inline(always)]
unsafe fn project_blocks<K: Dot4Axpy4>(
    v: &[f64],
    n: usize,
    p: usize,
    x: &[f64],
    b: usize,
    h: &mut [f64],
) {
    assert!(v.len() >= p * n && x.len() >= b * n && h.len() >= p * b);
    h[..p * b].fill(0.0);
    let mut r0 = 0;
    while r0 < n {
        let len = (n - r0).min(CHUNK);
        for i in 0..p {
            let a = v[i * n + r0..].as_ptr();
            let mut c0 = 0;
            while c0 < b {
                let nx = (b - c0).min(4);
                let mut xs = [x.as_ptr(); 4];
                for t in 0..nx {
                    xs[t] = x[(c0 + t) * n + r0..].as_ptr();
                }
                let mut out = [0.0; 4];
                // SAFETY: every row range r0..r0+len of a column is inside its slice (the
                // lengths are checked above); the caller vouches for the instructions.
                unsafe { K::dot4(a, xs, nx, len, &mut out) };
                for t in 0..nx {
                    h[i * b + c0 + t] += out[t];
                }
                c0 += nx;
            }
        }
        r0 += len;
    }
}

/// `x_c −= Σ_i V_i h[i*b + c]` with `K`'s inner loops.
///
/// # Safety
/// The CPU must support `K`'s instructions.
#[cfg(any(
    all(feature = "std", target_arch = "x86_64"),
    all(target_arch = "wasm32", target_feature = "simd128")
))]
#[inline(always)]
unsafe fn subtract_blocks<K: Dot4Axpy4>(
    v: &[f64],
    n: usize,
    p: usize,
    h: &[f64],
    b: usize,
    x: &mut [f64],
) {
    assert!(v.len() >= p * n && x.len() >= b * n && h.len() >= p * b);
    // Every pointer into `x` derives from this one (a fresh `&mut x[..]` per vector would
    // invalidate the others under Stacked Borrows; found by miri).
    let xp = x.as_mut_ptr();
    let mut r0 = 0;
    while r0 < n {
        let len = (n - r0).min(CHUNK);
        for i in 0..p {
            let a = v[i * n + r0..].as_ptr();
            let mut c0 = 0;
            while c0 < b {
                let ny = (b - c0).min(4);
                let mut ys = [xp; 4];
                let mut coef = [0.0; 4];
                for t in 0..ny {
                    // SAFETY: (c0 + t)·n + r0 + len ≤ b·n ≤ x.len() (asserted above).
                    ys[t] = unsafe { xp.add((c0 + t) * n + r0) };
                    coef[t] = -h[i * b + c0 + t];
                }
                // SAFETY: as in `project_blocks`; `x` and `v` are distinct slices.
                unsafe { K::axpy4(a, ys, coef, ny, len) };
                c0 += ny;
            }
        }
        r0 += len;
    }
}

/// Reinterprets real-`f64` slices (the only `Scalar<Real = f64>` that is not complex).
#[cfg(all(feature = "std", target_arch = "x86_64"))]
fn as_f64<T: Scalar<Real = f64>>(x: &[T]) -> Option<&[f64]> {
    if core::any::TypeId::of::<T>() == core::any::TypeId::of::<f64>() {
        // SAFETY: T is f64.
        Some(unsafe { core::slice::from_raw_parts(x.as_ptr() as *const f64, x.len()) })
    } else {
        None
    }
}

#[cfg(all(feature = "std", target_arch = "x86_64"))]
fn as_f64_mut<T: Scalar<Real = f64>>(x: &mut [T]) -> Option<&mut [f64]> {
    if core::any::TypeId::of::<T>() == core::any::TypeId::of::<f64>() {
        // SAFETY: T is f64.
        Some(unsafe { core::slice::from_raw_parts_mut(x.as_mut_ptr() as *mut f64, x.len()) })
    } else {
        None
    }
}

/// Explicit AVX2 + FMA kernels for real `f64` blocks.
#[cfg(all(feature = "std", target_arch = "x86_64"))]
mod fma {
    use super::CHUNK;
    use core::arch::x86_64::*;

    pub(super) fn available() -> bool {
        std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma")
    }

    #[inline(always)]
    unsafe fn hsum(v: __m256d) -> f64 {
        let lo = _mm256_castpd256_pd128(v);
        let hi = _mm256_extractf128_pd(v, 1);
        let s = _mm_add_pd(lo, hi);
        let t = _mm_unpackhi_pd(s, s);
        _mm_cvtsd_f64(_mm_add_sd(s, t))
    }

    /// `out[c] = Σ_r a[r]·x_c[r]` for up to 4 vectors `x_c` of length `len`.
    #[target_feature(enable = "avx2,fma")]
    unsafe fn dot4(a: *const f64, xs: [*const f64; 4], nx: usize, len: usize, out: &mut [f64; 4]) {
        unsafe {
            let mut acc = [_mm256_setzero_pd(); 8];
            let mut r = 0;
            while r + 8 <= len {
                let a0 = _mm256_loadu_pd(a.add(r));
                let a1 = _mm256_loadu_pd(a.add(r + 4));
                for c in 0..4 {
                    if c < nx {
                        acc[2 * c] = _mm256_fmadd_pd(a0, _mm256_loadu_pd(xs[c].add(r)), acc[2 * c]);
                        acc[2 * c + 1] =
                            _mm256_fmadd_pd(a1, _mm256_loadu_pd(xs[c].add(r + 4)), acc[2 * c + 1]);
                    }
                }
                r += 8;
            }
            for c in 0..nx {
                let mut s = hsum(_mm256_add_pd(acc[2 * c], acc[2 * c + 1]));
                for q in r..len {
                    s += *a.add(q) * *xs[c].add(q);
                }
                out[c] = s;
            }
        }
    }

    /// `y_c[r] += coef[c]·a[r]` for up to 4 vectors `y_c` of length `len`.
    #[target_feature(enable = "avx2,fma")]
    unsafe fn axpy4(a: *const f64, ys: [*mut f64; 4], coef: [f64; 4], ny: usize, len: usize) {
        unsafe {
            let k = [
                _mm256_set1_pd(coef[0]),
                _mm256_set1_pd(coef[1]),
                _mm256_set1_pd(coef[2]),
                _mm256_set1_pd(coef[3]),
            ];
            let mut r = 0;
            while r + 4 <= len {
                let av = _mm256_loadu_pd(a.add(r));
                for c in 0..4 {
                    if c < ny {
                        let y = _mm256_loadu_pd(ys[c].add(r));
                        _mm256_storeu_pd(ys[c].add(r), _mm256_fmadd_pd(av, k[c], y));
                    }
                }
                r += 4;
            }
            for q in r..len {
                for c in 0..ny {
                    *ys[c].add(q) += coef[c] * *a.add(q);
                }
            }
        }
    }

    /// The explicit AVX2 + FMA inner loops.
    pub(super) struct Fma;

    impl super::Dot4Axpy4 for Fma {
        #[inline(always)]
        unsafe fn dot4(
            a: *const f64,
            xs: [*const f64; 4],
            nx: usize,
            len: usize,
            out: &mut [f64; 4],
        ) {
            // SAFETY: forwarded from the caller.
            unsafe { dot4(a, xs, nx, len, out) }
        }
        #[inline(always)]
        unsafe fn axpy4(a: *const f64, ys: [*mut f64; 4], coef: [f64; 4], ny: usize, len: usize) {
            // SAFETY: forwarded from the caller.
            unsafe { axpy4(a, ys, coef, ny, len) }
        }
    }

    /// `h[i*4 + c] = V_iᵀ x_c` for `c < 4`, register-blocked over two basis columns: per
    /// 4-row tile, 4 loads of the vectors and 2 of the basis feed 8 fused multiply-adds
    /// into 8 accumulators (the [`dot4`] loop does 8 per 10 loads). An odd last column
    /// runs [`dot4`].
    ///
    /// # Safety
    /// The CPU must support AVX2 and FMA.
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn project4(v: &[f64], n: usize, p: usize, x: &[f64], h: &mut [f64]) {
        assert!(v.len() >= p * n && x.len() >= 4 * n && h.len() >= 4 * p);
        h[..4 * p].fill(0.0);
        let p2 = p - p % 2;
        let mut r0 = 0;
        while r0 < n {
            let len = (n - r0).min(CHUNK);
            let tiles = len - len % 4;
            let xs: [*const f64; 4] = core::array::from_fn(|c| x[c * n + r0..].as_ptr());
            let mut i = 0;
            while i < p2 {
                let vs: [*const f64; 2] = core::array::from_fn(|t| v[(i + t) * n + r0..].as_ptr());
                // SAFETY: rows r0..r0+len of every column are in bounds (checked above).
                unsafe {
                    let mut acc = [[_mm256_setzero_pd(); 4]; 2];
                    let mut r = 0;
                    while r < tiles {
                        let xv: [__m256d; 4] =
                            core::array::from_fn(|c| _mm256_loadu_pd(xs[c].add(r)));
                        for t in 0..2 {
                            let a = _mm256_loadu_pd(vs[t].add(r));
                            for c in 0..4 {
                                acc[t][c] = _mm256_fmadd_pd(a, xv[c], acc[t][c]);
                            }
                        }
                        r += 4;
                    }
                    for t in 0..2 {
                        for c in 0..4 {
                            let mut s = hsum(acc[t][c]);
                            for q in tiles..len {
                                s += *vs[t].add(q) * *xs[c].add(q);
                            }
                            h[(i + t) * 4 + c] += s;
                        }
                    }
                }
                i += 2;
            }
            if p2 < p {
                let mut out = [0.0; 4];
                // SAFETY: as above; the caller vouches for the instructions.
                unsafe { dot4(v[p2 * n + r0..].as_ptr(), xs, 4, len, &mut out) };
                for c in 0..4 {
                    h[p2 * 4 + c] += out[c];
                }
            }
            r0 += len;
        }
    }

    /// `x_c −= Σ_i V_i h[i*4 + c]` for `c < 4`, in groups of 8 basis columns: for each
    /// group and 8-row tile the group's correction of the four vectors is summed in 8
    /// registers and subtracted once (per basis column, 2 loads and 4 broadcasts feed 8
    /// fused multiply-adds; the vectors are loaded and stored once per group instead of
    /// once per column pair, and 8 basis columns are streamed at a time: 256 basis columns
    /// of 5 000 rows, 23 → 37 GFLOP/s on an AMD EPYC). Row tails run a scalar loop.
    ///
    /// # Safety
    /// The CPU must support AVX2 and FMA.
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn subtract4(v: &[f64], n: usize, p: usize, h: &[f64], x: &mut [f64]) {
        const GROUP: usize = 8;
        assert!(v.len() >= p * n && x.len() >= 4 * n && h.len() >= 4 * p);
        let xp = x.as_mut_ptr();
        let vp = v.as_ptr();
        let tiles = n - n % 8;
        let mut g0 = 0;
        while g0 < p {
            let g1 = (g0 + GROUP).min(p);
            let mut r = 0;
            while r < tiles {
                // SAFETY: rows r..r+8 of every column and vector are in bounds (checked above);
                // `x` and `v` are distinct slices.
                unsafe {
                    let mut acc = [[_mm256_setzero_pd(); 2]; 4];
                    for i in g0..g1 {
                        let col = vp.add(i * n + r);
                        let a0 = _mm256_loadu_pd(col);
                        let a1 = _mm256_loadu_pd(col.add(4));
                        for c in 0..4 {
                            let k = _mm256_broadcast_sd(h.get_unchecked(i * 4 + c));
                            acc[c][0] = _mm256_fmadd_pd(a0, k, acc[c][0]);
                            acc[c][1] = _mm256_fmadd_pd(a1, k, acc[c][1]);
                        }
                    }
                    for c in 0..4 {
                        let y = xp.add(c * n + r);
                        _mm256_storeu_pd(y, _mm256_sub_pd(_mm256_loadu_pd(y), acc[c][0]));
                        let y = y.add(4);
                        _mm256_storeu_pd(y, _mm256_sub_pd(_mm256_loadu_pd(y), acc[c][1]));
                    }
                }
                r += 8;
            }
            g0 = g1;
        }
        for q in tiles..n {
            for c in 0..4 {
                let mut s = 0.0;
                for i in 0..p {
                    s += v[i * n + q] * h[i * 4 + c];
                }
                x[c * n + q] -= s;
            }
        }
    }

    /// `h[i*b + c] = V_iᵀ x_c`.
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn project(
        v: &[f64],
        n: usize,
        p: usize,
        x: &[f64],
        b: usize,
        h: &mut [f64],
    ) {
        // SAFETY: this function runs with AVX2 and FMA enabled.
        unsafe { super::project_blocks::<Fma>(v, n, p, x, b, h) }
    }

    /// `x_c −= Σ_i V_i h[i*b + c]`.
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn subtract(
        v: &[f64],
        n: usize,
        p: usize,
        h: &[f64],
        b: usize,
        x: &mut [f64],
    ) {
        // SAFETY: this function runs with AVX2 and FMA enabled.
        unsafe { super::subtract_blocks::<Fma>(v, n, p, h, b, x) }
    }
}

/// AVX-512F kernels for real `f64` blocks of exactly four vectors, register-blocked over
/// four basis columns: per 8-row tile, 4 loads of the vectors and 4 of the basis feed 16
/// fused multiply-adds (the [`fma`] kernels do 4 per 5 loads and 4 stores), and the 16
/// coefficients of a column group stay in registers (5k-vertex FAUST_r, 128 pairs: the whole
/// spectrum 10 % faster, best of 8 runs). Columns beyond a multiple of 4 and row tails run
/// scalar loops.
#[cfg(all(feature = "std", target_arch = "x86_64"))]
mod avx512 {
    use super::CHUNK;
    use core::arch::x86_64::*;

    pub(super) fn available() -> bool {
        std::is_x86_feature_detected!("avx512f")
    }

    /// `h[i*4 + c] = V_iᵀ x_c` for `c < 4` (`x` column-major `n × 4`).
    ///
    /// # Safety
    /// The CPU must support AVX-512F.
    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn project4(v: &[f64], n: usize, p: usize, x: &[f64], h: &mut [f64]) {
        assert!(v.len() >= p * n && x.len() >= 4 * n && h.len() >= 4 * p);
        h[..4 * p].fill(0.0);
        let p4 = p - p % 4;
        let mut r0 = 0;
        while r0 < n {
            let len = (n - r0).min(CHUNK);
            let tiles = len - len % 8;
            let xs: [*const f64; 4] = core::array::from_fn(|c| x[c * n + r0..].as_ptr());
            let mut i = 0;
            while i < p4 {
                let vs: [*const f64; 4] = core::array::from_fn(|t| v[(i + t) * n + r0..].as_ptr());
                // SAFETY: rows r0..r0+len of every column are in bounds (checked above).
                unsafe {
                    let mut acc = [[_mm512_setzero_pd(); 4]; 4];
                    let mut r = 0;
                    while r < tiles {
                        let xv: [__m512d; 4] =
                            core::array::from_fn(|c| _mm512_loadu_pd(xs[c].add(r)));
                        for t in 0..4 {
                            let a = _mm512_loadu_pd(vs[t].add(r));
                            for c in 0..4 {
                                acc[t][c] = _mm512_fmadd_pd(a, xv[c], acc[t][c]);
                            }
                        }
                        r += 8;
                    }
                    for t in 0..4 {
                        for c in 0..4 {
                            let mut s = _mm512_reduce_add_pd(acc[t][c]);
                            for q in tiles..len {
                                s += *vs[t].add(q) * *xs[c].add(q);
                            }
                            h[(i + t) * 4 + c] += s;
                        }
                    }
                }
                i += 4;
            }
            for i in p4..p {
                for c in 0..4 {
                    let mut s = 0.0;
                    for q in 0..len {
                        s += v[i * n + r0 + q] * x[c * n + r0 + q];
                    }
                    h[i * 4 + c] += s;
                }
            }
            r0 += len;
        }
    }

    /// `x_c −= Σ_i V_i h[i*4 + c]` for `c < 4`.
    ///
    /// # Safety
    /// The CPU must support AVX-512F.
    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn subtract4(v: &[f64], n: usize, p: usize, h: &[f64], x: &mut [f64]) {
        assert!(v.len() >= p * n && x.len() >= 4 * n && h.len() >= 4 * p);
        let p4 = p - p % 4;
        let mut r0 = 0;
        while r0 < n {
            let len = (n - r0).min(CHUNK);
            let tiles = len - len % 8;
            let xp = x.as_mut_ptr();
            let mut i = 0;
            while i < p4 {
                let vs: [*const f64; 4] = core::array::from_fn(|t| v[(i + t) * n + r0..].as_ptr());
                // SAFETY: as in `project4`; `x` and `v` are distinct slices.
                unsafe {
                    let k: [[__m512d; 4]; 4] = core::array::from_fn(|t| {
                        core::array::from_fn(|c| _mm512_set1_pd(h[(i + t) * 4 + c]))
                    });
                    let mut r = 0;
                    while r < tiles {
                        let a: [__m512d; 4] =
                            core::array::from_fn(|t| _mm512_loadu_pd(vs[t].add(r)));
                        for c in 0..4 {
                            let y = xp.add(c * n + r0 + r);
                            let mut acc = _mm512_loadu_pd(y);
                            for t in 0..4 {
                                acc = _mm512_fnmadd_pd(a[t], k[t][c], acc);
                            }
                            _mm512_storeu_pd(y, acc);
                        }
                        r += 8;
                    }
                    for q in tiles..len {
                        for c in 0..4 {
                            let y = xp.add(c * n + r0 + q);
                            for t in 0..4 {
                                *y -= *vs[t].add(q) * h[(i + t) * 4 + c];
                            }
                        }
                    }
                }
                i += 4;
            }
            for i in p4..p {
                for c in 0..4 {
                    let coef = h[i * 4 + c];
                    for q in 0..len {
                        x[c * n + r0 + q] -= v[i * n + r0 + q] * coef;
                    }
                }
            }
            r0 += len;
        }
    }
}

/// wasm `simd128` kernels for real `f64` blocks (two lanes; wasm has no fused multiply-add,
/// so these are multiply-then-add).
#[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
mod simd128 {

    use core::arch::wasm32::*;

    /// `out[c] = Σ_r a[r]·x_c[r]` for up to 4 vectors `x_c` of length `len`.
    ///
    /// # Safety
    /// `a` and each of the first `nx` pointers of `xs` must be readable for `len` values.
    unsafe fn dot4(a: *const f64, xs: [*const f64; 4], nx: usize, len: usize, out: &mut [f64; 4]) {
        unsafe {
            let mut acc = [f64x2_splat(0.0); 8];
            let mut r = 0;
            while r + 4 <= len {
                let a0 = v128_load(a.add(r) as *const v128);
                let a1 = v128_load(a.add(r + 2) as *const v128);
                for c in 0..4 {
                    if c < nx {
                        let x0 = v128_load(xs[c].add(r) as *const v128);
                        let x1 = v128_load(xs[c].add(r + 2) as *const v128);
                        acc[2 * c] = f64x2_add(acc[2 * c], f64x2_mul(a0, x0));
                        acc[2 * c + 1] = f64x2_add(acc[2 * c + 1], f64x2_mul(a1, x1));
                    }
                }
                r += 4;
            }
            for c in 0..nx {
                let t = f64x2_add(acc[2 * c], acc[2 * c + 1]);
                let mut s = f64x2_extract_lane::<0>(t) + f64x2_extract_lane::<1>(t);
                for q in r..len {
                    s += *a.add(q) * *xs[c].add(q);
                }
                out[c] = s;
            }
        }
    }

    /// `y_c[r] += coef[c]·a[r]` for up to 4 vectors `y_c` of length `len`.
    ///
    /// # Safety
    /// `a` must be readable and the first `ny` pointers of `ys` writable for `len` values,
    /// not overlapping `a`.
    unsafe fn axpy4(a: *const f64, ys: [*mut f64; 4], coef: [f64; 4], ny: usize, len: usize) {
        unsafe {
            let k = [
                f64x2_splat(coef[0]),
                f64x2_splat(coef[1]),
                f64x2_splat(coef[2]),
                f64x2_splat(coef[3]),
            ];
            let mut r = 0;
            while r + 2 <= len {
                let av = v128_load(a.add(r) as *const v128);
                for c in 0..4 {
                    if c < ny {
                        let p = ys[c].add(r) as *mut v128;
                        v128_store(p, f64x2_add(v128_load(p), f64x2_mul(av, k[c])));
                    }
                }
                r += 2;
            }
            for q in r..len {
                for c in 0..ny {
                    *ys[c].add(q) += coef[c] * *a.add(q);
                }
            }
        }
    }

    /// The `simd128` inner loops.
    pub(super) struct Simd128;

    impl super::Dot4Axpy4 for Simd128 {
        #[inline(always)]
        unsafe fn dot4(
            a: *const f64,
            xs: [*const f64; 4],
            nx: usize,
            len: usize,
            out: &mut [f64; 4],
        ) {
            // SAFETY: forwarded from the caller.
            unsafe { dot4(a, xs, nx, len, out) }
        }
        #[inline(always)]
        unsafe fn axpy4(a: *const f64, ys: [*mut f64; 4], coef: [f64; 4], ny: usize, len: usize) {
            // SAFETY: forwarded from the caller.
            unsafe { axpy4(a, ys, coef, ny, len) }
        }
    }

    /// `h[i*b + c] = V_iᵀ x_c`.
    pub(super) fn project(v: &[f64], n: usize, p: usize, x: &[f64], b: usize, h: &mut [f64]) {
        // SAFETY: simd128 is enabled at compile time for this module.
        unsafe { super::project_blocks::<Simd128>(v, n, p, x, b, h) }
    }

    /// `x_c −= Σ_i V_i h[i*b + c]`.
    pub(super) fn subtract(v: &[f64], n: usize, p: usize, h: &[f64], b: usize, x: &mut [f64]) {
        // SAFETY: as in `project`.
        unsafe { super::subtract_blocks::<Simd128>(v, n, p, h, b, x) }
    }
}

/// Reinterprets real-`f64` slices (wasm32).
#[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
fn real_f64<T: Scalar<Real = f64>>(x: &[T]) -> Option<&[f64]> {
    (!T::COMPLEX).then(|| reals(x))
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
    {
        if let (Some(vf), Some(xf)) = (as_f64(v), as_f64(x)) {
            let hf = as_f64_mut(h).expect("same scalar type as v");
            if b == 4 && avx512::available() {
                // SAFETY: AVX-512F is available (checked at run time).
                return unsafe { avx512::project4(vf, n, p, xf, hf) };
            }
            if b == 4 && fma::available() {
                // SAFETY: AVX2 and FMA are available (checked at run time).
                return unsafe { fma::project4(vf, n, p, xf, hf) };
            }
            if fma::available() {
                // SAFETY: AVX2 and FMA are available (checked at run time).
                return unsafe { fma::project(vf, n, p, xf, b, hf) };
            }
        }
    }
    #[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
    if let (Some(vf), Some(xf)) = (real_f64(v), real_f64(x)) {
        return simd128::project(vf, n, p, xf, b, reals_mut(h));
    }
    project_auto(v, n, p, x, b, h)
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
    {
        if let (Some(vf), Some(hf)) = (as_f64(v), as_f64(h)) {
            let xf = as_f64_mut(x).expect("same scalar type as v");
            if b == 4 && avx512::available() {
                // SAFETY: AVX-512F is available (checked at run time).
                return unsafe { avx512::subtract4(vf, n, p, hf, xf) };
            }
            if b == 4 && fma::available() {
                // SAFETY: AVX2 and FMA are available (checked at run time).
                return unsafe { fma::subtract4(vf, n, p, hf, xf) };
            }
            if fma::available() {
                // SAFETY: AVX2 and FMA are available (checked at run time).
                return unsafe { fma::subtract(vf, n, p, hf, b, xf) };
            }
        }
    }
    #[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
    if let (Some(vf), Some(hf)) = (real_f64(v), real_f64(h)) {
        return simd128::subtract(vf, n, p, hf, b, reals_mut(x));
    }
    subtract_auto(v, n, p, h, b, x)
}

/// `out[i·ld + j] = Re(y_iᴴ x_j)` for the `k` columns `y_i` of `y` and the `c` columns `x_j`
/// of `x` (both column-major with `n` rows): one matrix product for real scalars,
/// [`project`] (then the real parts) for complex ones. `work` holds
/// [`crate::dense::gemm_req`] reals; `h` (complex only) `k·c` scalars.
#[allow(clippy::too_many_arguments)]
pub(crate) fn gram<T: Scalar<Real = f64>>(
    y: &[T],
    x: &[T],
    n: usize,
    k: usize,
    c: usize,
    out: &mut [f64],
    ld: usize,
    h: &mut [T],
    work: &mut [f64],
) -> Result<()> {
    if T::COMPLEX {
        project(y, n, k, x, c, h);
        for i in 0..k {
            for j in 0..c {
                out[i * ld + j] = h[i * c + j].re();
            }
        }
        return Ok(());
    }
    let (yf, xf) = (reals(y), reals(x));
    let a = MatRef::row_major(&yf[..k * n], k, n)?;
    let b = MatRef::new(&xf[..c * n], n, c, 1, n)?;
    gemm(1.0, a, b, 0.0, MatMut::new(out, k, c, ld)?, work)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_values::uniform as data;

    /// Whichever kernel the CPU gets (AVX-512 for blocks of 4, AVX2, portable) against the
    /// plain definition, across block widths, column counts off the 4-column groups and row
    /// counts off the 8-row tiles and the row chunks.
    #[test]
    fn project_and_subtract_match_the_definition() {
        // Under miri, fewer cases that still cross a tile edge and a row chunk (CHUNK = 256).
        let (ns, ps, bs): (&[usize], &[usize], &[usize]) = if cfg!(miri) {
            (&[1, 7, 261], &[0, 1, 5, 13], &[1, 4, 5])
        } else {
            (&[1, 7, 8, 300, 517], &[0, 1, 5, 8, 13], &[1, 2, 3, 4, 5])
        };
        for &n in ns {
            for &p in ps {
                for &b in bs {
                    let v = data(p * n, 1 + n as u64);
                    let x = data(b * n, 7 + p as u64);
                    let mut h = alloc::vec![0.0; p * b];
                    project(&v, n, p, &x, b, &mut h);
                    for i in 0..p {
                        for c in 0..b {
                            let want: f64 = (0..n).map(|r| v[i * n + r] * x[c * n + r]).sum();
                            assert!(
                                (h[i * b + c] - want).abs() <= 1e-12 * (1.0 + want.abs()),
                                "project n={n} p={p} b={b}: {} vs {want}",
                                h[i * b + c]
                            );
                        }
                    }
                    let mut y = x.clone();
                    subtract(&v, n, p, &h, b, &mut y);
                    for c in 0..b {
                        for r in 0..n {
                            let want = x[c * n + r]
                                - (0..p).map(|i| v[i * n + r] * h[i * b + c]).sum::<f64>();
                            assert!(
                                (y[c * n + r] - want).abs() <= 1e-12 * (1.0 + want.abs()),
                                "subtract n={n} p={p} b={b}"
                            );
                        }
                    }
                }
            }
        }
    }

    /// The AVX2 kernels for blocks of four, which a CPU with AVX-512 never reaches through
    /// [`project`]/[`subtract`], against the plain definition (odd column counts and row
    /// counts off the 4-row tiles and the row chunks included).
    #[cfg(all(feature = "std", target_arch = "x86_64"))]
    #[test]
    fn avx2_blocks_of_four_match_the_definition() {
        if !fma::available() {
            return;
        }
        for &n in &[1usize, 3, 4, 257, 517] {
            for &p in &[0usize, 1, 2, 7, 12] {
                let v = data(p * n, 3 + n as u64);
                let x = data(4 * n, 5 + p as u64);
                let mut h = alloc::vec![0.0; 4 * p];
                // SAFETY: AVX2 and FMA are available (checked above).
                unsafe { fma::project4(&v, n, p, &x, &mut h) };
                for i in 0..p {
                    for c in 0..4 {
                        let want: f64 = (0..n).map(|r| v[i * n + r] * x[c * n + r]).sum();
                        assert!(
                            (h[i * 4 + c] - want).abs() <= 1e-12 * (1.0 + want.abs()),
                            "project4 n={n} p={p}"
                        );
                    }
                }
                let mut y = x.clone();
                // SAFETY: as above.
                unsafe { fma::subtract4(&v, n, p, &h, &mut y) };
                for c in 0..4 {
                    for r in 0..n {
                        let want =
                            x[c * n + r] - (0..p).map(|i| v[i * n + r] * h[i * 4 + c]).sum::<f64>();
                        assert!(
                            (y[c * n + r] - want).abs() <= 1e-12 * (1.0 + want.abs()),
                            "subtract4 n={n} p={p}"
                        );
                    }
                }
            }
        }
    }
}
