//! General matrix multiply `C ← α·A·B + β·C` on strided views, cache-blocked and packed.
//!
//! The algorithm is the Goto/BLIS scheme: `B` is copied ("packed") one `KC × NC` block at a
//! time into panels of `NR` columns, `A` one `MC × KC` block at a time into panels of `MR`
//! rows, and a register-blocked *micro-kernel* multiplies one `MR × KC` panel by one
//! `KC × NR` panel into an `MR × NR` tile of accumulators. The packed `B` block stays in
//! the L2/L3 cache, the packed `A` block in L2, and the micro-kernel reads both
//! sequentially, so the arithmetic units, not memory, set the speed.
//!
//! Any operand may be transposed for free: a [`MatRef`] carries a row stride and a column
//! stride, and `A.t()` just swaps them; the packing routines read either layout.
//!
//! Micro-kernels (`f32`):
//! - x86-64 AVX-512F: `12 × 32` (24 zmm accumulators, FMA with broadcast operands);
//! - x86-64 AVX2 + FMA: `6 × 16` (12 ymm accumulators);
//! - wasm32 `simd128`: `6 × 8` (multiply-add on `f32x4`);
//! - portable: `4 × 4` in plain Rust.
//!
//! and for `f64`: AVX-512F `12 × 16`, AVX2 + FMA `6 × 8`, `simd128` `6 × 4`, portable `4 × 4`.
//!
//! With the `std` feature the x86-64 kernel is chosen at run time from the CPU's features;
//! without it, from the compile-time target features. The routine allocates nothing: the
//! caller passes a packing buffer of [`gemm_req_for`] elements (at most [`gemm_req`]). With
//! the `parallel` feature, a buffer of two such workspaces asks for two threads (the rows
//! of `C` are split); the caller thus chooses the parallelism by the memory it provides:
//! at least `2·`[`gemm_req`] elements, or, below [`gemm_req`], at least
//! `2·`[`gemm_req_for`]`(m, n, k)`, run on two threads. A buffer of [`gemm_req`] up to
//! `2·`[`gemm_req`]` − 1` elements — the one workspace that serves every shape — always runs
//! on one thread, even for a product small enough to fit it twice (callers that already
//! run on several threads, such as the two shapes of a training step, pass that).

use crate::error::{Error, Result};
use crate::scalar::Real;

/// Depth of one packed block (the shared dimension).
const KC: usize = 256;
/// Rows of one packed `A` block.
const MC: usize = 192;
/// Columns of one packed `B` block.
const NC: usize = 1024;
/// Most row panels of `A` (of `MR` rows) for which a row-major `B` is read in place
/// rather than packed (see [`gemm_with`]). Measured on 128-row products `AᵀB` with
/// `k = 5 000`: AVX-512 (11 panels) 92 → 129 GFLOP/s reading in place; AVX2 (22 panels)
/// 108–119 in place, 130–141 packed; `f64` AVX2 Ritz product of 16 rows (3 panels) 29 in
/// place, 20 packed.
const DIRECT_B_PANELS: usize = 12;
/// Largest micro-tile over all kernels (`MR · NR`).
const MAX_TILE: usize = 12 * 32;

/// A read-only matrix view: element `(i, j)` is `data[i·rs + j·cs]`.
#[derive(Clone, Copy, Debug)]
pub struct MatRef<'a, T> {
    data: &'a [T],
    rows: usize,
    cols: usize,
    rs: usize,
    cs: usize,
}

impl<'a, T: Copy> MatRef<'a, T> {
    /// A view with explicit strides; fails if an element would fall outside `data`.
    pub fn new(data: &'a [T], rows: usize, cols: usize, rs: usize, cs: usize) -> Result<Self> {
        if rows > 0 && cols > 0 {
            let last = (rows - 1)
                .checked_mul(rs)
                .and_then(|r| (cols - 1).checked_mul(cs).and_then(|c| r.checked_add(c)));
            match last {
                Some(l) if l < data.len() => {}
                _ => {
                    return Err(Error::ShapeMismatch {
                        what: "matrix view extent",
                        expected: rows.saturating_mul(cols),
                        got: data.len(),
                    })
                }
            }
        }
        Ok(MatRef {
            data,
            rows,
            cols,
            rs,
            cs,
        })
    }

    /// A dense row-major `rows × cols` view.
    pub fn row_major(data: &'a [T], rows: usize, cols: usize) -> Result<Self> {
        Self::new(data, rows, cols, cols, 1)
    }

    /// The transposed view (no copy).
    pub fn t(self) -> Self {
        MatRef {
            data: self.data,
            rows: self.cols,
            cols: self.rows,
            rs: self.cs,
            cs: self.rs,
        }
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Number of columns.
    pub fn cols(&self) -> usize {
        self.cols
    }

    /// Element `(i, j)` (panics out of range; for tests and small helpers).
    pub fn at(&self, i: usize, j: usize) -> T {
        self.data[i * self.rs + j * self.cs]
    }
}

/// A mutable row-major view with a row stride `ld ≥ cols`.
#[derive(Debug)]
pub struct MatMut<'a, T> {
    data: &'a mut [T],
    rows: usize,
    cols: usize,
    ld: usize,
}

impl<'a, T: Copy> MatMut<'a, T> {
    /// A view of `rows × cols` elements with row stride `ld`.
    pub fn new(data: &'a mut [T], rows: usize, cols: usize, ld: usize) -> Result<Self> {
        if rows > 0 && cols > 0 {
            let need = (rows - 1)
                .checked_mul(ld)
                .and_then(|r| r.checked_add(cols))
                .ok_or(Error::InvalidParameter {
                    what: "matrix view extent overflows",
                })?;
            if ld < cols || need > data.len() {
                return Err(Error::ShapeMismatch {
                    what: "output matrix extent",
                    expected: need,
                    got: data.len(),
                });
            }
        }
        Ok(MatMut {
            data,
            rows,
            cols,
            ld,
        })
    }

    /// A dense row-major `rows × cols` view.
    pub fn row_major(data: &'a mut [T], rows: usize, cols: usize) -> Result<Self> {
        Self::new(data, rows, cols, cols)
    }
}

/// A micro-kernel: `acc[MR × NR] = Σ_p a[i·rsa + p·csa] · b[p·NR + j]` over `kc` steps.
///
/// `A` is read in place through its strides (a packed panel is `rsa = 1`, `csa = MR`), so
/// full row panels of a row-major or column-major operand need no packing.
///
/// # Safety
/// Every `a[i·rsa + p·csa]` (`i < MR`, `p < kc`) must be readable, `b` must hold `kc·NR`
/// elements and `acc` `MR·NR`, and the CPU must support the kernel's instructions.
pub type MicroKernel<T> = unsafe fn(usize, *const T, usize, usize, *const T, *mut T);

/// A micro-kernel that reads `B` with any row stride and writes its tile straight into
/// `C`: `(kc, a, rsa, csa, b, ldb, c, ldc, alpha, beta)` multiplies the `MR × kc` panel of
/// `A` by the `kc × NR` panel `b[p·ldb + j]` and sets
/// `c[i·ldc + j] ← α·tile[i][j] + β·c[i·ldc + j]` for the whole tile (with `β = 0`, `C` is
/// not read). A row-major `B` is thus read in place, without packing.
///
/// # Safety
/// As [`MicroKernel`] with `b[p·ldb + j]` readable (`p < kc`, `j < NR`), and every
/// `c[i·ldc + j]` (`i < MR`, `j < NR`) writable.
pub type FusedKernel<T> =
    unsafe fn(usize, *const T, usize, usize, *const T, usize, *mut T, usize, T, T);

/// A micro-kernel and its tile shape.
#[derive(Clone, Copy)]
pub struct Kernel<T> {
    /// Tile rows.
    pub mr: usize,
    /// Tile columns.
    pub nr: usize,
    /// The kernel itself.
    pub f: MicroKernel<T>,
    /// Name of the instruction set (for reports).
    pub isa: &'static str,
    /// The same kernel updating `C` in place, used for full tiles (saves the round trip
    /// through the accumulator buffer), where the instruction set has one.
    pub fused: Option<FusedKernel<T>>,
}

/// Scalars the packed GEMM is implemented for.
pub trait GemmScalar: Real + Send + Sync {
    /// The best micro-kernel for this CPU.
    fn best_kernel() -> Kernel<Self>;
    /// Every kernel this CPU can run (for tests and benchmarks).
    fn available_kernels() -> alloc::vec::Vec<Kernel<Self>>;
}

/// Elements of packing workspace [`gemm`] needs for any shape (a constant: the largest
/// [`gemm_req_for`]).
pub const fn gemm_req() -> usize {
    MC * KC + KC * NC + MAX_TILE
}

/// Largest row count of a micro-kernel (`MR`), and largest column count (`NR`).
const MAX_MR: usize = 12;
const MAX_NR: usize = 32;

/// Sizes of the packed `A` and `B` blocks for an `m × k` by `k × n` product.
const fn pack_sizes(m: usize, n: usize, k: usize) -> (usize, usize) {
    let kc = if k < KC { k } else { KC };
    let mc = m.div_ceil(MAX_MR) * MAX_MR;
    let nc = n.div_ceil(MAX_NR) * MAX_NR;
    (
        (if mc < MC { mc } else { MC }) * kc,
        kc * (if nc < NC { nc } else { NC }),
    )
}

/// Elements of packing workspace [`gemm`] needs for `C (m × n) ← A (m × k) · B (k × n)`: at
/// most [`gemm_req`], less for small products (the packed blocks need not be larger than
/// the operands). Twice as much asks for two threads, as with [`gemm_req`].
pub const fn gemm_req_for(m: usize, n: usize, k: usize) -> usize {
    let (a, b) = pack_sizes(m, n, k);
    a + b + MAX_TILE
}

/// Whether a product `m × k` by `k × n` given `len` elements of workspace is split between
/// two threads (with the `parallel` feature; see the module docs): the buffer holds two
/// workspaces — at least `2·gemm_req()`, or below `gemm_req()` at least
/// `2·gemm_req_for(m, n, k)` — and the product is large enough (`m ≥ 8·mr`, `m·n·k ≥ 2²⁰`).
/// A buffer of `gemm_req()` to `2·gemm_req() − 1` elements means one thread.
#[cfg_attr(not(feature = "parallel"), allow(dead_code))]
fn two_threads(len: usize, m: usize, n: usize, k: usize, mr: usize) -> bool {
    let (all, need) = (gemm_req(), gemm_req_for(m, n, k));
    let two = len >= 2 * all || (len < all && len >= 2 * need);
    two && m >= 8 * mr && m * n * k >= 1 << 20
}

/// `C ← α·A·B + β·C` with the fastest kernel for this CPU (`A`: m×k, `B`: k×n, `C`: m×n).
///
/// When `β = 0`, `C` is not read (it may hold NaN). `work` must hold [`gemm_req_for`]`(m, n, k)`
/// elements ([`gemm_req`] serves every shape).
pub fn gemm<T: GemmScalar>(
    alpha: T,
    a: MatRef<'_, T>,
    b: MatRef<'_, T>,
    beta: T,
    c: MatMut<'_, T>,
    work: &mut [T],
) -> Result<()> {
    gemm_with(T::best_kernel(), alpha, a, b, beta, c, work)
}

/// [`gemm`] with an explicit micro-kernel.
pub fn gemm_with<T: GemmScalar>(
    kernel: Kernel<T>,
    alpha: T,
    a: MatRef<'_, T>,
    b: MatRef<'_, T>,
    beta: T,
    c: MatMut<'_, T>,
    work: &mut [T],
) -> Result<()> {
    let (m, k, n) = (a.rows, a.cols, b.cols);
    if b.rows != k {
        return Err(Error::ShapeMismatch {
            what: "gemm inner dimension",
            expected: k,
            got: b.rows,
        });
    }
    if c.rows != m || c.cols != n {
        return Err(Error::ShapeMismatch {
            what: "gemm output shape",
            expected: m * n,
            got: c.rows * c.cols,
        });
    }
    let need = gemm_req_for(m, n, k);
    if work.len() < need {
        return Err(Error::ShapeMismatch {
            what: "gemm workspace",
            expected: need,
            got: work.len(),
        });
    }
    if m == 0 || n == 0 {
        return Ok(());
    }
    #[cfg(feature = "parallel")]
    {
        // Two whole workspaces: split the rows of C (and A) between two threads.
        if two_threads(work.len(), m, n, k, kernel.mr) {
            let half = (m / 2).div_ceil(kernel.mr) * kernel.mr;
            let (w0, w1) = work.split_at_mut(work.len() / 2);
            let a0 = MatRef { rows: half, ..a };
            let a1 = MatRef {
                data: &a.data[half * a.rs..],
                rows: m - half,
                ..a
            };
            let ld = c.ld;
            let (c0, c1) = c.data.split_at_mut(half * ld);
            let c0 = MatMut {
                data: c0,
                rows: half,
                cols: n,
                ld,
            };
            let c1 = MatMut {
                data: c1,
                rows: m - half,
                cols: n,
                ld,
            };
            let (r0, r1) = std::thread::scope(|sc| {
                let h =
                    sc.spawn(move || gemm_with(kernel, alpha, a1, b, beta, c1, &mut w1[..need]));
                let r0 = gemm_with(kernel, alpha, a0, b, beta, c0, &mut w0[..need]);
                (r0, h.join())
            });
            r0?;
            return r1.unwrap_or(Err(Error::InvalidParameter {
                what: "gemm worker thread panicked",
            }));
        }
    }
    let ld = c.ld;
    let cdata = c.data;
    if k == 0 {
        for i in 0..m {
            for x in &mut cdata[i * ld..i * ld + n] {
                *x = if beta == T::ZERO { T::ZERO } else { beta * *x };
            }
        }
        return Ok(());
    }
    let (mr, nr) = (kernel.mr, kernel.nr);
    let (asize, bsize) = pack_sizes(m, n, k);
    let (ap, rest) = work.split_at_mut(asize);
    let (bp, rest) = rest.split_at_mut(bsize);
    let acc = &mut rest[..mr * nr];
    // With a fused kernel, a `B` with unit column stride is read in place (full panels
    // of `nr` columns; only the last, partial panel is packed) when few row panels of `A`
    // reuse it (at most `DIRECT_B_PANELS`: the long products `AᵀB` of weight gradients
    // and spectral projections with the 12-row AVX-512 kernel, the eigensolver's Ritz
    // products of few vectors): there the copy costs more than it saves. With more row
    // panels (the same products with the 6-row AVX2 kernel: 22 panels for 128 rows) the
    // packed, contiguous panel is worth its copy (a strided panel maps onto few L1 sets).
    let b_direct = kernel.fused.is_some() && b.cs == 1 && m.div_ceil(mr) <= DIRECT_B_PANELS;
    let mut jc = 0;
    while jc < n {
        let nc = NC.min(n - jc);
        let bfull = if b_direct { nc - nc % nr } else { 0 };
        let mut pc = 0;
        while pc < k {
            let kc = KC.min(k - pc);
            if bfull < nc {
                pack_b(&b, pc, kc, jc + bfull, nc - bfull, nr, bp);
            }
            let beta_eff = if pc == 0 { beta } else { T::ONE };
            // A full row panel of an operand with a unit stride is read in place; only
            // other layouts and the last, partial panel are packed.
            let direct = a.cs == 1 || a.rs == 1;
            let mut ic = 0;
            while ic < m {
                let mc = MC.min(m - ic);
                // Rows of full panels; with `direct`, only the rows after them are packed
                // (into the first panel slot).
                let full = if direct { mc - mc % mr } else { 0 };
                if full < mc {
                    pack_a(&a, ic + full, mc - full, pc, kc, mr, ap);
                }
                let mut jr = 0;
                while jr < nc {
                    let nr_eff = nr.min(nc - jr);
                    let (bptr, ldb) = if jr < bfull {
                        // SAFETY: rows pc..pc+kc and columns jc+jr..jc+jr+nr of B are
                        // within the view checked at construction.
                        let off = pc * b.rs + jc + jr;
                        (unsafe { b.data.as_ptr().add(off) }, b.rs)
                    } else {
                        (bp[((jr - bfull) / nr) * nr * kc..].as_ptr(), nr)
                    };
                    let mut ir = 0;
                    while ir < mc {
                        let mr_eff = mr.min(mc - ir);
                        let (aptr, rsa, csa) = if ir < full {
                            // SAFETY: the view's extent was checked at construction, so
                            // rows ic+ir..ic+ir+mr and columns pc..pc+kc are in bounds.
                            let off = (ic + ir) * a.rs + pc * a.cs;
                            (unsafe { a.data.as_ptr().add(off) }, a.rs, a.cs)
                        } else {
                            (ap[((ir - full) / mr) * mr * kc..].as_ptr(), 1, mr)
                        };
                        let row0 = ic + ir;
                        let col0 = jc + jr;
                        let whole = mr_eff == mr && nr_eff == nr;
                        match kernel.fused {
                            Some(fk) => {
                                // A full tile goes straight into C; a partial one into the
                                // accumulator tile, copied out below.
                                let (cptr, ldc, al, be) = if whole {
                                    (cdata[row0 * ld + col0..].as_mut_ptr(), ld, alpha, beta_eff)
                                } else {
                                    (acc.as_mut_ptr(), nr, T::ONE, T::ZERO)
                                };
                                // SAFETY: A as below; B in place (above) or packed; a full
                                // tile lies in C (row0 + mr ≤ m, col0 + nr ≤ n, so its last
                                // element (row0+mr−1)·ld + col0+nr−1 is within the view
                                // checked at construction), a partial one in `acc`
                                // (mr·nr); the kernel was selected for this CPU.
                                unsafe { fk(kc, aptr, rsa, csa, bptr, ldb, cptr, ldc, al, be) };
                                if whole {
                                    ir += mr;
                                    continue;
                                }
                            }
                            // SAFETY: A is either in bounds in place (above) or a packed
                            // panel of kc·mr elements (zero-padded); B is packed (kc·nr
                            // elements, `ldb = nr`) and `acc` holds mr·nr; the kernel
                            // was selected for this CPU.
                            None => unsafe {
                                (kernel.f)(kc, aptr, rsa, csa, bptr, acc.as_mut_ptr())
                            },
                        }
                        for i in 0..mr_eff {
                            let crow = &mut cdata[(row0 + i) * ld + col0..][..nr_eff];
                            let arow = &acc[i * nr..i * nr + nr_eff];
                            if beta_eff == T::ZERO {
                                for (x, &s) in crow.iter_mut().zip(arow) {
                                    *x = alpha * s;
                                }
                            } else if beta_eff == T::ONE {
                                for (x, &s) in crow.iter_mut().zip(arow) {
                                    *x += alpha * s;
                                }
                            } else {
                                for (x, &s) in crow.iter_mut().zip(arow) {
                                    *x = alpha * s + beta_eff * *x;
                                }
                            }
                        }
                        ir += mr;
                    }
                    jr += nr;
                }
                ic += mc;
            }
            pc += kc;
        }
        jc += nc;
    }
    Ok(())
}

/// Packs `A[ic..ic+mc, pc..pc+kc]` into row panels of height `mr` (zero-padded).
fn pack_a<T: Real>(
    a: &MatRef<'_, T>,
    ic: usize,
    mc: usize,
    pc: usize,
    kc: usize,
    mr: usize,
    out: &mut [T],
) {
    let mut ir = 0;
    let mut o = 0;
    while ir < mc {
        let h = mr.min(mc - ir);
        let panel = &mut out[o..o + mr * kc];
        if a.cs == 1 {
            for i in 0..h {
                let row = &a.data[(ic + ir + i) * a.rs + pc..][..kc];
                for (p, &v) in row.iter().enumerate() {
                    panel[p * mr + i] = v;
                }
            }
        } else if a.rs == 1 {
            // Column-major A (a transposed view): each step p copies h contiguous values
            // and pads the rest of the panel row.
            for p in 0..kc {
                let base = (pc + p) * a.cs + ic + ir;
                let dst = &mut panel[p * mr..p * mr + mr];
                dst[..h].copy_from_slice(&a.data[base..base + h]);
                dst[h..].fill(T::ZERO);
            }
            o += mr * kc;
            ir += mr;
            continue;
        } else {
            for p in 0..kc {
                let base = (pc + p) * a.cs + (ic + ir) * a.rs;
                for i in 0..h {
                    panel[p * mr + i] = a.data[base + i * a.rs];
                }
            }
        }
        if h < mr {
            for p in 0..kc {
                for i in h..mr {
                    panel[p * mr + i] = T::ZERO;
                }
            }
        }
        o += mr * kc;
        ir += mr;
    }
}

/// Packs `B[pc..pc+kc, jc..jc+nc]` into column panels of width `nr` (zero-padded).
fn pack_b<T: Real>(
    b: &MatRef<'_, T>,
    pc: usize,
    kc: usize,
    jc: usize,
    nc: usize,
    nr: usize,
    out: &mut [T],
) {
    let mut jr = 0;
    let mut o = 0;
    while jr < nc {
        let w = nr.min(nc - jr);
        let panel = &mut out[o..o + nr * kc];
        if b.cs == 1 {
            for p in 0..kc {
                let src = &b.data[(pc + p) * b.rs + jc + jr..][..w];
                let dst = &mut panel[p * nr..p * nr + nr];
                dst[..w].copy_from_slice(src);
                for x in &mut dst[w..] {
                    *x = T::ZERO;
                }
            }
        } else {
            for p in 0..kc {
                for j in 0..w {
                    panel[p * nr + j] = b.data[(pc + p) * b.rs + (jc + jr + j) * b.cs];
                }
                for j in w..nr {
                    panel[p * nr + j] = T::ZERO;
                }
            }
        }
        o += nr * kc;
        jr += nr;
    }
}

/// The portable `4 × 4` kernel.
///
/// # Safety
/// See [`MicroKernel`].
unsafe fn kernel_portable<T: Real>(
    kc: usize,
    a: *const T,
    rsa: usize,
    csa: usize,
    b: *const T,
    acc: *mut T,
) {
    const MR: usize = 4;
    const NR: usize = 4;
    let mut c = [[T::ZERO; NR]; MR];
    // SAFETY: the caller guarantees kc·NR readable elements of `b`.
    let b = unsafe { core::slice::from_raw_parts(b, kc * NR) };
    for p in 0..kc {
        let bp = &b[p * NR..p * NR + NR];
        for i in 0..MR {
            // SAFETY: the caller guarantees a[i·rsa + p·csa] is readable.
            let ai = unsafe { *a.add(i * rsa + p * csa) };
            for j in 0..NR {
                c[i][j] += ai * bp[j];
            }
        }
    }
    for i in 0..MR {
        for j in 0..NR {
            // SAFETY: acc holds MR·NR elements.
            unsafe { *acc.add(i * NR + j) = c[i][j] };
        }
    }
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    use core::arch::x86_64::*;

    /// One `MR × 2L` micro-kernel (each tile row two vectors of `L` lanes: broadcast an
    /// element of A, multiply-add it with two vectors of B), generated for each x86-64
    /// instruction set and scalar: `$name` writes the accumulator tile, `$fused` updates
    /// `C` in place and reads B with any row stride.
    macro_rules! two_vector_kernel {
        (
            $what:literal, $name:ident, $fused:ident, $feat:literal, $t:ty, $mr:literal,
            $lanes:literal, $setzero:ident, $loadu:ident, $storeu:ident, $set1:ident,
            $fmadd:ident, $mul:ident
        ) => {
            #[doc = concat!($what, " kernel (into the accumulator tile).")]
            ///
            /// # Safety
            /// See [`super::MicroKernel`]; the CPU must support the kernel's instructions.
            #[target_feature(enable = $feat)]
            pub unsafe fn $name(
                kc: usize,
                a: *const $t,
                rsa: usize,
                csa: usize,
                b: *const $t,
                acc: *mut $t,
            ) {
                // SAFETY: acc holds the tile with row stride 2L; β = 0 does not read it.
                unsafe { $fused(kc, a, rsa, csa, b, 2 * $lanes, acc, 2 * $lanes, 1.0, 0.0) }
            }

            #[doc = concat!($what, " kernel updating `C` in place (`C ← α·tile + β·C`).")]
            ///
            /// # Safety
            /// See [`super::FusedKernel`]; the CPU must support the kernel's instructions.
            #[allow(clippy::too_many_arguments)]
            #[target_feature(enable = $feat)]
            pub unsafe fn $fused(
                kc: usize,
                a: *const $t,
                rsa: usize,
                csa: usize,
                b: *const $t,
                ldb: usize,
                c: *mut $t,
                ldc: usize,
                alpha: $t,
                beta: $t,
            ) {
                const MR: usize = $mr;
                // The tile of C is needed only at the end: start fetching it now.
                for i in 0..MR {
                    let row = c.wrapping_add(i * ldc) as *const i8;
                    _mm_prefetch::<_MM_HINT_T0>(row);
                    _mm_prefetch::<_MM_HINT_T0>(row.wrapping_add(64));
                }
                let mut c0 = [$setzero(); MR];
                let mut c1 = [$setzero(); MR];
                let (mut a, mut b) = (a, b);
                for _ in 0..kc {
                    // SAFETY: the caller guarantees a[i·rsa + p·csa] and b[p·ldb + j]
                    // readable.
                    unsafe {
                        let b0 = $loadu(b);
                        let b1 = $loadu(b.add($lanes));
                        for i in 0..MR {
                            let ai = $set1(*a.add(i * rsa));
                            c0[i] = $fmadd(ai, b0, c0[i]);
                            c1[i] = $fmadd(ai, b1, c1[i]);
                        }
                    }
                    // After the last step `a` may point past A's allocation (an in-place
                    // column panel) and `b` past B (read in place): `add` would be
                    // undefined behaviour there (miri).
                    a = a.wrapping_add(csa);
                    b = b.wrapping_add(ldb);
                }
                let va = $set1(alpha);
                // SAFETY: the caller guarantees the MR × 2L tile at `c` (stride ldc)
                // writable.
                unsafe {
                    if beta == 0.0 {
                        for i in 0..MR {
                            let p = c.add(i * ldc);
                            $storeu(p, $mul(va, c0[i]));
                            $storeu(p.add($lanes), $mul(va, c1[i]));
                        }
                    } else {
                        let vb = $set1(beta);
                        for i in 0..MR {
                            let p = c.add(i * ldc);
                            let (o0, o1) = ($loadu(p), $loadu(p.add($lanes)));
                            $storeu(p, $fmadd(va, c0[i], $mul(vb, o0)));
                            $storeu(p.add($lanes), $fmadd(va, c1[i], $mul(vb, o1)));
                        }
                    }
                }
            }
        };
    }

    two_vector_kernel!(
        "AVX-512F `12 × 32` (`f32`)",
        kernel_avx512,
        kernel_avx512_fused,
        "avx512f",
        f32,
        12,
        16,
        _mm512_setzero_ps,
        _mm512_loadu_ps,
        _mm512_storeu_ps,
        _mm512_set1_ps,
        _mm512_fmadd_ps,
        _mm512_mul_ps
    );
    two_vector_kernel!(
        "AVX2 + FMA `6 × 16` (`f32`)",
        kernel_avx2,
        kernel_avx2_fused,
        "avx2,fma",
        f32,
        6,
        8,
        _mm256_setzero_ps,
        _mm256_loadu_ps,
        _mm256_storeu_ps,
        _mm256_set1_ps,
        _mm256_fmadd_ps,
        _mm256_mul_ps
    );
    two_vector_kernel!(
        "AVX-512F `12 × 16` (`f64`)",
        kernel_avx512_f64,
        kernel_avx512_f64_fused,
        "avx512f",
        f64,
        12,
        8,
        _mm512_setzero_pd,
        _mm512_loadu_pd,
        _mm512_storeu_pd,
        _mm512_set1_pd,
        _mm512_fmadd_pd,
        _mm512_mul_pd
    );
    two_vector_kernel!(
        "AVX2 + FMA `6 × 8` (`f64`)",
        kernel_avx2_f64,
        kernel_avx2_f64_fused,
        "avx2,fma",
        f64,
        6,
        4,
        _mm256_setzero_pd,
        _mm256_loadu_pd,
        _mm256_storeu_pd,
        _mm256_set1_pd,
        _mm256_fmadd_pd,
        _mm256_mul_pd
    );
}

#[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
mod wasm {
    use core::arch::wasm32::*;

    /// wasm `simd128` `6 × 8` kernel.
    ///
    /// # Safety
    /// See [`super::MicroKernel`].
    pub unsafe fn kernel_simd128(
        kc: usize,
        a: *const f32,
        rsa: usize,
        csa: usize,
        b: *const f32,
        acc: *mut f32,
    ) {
        const MR: usize = 6;
        let mut c0 = [f32x4_splat(0.0); MR];
        let mut c1 = [f32x4_splat(0.0); MR];
        let (mut a, mut b) = (a, b);
        for _ in 0..kc {
            // SAFETY: the caller guarantees a[i·rsa + p·csa] readable and kc·8 of `b`.
            unsafe {
                let b0 = v128_load(b as *const v128);
                let b1 = v128_load(b.add(4) as *const v128);
                for i in 0..MR {
                    let ai = f32x4_splat(*a.add(i * rsa));
                    c0[i] = f32x4_add(c0[i], f32x4_mul(ai, b0));
                    c1[i] = f32x4_add(c1[i], f32x4_mul(ai, b1));
                }
                // After the last step `a` may point past A's allocation (an in-place
                // column panel): `add` would be undefined behaviour there (miri).
                a = a.wrapping_add(csa);
                b = b.add(8);
            }
        }
        for i in 0..MR {
            // SAFETY: acc holds 6·8 elements.
            unsafe {
                v128_store(acc.add(i * 8) as *mut v128, c0[i]);
                v128_store(acc.add(i * 8 + 4) as *mut v128, c1[i]);
            }
        }
    }

    /// wasm `simd128` `6 × 4` kernel for `f64`.
    ///
    /// # Safety
    /// See [`super::MicroKernel`].
    pub unsafe fn kernel_simd128_f64(
        kc: usize,
        a: *const f64,
        rsa: usize,
        csa: usize,
        b: *const f64,
        acc: *mut f64,
    ) {
        const MR: usize = 6;
        let mut c0 = [f64x2_splat(0.0); MR];
        let mut c1 = [f64x2_splat(0.0); MR];
        let (mut a, mut b) = (a, b);
        for _ in 0..kc {
            // SAFETY: the caller guarantees a[i·rsa + p·csa] readable and kc·4 of `b`.
            unsafe {
                let b0 = v128_load(b as *const v128);
                let b1 = v128_load(b.add(2) as *const v128);
                for i in 0..MR {
                    let ai = f64x2_splat(*a.add(i * rsa));
                    c0[i] = f64x2_add(c0[i], f64x2_mul(ai, b0));
                    c1[i] = f64x2_add(c1[i], f64x2_mul(ai, b1));
                }
                a = a.wrapping_add(csa);
                b = b.add(4);
            }
        }
        for i in 0..MR {
            // SAFETY: acc holds 6·4 elements.
            unsafe {
                v128_store(acc.add(i * 4) as *mut v128, c0[i]);
                v128_store(acc.add(i * 4 + 2) as *mut v128, c1[i]);
            }
        }
    }
}

fn portable<T: Real>() -> Kernel<T> {
    Kernel {
        mr: 4,
        nr: 4,
        f: kernel_portable::<T>,
        isa: "portable",
        fused: None,
    }
}

#[allow(unreachable_code, clippy::vec_init_then_push)]
fn f32_kernels() -> alloc::vec::Vec<Kernel<f32>> {
    let mut v = alloc::vec::Vec::new();
    #[cfg(target_arch = "x86_64")]
    {
        #[cfg(feature = "std")]
        let (avx512, avx2) = (
            std::is_x86_feature_detected!("avx512f"),
            std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma"),
        );
        #[cfg(not(feature = "std"))]
        let (avx512, avx2) = (
            cfg!(target_feature = "avx512f"),
            cfg!(all(target_feature = "avx2", target_feature = "fma")),
        );
        if avx512 {
            v.push(Kernel {
                mr: 12,
                nr: 32,
                f: x86::kernel_avx512 as MicroKernel<f32>,
                isa: "avx512f",
                fused: Some(x86::kernel_avx512_fused as FusedKernel<f32>),
            });
        }
        if avx2 {
            v.push(Kernel {
                mr: 6,
                nr: 16,
                f: x86::kernel_avx2 as MicroKernel<f32>,
                isa: "avx2+fma",
                fused: Some(x86::kernel_avx2_fused as FusedKernel<f32>),
            });
        }
    }
    #[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
    v.push(Kernel {
        mr: 6,
        nr: 8,
        f: wasm::kernel_simd128 as MicroKernel<f32>,
        isa: "wasm-simd128",
        fused: None,
    });
    v.push(portable());
    v
}

impl GemmScalar for f32 {
    fn best_kernel() -> Kernel<f32> {
        #[cfg(target_arch = "x86_64")]
        {
            #[cfg(feature = "std")]
            {
                if std::is_x86_feature_detected!("avx512f") {
                    return Kernel {
                        mr: 12,
                        nr: 32,
                        f: x86::kernel_avx512 as MicroKernel<f32>,
                        isa: "avx512f",
                        fused: Some(x86::kernel_avx512_fused as FusedKernel<f32>),
                    };
                }
                if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
                    return Kernel {
                        mr: 6,
                        nr: 16,
                        f: x86::kernel_avx2 as MicroKernel<f32>,
                        isa: "avx2+fma",
                        fused: Some(x86::kernel_avx2_fused as FusedKernel<f32>),
                    };
                }
            }
        }
        f32_kernels()[0]
    }

    fn available_kernels() -> alloc::vec::Vec<Kernel<f32>> {
        f32_kernels()
    }
}

#[allow(unreachable_code, clippy::vec_init_then_push)]
fn f64_kernels() -> alloc::vec::Vec<Kernel<f64>> {
    let mut v = alloc::vec::Vec::new();
    #[cfg(target_arch = "x86_64")]
    {
        #[cfg(feature = "std")]
        let (avx512, avx2) = (
            std::is_x86_feature_detected!("avx512f"),
            std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma"),
        );
        #[cfg(not(feature = "std"))]
        let (avx512, avx2) = (
            cfg!(target_feature = "avx512f"),
            cfg!(all(target_feature = "avx2", target_feature = "fma")),
        );
        if avx512 {
            v.push(Kernel {
                mr: 12,
                nr: 16,
                f: x86::kernel_avx512_f64 as MicroKernel<f64>,
                isa: "avx512f",
                fused: Some(x86::kernel_avx512_f64_fused as FusedKernel<f64>),
            });
        }
        if avx2 {
            v.push(Kernel {
                mr: 6,
                nr: 8,
                f: x86::kernel_avx2_f64 as MicroKernel<f64>,
                isa: "avx2+fma",
                fused: Some(x86::kernel_avx2_f64_fused as FusedKernel<f64>),
            });
        }
    }
    #[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
    v.push(Kernel {
        mr: 6,
        nr: 4,
        f: wasm::kernel_simd128_f64 as MicroKernel<f64>,
        isa: "wasm-simd128",
        fused: None,
    });
    v.push(portable());
    v
}

impl GemmScalar for f64 {
    fn best_kernel() -> Kernel<f64> {
        #[cfg(all(target_arch = "x86_64", feature = "std"))]
        {
            if std::is_x86_feature_detected!("avx512f") {
                return Kernel {
                    mr: 12,
                    nr: 16,
                    f: x86::kernel_avx512_f64 as MicroKernel<f64>,
                    isa: "avx512f",
                    fused: Some(x86::kernel_avx512_f64_fused as FusedKernel<f64>),
                };
            }
            if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
                return Kernel {
                    mr: 6,
                    nr: 8,
                    f: x86::kernel_avx2_f64 as MicroKernel<f64>,
                    isa: "avx2+fma",
                    fused: Some(x86::kernel_avx2_f64_fused as FusedKernel<f64>),
                };
            }
        }
        f64_kernels()[0]
    }

    fn available_kernels() -> alloc::vec::Vec<Kernel<f64>> {
        f64_kernels()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use alloc::vec;
    use alloc::vec::Vec;

    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((*seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }

    fn check<T: GemmScalar>(tol: f64) {
        let mut seed = 7u64;
        // Shapes that cross every block boundary and tile edge; under miri, small ones that
        // still cross tile edges and take both the packed-A path (m not a multiple of the
        // kernel's MR) and the in-place-A path (m = 8 or 12: a multiple of MR = 4, 6, 12).
        let shapes: &[(usize, usize, usize)] = if cfg!(miri) {
            &[(1, 1, 1), (5, 3, 7), (8, 5, 6), (12, 2, 33), (3, 0, 4)]
        } else {
            &[
                (1, 1, 1),
                (5, 3, 7),
                (13, 300, 33),
                (200, 17, 40),
                (37, 513, 130),
                // More columns than one packed block (NC), so B is read in two blocks.
                (13, 20, 1030),
                (3, 0, 4),
                // More rows than MC and a depth over KC (the Lanczos rotation's shape).
                (205, 260, 70),
            ]
        };
        for &(m, k, n) in shapes {
            // The workspace this shape needs and no more (slices beyond it would panic).
            let mut work = vec![T::ZERO; gemm_req_for(m, n, k)];
            assert!(work.len() <= gemm_req());
            for &(ta, tb) in &[(false, false), (true, false), (false, true), (true, true)] {
                let adata: Vec<T> = (0..m * k).map(|_| T::from_f64(lcg(&mut seed))).collect();
                let bdata: Vec<T> = (0..k * n).map(|_| T::from_f64(lcg(&mut seed))).collect();
                let a = if ta {
                    MatRef::row_major(&adata, k, m).unwrap().t()
                } else {
                    MatRef::row_major(&adata, m, k).unwrap()
                };
                let b = if tb {
                    MatRef::row_major(&bdata, n, k).unwrap().t()
                } else {
                    MatRef::row_major(&bdata, k, n).unwrap()
                };
                let ld = n + 3;
                let c0: Vec<T> = (0..m * ld).map(|_| T::from_f64(lcg(&mut seed))).collect();
                for kern in T::available_kernels() {
                    for &(alpha, beta) in &[(1.0, 0.0), (0.5, 1.0), (-2.0, 0.25)] {
                        let mut c = c0.clone();
                        gemm_with(
                            kern,
                            T::from_f64(alpha),
                            a,
                            b,
                            T::from_f64(beta),
                            MatMut::new(&mut c, m, n, ld).unwrap(),
                            &mut work,
                        )
                        .unwrap();
                        for i in 0..m {
                            for j in 0..n {
                                let mut s = 0.0;
                                for p in 0..k {
                                    s += a.at(i, p).to_f64() * b.at(p, j).to_f64();
                                }
                                let want = alpha * s + beta * c0[i * ld + j].to_f64();
                                let got = c[i * ld + j].to_f64();
                                assert!(
                                    (got - want).abs() <= tol * (1.0 + k as f64),
                                    "{} m{m} k{k} n{n} ta{ta} tb{tb}: {got} vs {want}",
                                    kern.isa
                                );
                            }
                            // Padding columns untouched.
                            for j in n..ld {
                                assert_eq!(c[i * ld + j], c0[i * ld + j]);
                            }
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn gemm_matches_naive_f64_all_kernels() {
        check::<f64>(1e-14);
    }

    #[test]
    fn gemm_matches_naive_f32_all_kernels() {
        check::<f32>(1e-5);
    }

    /// The workspace decides the threads: one `gemm_req()` buffer is one thread even for a
    /// product that fits it twice (the DiffusionNet products: this was once taken as a
    /// request for two threads, and a training step running two shapes on two threads then
    /// ran four); two of them, or twice an exact workspace, are two.
    #[test]
    fn one_full_workspace_is_one_thread() {
        let (m, n, k, mr) = (5000, 128, 128, 6);
        let need = gemm_req_for(m, n, k);
        assert!(2 * need < gemm_req());
        assert!(!two_threads(need, m, n, k, mr));
        assert!(two_threads(2 * need, m, n, k, mr));
        assert!(!two_threads(gemm_req(), m, n, k, mr));
        assert!(!two_threads(2 * gemm_req() - 1, m, n, k, mr));
        assert!(two_threads(2 * gemm_req(), m, n, k, mr));
        // Too small to split, whatever the buffer.
        assert!(!two_threads(2 * gemm_req(), 40, n, k, mr));
        assert!(!two_threads(2 * gemm_req(), 64, 64, 64, mr));
    }

    /// With two workspaces (and the `parallel` feature) the rows are split between two
    /// threads; the result is the same as with one.
    #[test]
    fn two_workspaces_give_the_same_result() {
        let (m, k, n) = (301, 80, 45); // m·n·k ≥ 2²⁰: the split is taken
        let a: Vec<f32> = (0..m * k).map(|i| ((i * 7) % 13) as f32 - 6.0).collect();
        let b: Vec<f32> = (0..k * n).map(|i| ((i * 5) % 11) as f32 - 5.0).collect();
        let mut c1 = vec![0.0f32; m * n];
        let mut c2 = vec![1.0f32; m * n];
        let mut w1 = vec![0.0f32; gemm_req_for(m, n, k)];
        let mut w2 = vec![0.0f32; 2 * gemm_req_for(m, n, k)];
        let am = MatRef::row_major(&a, m, k).unwrap();
        let bm = MatRef::row_major(&b, k, n).unwrap();
        gemm(
            1.0,
            am,
            bm,
            0.0,
            MatMut::row_major(&mut c1, m, n).unwrap(),
            &mut w1,
        )
        .unwrap();
        gemm(
            1.0,
            am,
            bm,
            0.0,
            MatMut::row_major(&mut c2, m, n).unwrap(),
            &mut w2,
        )
        .unwrap();
        assert_eq!(c1, c2);
    }

    #[test]
    fn beta_zero_ignores_nan() {
        let a = [1.0f32, 2.0];
        let b = [3.0f32, 4.0];
        let mut c = [f32::NAN; 4];
        let mut work = vec![0.0f32; gemm_req()];
        gemm(
            1.0,
            MatRef::row_major(&a, 2, 1).unwrap(),
            MatRef::row_major(&b, 1, 2).unwrap(),
            0.0,
            MatMut::row_major(&mut c, 2, 2).unwrap(),
            &mut work,
        )
        .unwrap();
        assert_eq!(c, [3.0, 4.0, 6.0, 8.0]);
    }

    #[test]
    fn bad_shapes_are_errors() {
        let a = [0.0f64; 6];
        assert!(MatRef::row_major(&a, 3, 3).is_err());
        let mut c = [0.0f64; 4];
        let mut work = vec![0.0f64; gemm_req()];
        let r = gemm(
            1.0,
            MatRef::row_major(&a, 2, 3).unwrap(),
            MatRef::row_major(&a, 2, 3).unwrap(),
            0.0,
            MatMut::row_major(&mut c, 2, 2).unwrap(),
            &mut work,
        );
        assert!(r.is_err());
        assert!(gemm(
            1.0,
            MatRef::row_major(&a, 2, 3).unwrap(),
            MatRef::row_major(&a, 3, 2).unwrap(),
            0.0,
            MatMut::row_major(&mut c, 2, 2).unwrap(),
            &mut work[..10],
        )
        .is_err());
    }
}
