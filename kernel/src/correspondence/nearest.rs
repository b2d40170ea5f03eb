//! Exact nearest neighbours in high dimension by blocked dense products.
//!
//! For a query `q` and points `p_j` in `d` dimensions, `‖q − p_j‖² = ‖q‖² − 2 q·p_j + ‖p_j‖²`,
//! so the nearest point minimises `e_j = ‖p_j‖² − 2 q·p_j`: one GEMM of a block of queries
//! against a block of points gives all the `q·p_j` at the machine's full speed, where a
//! k-d tree in 50 dimensions degenerates into a slow scan.
//!
//! The products run in `f32`. Their error is bounded (Higham, *Accuracy and Stability of
//! Numerical Algorithms*, §3.1: `|fl(x·y) − x·y| ≤ γ_d Σ|x_i y_i|`, plus the rounding of the
//! inputs to `f32` and of `‖p_j‖²`): the `f32` value `v_j` of `e_j` satisfies
//! `|v_j − e_j| ≤ δ_j = 2(d + 6) u (‖q‖ + ‖p_j‖)²` with `u = 2⁻²⁴` (the factor 2 is a margin
//! that also covers the norms' own rounding and the `f64` re-check's; the data are first
//! scaled by a power of two into `f32`'s range, and an absolute term covers underflow). Every point with
//! `v_j − δ_j ≤ min_i (v_i + δ_i)` may be the nearest; those candidates are re-checked with
//! the `f64` [`squared_distance`], and the smallest wins, the lowest index among ties. The
//! answer is therefore exactly the [`KdTree`](super::KdTree)'s (or a brute-force scan's) on the
//! same `f64` data, ties included, in a fraction of its time.
//!
//! Candidates are collected while the point blocks stream past, against the running minimum
//! (which only decreases, so no final candidate is missed); each query keeps at most
//! [`MAX_CANDIDATES`] of them. A query that needs more (many points about as close as the
//! nearest, where the running minimum started loose) is searched again in a second pass of
//! products against its final bound: it collects every `j` with `v_j` at most the final
//! `min_i (v_i + δ_i)` plus `δ_j`. The bound holds for the second pass's own rounding too, so
//! this list holds every point that may be the nearest, up to [`RESCAN_CANDIDATES`] of them;
//! beyond that a full `f64` scan answers the query.

use alloc::vec;
use alloc::vec::Vec;

use crate::correspondence::kd_tree::squared_distance;
use crate::dense::{gemm, gemm_req_for, MatMut, MatRef};
use crate::error::{Error, Result};
use crate::multiversion::multiversion;

/// Queries per block (rows of one product).
const QUERY_BLOCK: usize = 256;
/// Points per block (columns of one product): a `256 × 512` block of `f32` is 512 KiB, which
/// stays in a core's L2 cache between the product and the pass that reads it back.
const POINT_BLOCK: usize = 512;
/// Candidates kept per query in the first pass.
pub const MAX_CANDIDATES: usize = 64;
/// Candidates kept per query in the second pass, before a full `f64` scan decides.
pub const RESCAN_CANDIDATES: usize = 1024;

/// Queries answered by the second pass (tests only: they check that it runs).
#[cfg(test)]
static SECOND_PASSES: core::sync::atomic::AtomicUsize = core::sync::atomic::AtomicUsize::new(0);

/// One query's candidate list (indices and values `v_j` in the caller's arrays).
struct Candidates {
    len: usize,
    overflow: bool,
}

/// For each row of `queries` (`nq × d`, row-major), the index of the nearest row of `points`
/// (`np × d`) under [`squared_distance`], the lowest index among ties: exactly the answer of
/// a k-d tree or a brute-force scan, found by blocked `f32` products with an `f64` re-check
/// of the close calls (module docs). Writes `out` (`nq` entries). Allocates its buffers before
/// the loops: the points in `f32` and their norms (`(d + 1)·np` floats) and about 0.9 MiB of
/// blocks per thread (for `d = 50`); the second pass's, up to 1.1 MiB per thread, only if and when a query needs it
/// (they grow, never shrink).
///
/// Errors: `d = 0`, no point, lengths that are not multiples of `d` or an `out` of the wrong
/// length; [`Error::NonFinite`] naming the first point or query row with a NaN or infinite
/// coordinate.
pub fn nearest_exact(queries: &[f64], points: &[f64], d: usize, out: &mut [usize]) -> Result<()> {
    if d == 0 || points.is_empty() {
        return Err(Error::InvalidParameter {
            what: "nearest_exact: dimension 0 or no points",
        });
    }
    for (what, x) in [
        ("nearest_exact: points", points),
        ("nearest_exact: queries", queries),
    ] {
        if !x.len().is_multiple_of(d) {
            return Err(Error::ShapeMismatch {
                what,
                expected: x.len() - x.len() % d,
                got: x.len(),
            });
        }
        if let Some(bad) = x.iter().position(|v| !v.is_finite()) {
            return Err(Error::NonFinite { vertex: bad / d });
        }
    }
    let nq = queries.len() / d;
    if out.len() != nq {
        return Err(Error::ShapeMismatch {
            what: "nearest_exact: one answer per query",
            expected: nq,
            got: out.len(),
        });
    }
    // Values beyond f32's range would make the products infinite: scale everything by a
    // power of two (exact) so the largest coordinate is about 2^40; coordinates that then
    // underflow in f32 are covered by an absolute term in the bound.
    let amax = points
        .iter()
        .chain(queries)
        .fold(0.0f64, |m, v| m.max(v.abs()));
    let scale = if amax > 0.0 {
        libm::exp2(40.0 - libm::ceil(libm::log2(amax)))
    } else {
        1.0
    };
    // The points in f32, transposed (`d × np`, row-major): a block of them is then a
    // `d × w` operand with unit column stride, which the product packs by contiguous copies.
    let np = points.len() / d;
    let mut pt = vec![0.0f32; points.len()];
    let mut pn2 = vec![0.0f32; np];
    for (j, (p, n2)) in points.chunks_exact(d).zip(pn2.iter_mut()).enumerate() {
        for (x, &v) in p.iter().enumerate() {
            let f = (v * scale) as f32;
            pt[x * np + j] = f;
            *n2 += f * f;
        }
    }
    let pmax = libm::sqrtf(pn2.iter().fold(0.0f32, |m, &v| m.max(v)));
    let pts = Points {
        exact: points,
        pt: &pt,
        pn2: &pn2,
        pmax,
        d,
        scale,
        // Below this the bound's absolute term no longer covers f64's underflow.
        tiny: amax < 1e-130,
    };
    // Two halves of the queries on two threads (with the `parallel` feature), each with its
    // own single-threaded products.
    let half = (nq / 2).div_ceil(QUERY_BLOCK) * QUERY_BLOCK;
    if nq >= 2 * QUERY_BLOCK && half < nq {
        let (qa, qb) = queries.split_at(half * d);
        let (oa, ob) = out.split_at_mut(half);
        let (ra, rb) = crate::par::join(2, || pts.search(qa, oa), || pts.search(qb, ob));
        ra.and(rb)
    } else {
        pts.search(queries, out)
    }
}

/// The points of one search, in `f64` and scaled to `f32` (transposed: `d × np`).
struct Points<'a> {
    exact: &'a [f64],
    pt: &'a [f32],
    pn2: &'a [f32],
    pmax: f32,
    d: usize,
    scale: f64,
    tiny: bool,
}

/// Chunks per block row: chunk `c` holds the columns `c, c + CHUNKS, c + 2·CHUNKS, …`, so
/// the minima of all chunks are vertical minima of a row's vectors (two AVX-512 vectors,
/// four AVX2 ones), with no reduction across lanes; a chunk whose minimum is above a
/// query's threshold holds no candidate.
const CHUNKS: usize = 32;

/// `acc_k ← min(acc_k, a_k + b_k)` lane by lane (a minimum is exact: the same values on
/// every platform).
#[inline(always)]
fn min_into(acc: &mut [f32], a: &[f32], b: &[f32]) {
    for ((m, &x), &y) in acc.iter_mut().zip(a).zip(b) {
        let v = x + y;
        *m = if v < *m { v } else { *m };
    }
}

multiversion! {
    /// For each row of `dots` (`w` wide), the minimum of `dots_j + pn2_j` over each of the
    /// [`CHUNKS`] chunks of its columns, into `mins` (`CHUNKS` per row, `+∞` for an empty
    /// chunk): one pass over the block by vertical minima, compiled for AVX-512F or AVX2
    /// where the CPU has them.
    fn chunk_minima(dots: &[f32], pn2: &[f32], w: usize, mins: &mut [f32]) => chunk_minima_impl
}

/// The body of [`chunk_minima`].
#[inline(always)]
fn chunk_minima_impl(dots: &[f32], pn2: &[f32], w: usize, mins: &mut [f32]) {
    let pn2 = &pn2[..w];
    for (row, out) in dots.chunks_exact(w).zip(mins.chunks_exact_mut(CHUNKS)) {
        out.fill(f32::INFINITY);
        let rows = row.chunks_exact(CHUNKS);
        let (tail, ptail) = (rows.remainder(), &pn2[w - w % CHUNKS..]);
        for (a, b) in rows.zip(pn2.chunks_exact(CHUNKS)) {
            min_into(out, a, b);
        }
        // The last, partial group of vectors: its columns continue the same chunks.
        min_into(&mut out[..tail.len()], tail, ptail);
    }
}

impl Points<'_> {
    /// The brute-force answer for one query (the definition, in `f64`).
    fn scan(&self, q: &[f64]) -> usize {
        let d = self.d;
        let (mut bd, mut bj) = (f64::INFINITY, 0);
        for (j, p) in self.exact.chunks_exact(d).enumerate() {
            let dist = squared_distance(q, p);
            if dist < bd {
                bd = dist;
                bj = j;
            }
        }
        bj
    }

    /// `dots = −2 Q Pᵀ` for the query rows `q` (`f32`, `d` wide) against the points
    /// `p0 .. p0 + w` (the factor is exact), so that `v_j = ‖p_j‖² + dots_j`.
    fn products(
        &self,
        q: &[f32],
        p0: usize,
        w: usize,
        dots: &mut [f32],
        work: &mut [f32],
    ) -> Result<()> {
        let (d, m) = (self.d, q.len() / self.d);
        gemm(
            -2.0,
            MatRef::row_major(q, m, d)?,
            MatRef::new(&self.pt[p0..], d, w, self.pn2.len(), 1)?,
            0.0,
            MatMut::row_major(&mut dots[..m * w], m, w)?,
            work,
        )
    }

    /// Answers `queries` into `out` (module docs), single-threaded.
    fn search(&self, queries: &[f64], out: &mut [usize]) -> Result<()> {
        let (d, np) = (self.d, self.pn2.len());
        let nq = out.len();
        // δ_i = 2(d + 6)u(‖q‖ + max_j ‖p_j‖)² + d·2⁻⁸⁰ (u = ε/2; the last term: underflow).
        let c = (d as f32 + 6.0) * f32::EPSILON;
        let floor = d as f32 * libm::exp2f(-80.0);
        let mut qf = vec![0.0f32; QUERY_BLOCK * d];
        let mut delta = [0.0f32; QUERY_BLOCK];
        let mut best = [0.0f32; QUERY_BLOCK];
        let mut dots = vec![0.0f32; QUERY_BLOCK * POINT_BLOCK];
        let mut mins = vec![0.0f32; QUERY_BLOCK * CHUNKS];
        let mut cand_j = vec![0u32; QUERY_BLOCK * MAX_CANDIDATES];
        let mut cand_v = vec![0.0f32; QUERY_BLOCK * MAX_CANDIDATES];
        let mut lists: Vec<Candidates> = (0..QUERY_BLOCK)
            .map(|_| Candidates {
                len: 0,
                overflow: false,
            })
            .collect();
        let mut work = vec![0.0f32; gemm_req_for(QUERY_BLOCK, POINT_BLOCK, d)];
        // The second pass: the overflowed queries of a block, their rows and candidates
        // (grown when a block first needs them, to that block's count: most searches never
        // need them, and a small heap should not hold them for nothing).
        let mut again = [0usize; QUERY_BLOCK];
        let mut qf2: Vec<f32> = Vec::new();
        let mut wide_j: Vec<u32> = Vec::new();
        let mut wide = [(0usize, false); QUERY_BLOCK];
        let mut q0 = 0;
        while q0 < nq {
            let b = QUERY_BLOCK.min(nq - q0);
            for (i, row) in queries[q0 * d..(q0 + b) * d].chunks_exact(d).enumerate() {
                let dst = &mut qf[i * d..(i + 1) * d];
                for (x, &y) in dst.iter_mut().zip(row) {
                    *x = (y * self.scale) as f32;
                }
                let t = libm::sqrtf(dst.iter().map(|v| v * v).sum()) + self.pmax;
                delta[i] = c * t * t + floor;
                best[i] = f32::INFINITY;
                lists[i] = Candidates {
                    len: 0,
                    overflow: false,
                };
            }
            let mut p0 = 0;
            while p0 < np {
                let w = POINT_BLOCK.min(np - p0);
                self.products(&qf[..b * d], p0, w, &mut dots, &mut work)?;
                let pn2 = &self.pn2[p0..p0 + w];
                chunk_minima(&dots[..b * w], pn2, w, &mut mins[..b * CHUNKS]);
                for i in 0..b {
                    let row = &dots[i * w..(i + 1) * w];
                    let row_mins = &mins[i * CHUNKS..(i + 1) * CHUNKS];
                    // The running bound min_j v_j + δ, then every j with v_j − δ ≤ it.
                    let block_min = row_mins
                        .iter()
                        .fold(f32::INFINITY, |m, &v| if v < m { v } else { m });
                    let m = best[i].min(block_min + delta[i]);
                    best[i] = m;
                    let thr = m + delta[i];
                    let list = &mut lists[i];
                    if list.overflow {
                        continue;
                    }
                    let (cj, cv) = (
                        &mut cand_j[i * MAX_CANDIDATES..(i + 1) * MAX_CANDIDATES],
                        &mut cand_v[i * MAX_CANDIDATES..(i + 1) * MAX_CANDIDATES],
                    );
                    for (c, &cm) in row_mins.iter().enumerate() {
                        if cm > thr {
                            continue;
                        }
                        for jj in (c..w).step_by(CHUNKS) {
                            let v = row[jj] + pn2[jj];
                            if v > thr {
                                continue;
                            }
                            if list.len == MAX_CANDIDATES {
                                // Drop the candidates the running bound has ruled out.
                                let mut k = 0;
                                for r in 0..list.len {
                                    if cv[r] <= thr {
                                        cj[k] = cj[r];
                                        cv[k] = cv[r];
                                        k += 1;
                                    }
                                }
                                list.len = k;
                                if k == MAX_CANDIDATES {
                                    list.overflow = true;
                                    break;
                                }
                            }
                            cj[list.len] = (p0 + jj) as u32;
                            cv[list.len] = v;
                            list.len += 1;
                        }
                        if list.overflow {
                            break;
                        }
                    }
                }
                p0 += w;
            }
            // Second pass for the overflowed queries, against their final bounds.
            let mut na = 0;
            for i in 0..b {
                if lists[i].overflow {
                    again[na] = i;
                    wide[na] = (0, false);
                    na += 1;
                }
            }
            if qf2.len() < na * d {
                qf2.resize(na * d, 0.0);
                wide_j.resize(na * RESCAN_CANDIDATES, 0);
            }
            for (r, &i) in again[..na].iter().enumerate() {
                qf2[r * d..(r + 1) * d].copy_from_slice(&qf[i * d..(i + 1) * d]);
            }
            #[cfg(test)]
            SECOND_PASSES.fetch_add(na, core::sync::atomic::Ordering::Relaxed);
            let mut p0 = 0;
            while na > 0 && p0 < np {
                let w = POINT_BLOCK.min(np - p0);
                self.products(&qf2[..na * d], p0, w, &mut dots, &mut work)?;
                let pn2 = &self.pn2[p0..p0 + w];
                for r in 0..na {
                    let i = again[r];
                    let thr = best[i] + delta[i];
                    let (len, full) = &mut wide[r];
                    if *full {
                        continue;
                    }
                    let cj = &mut wide_j[r * RESCAN_CANDIDATES..(r + 1) * RESCAN_CANDIDATES];
                    for (jj, (&x, &y)) in dots[r * w..(r + 1) * w].iter().zip(pn2).enumerate() {
                        if x + y <= thr {
                            if *len == RESCAN_CANDIDATES {
                                *full = true;
                                break;
                            }
                            cj[*len] = (p0 + jj) as u32;
                            *len += 1;
                        }
                    }
                }
                p0 += w;
            }
            let mut r = 0;
            for i in 0..b {
                let q = &queries[(q0 + i) * d..(q0 + i + 1) * d];
                let list = &lists[i];
                let thr = best[i] + delta[i];
                let (mut bd, mut bj) = (f64::INFINITY, usize::MAX);
                let mut consider = |j: usize| {
                    let dist = squared_distance(q, &self.exact[j * d..(j + 1) * d]);
                    if dist < bd || (dist == bd && j < bj) {
                        bd = dist;
                        bj = j;
                    }
                };
                let mut scan = false;
                if !list.overflow {
                    let base = i * MAX_CANDIDATES;
                    for k in 0..list.len {
                        if cand_v[base + k] <= thr {
                            consider(cand_j[base + k] as usize);
                        }
                    }
                } else {
                    let (len, full) = wide[r];
                    scan = full;
                    if !full {
                        for &j in &wide_j[r * RESCAN_CANDIDATES..r * RESCAN_CANDIDATES + len] {
                            consider(j as usize);
                        }
                    }
                    r += 1;
                }
                // The f64 distance itself can overflow (every far point then ties at ∞)
                // or, for data near f64's smallest numbers, underflow past what the bound
                // resolves: there, as when the second list overflowed, the full scan
                // decides.
                out[q0 + i] = if scan || !bd.is_finite() || (bd < f64::MIN_POSITIVE && self.tiny) {
                    self.scan(q)
                } else {
                    bj
                };
            }
            q0 += b;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::correspondence::KdTree;
    use crate::nn::rng::Rng;

    /// A standard normal draw (Box–Muller).
    fn normal(r: &mut Rng) -> f64 {
        let (u, v) = (r.uniform().max(1e-300), r.uniform());
        libm::sqrt(-2.0 * libm::log(u)) * libm::cos(core::f64::consts::TAU * v)
    }

    fn brute(q: &[f64], p: &[f64], d: usize) -> Vec<usize> {
        q.chunks_exact(d)
            .map(|q| {
                let mut best = (f64::INFINITY, 0);
                for (j, pj) in p.chunks_exact(d).enumerate() {
                    let s = squared_distance(q, pj);
                    if s < best.0 {
                        best = (s, j);
                    }
                }
                best.1
            })
            .collect()
    }

    #[test]
    fn equals_brute_force_and_the_kd_tree() {
        let mut rng = Rng::new(5);
        for &(nq, np, d) in &[(1, 1, 1), (300, 2500, 50), (700, 5000, 7), (5, 4100, 3)] {
            let p: Vec<f64> = (0..np * d).map(|_| normal(&mut rng)).collect();
            let q: Vec<f64> = (0..nq * d).map(|_| normal(&mut rng)).collect();
            let mut out = vec![0; nq];
            nearest_exact(&q, &p, d, &mut out).unwrap();
            assert_eq!(out, brute(&q, &p, d), "nq {nq} np {np} d {d}");
            let mut t = vec![0; nq];
            KdTree::new(&p, d).unwrap().nearest_all(&q, &mut t).unwrap();
            assert_eq!(out, t);
        }
    }

    #[test]
    fn close_calls_ties_and_duplicates() {
        // Points on a coarse grid, many duplicated: ties everywhere, near-ties that f32
        // cannot tell apart (a 1e-9 offset), and queries exactly on points.
        let mut rng = Rng::new(9);
        let d = 4;
        let mut p: Vec<f64> = (0..3000 * d)
            .map(|_| libm::floor(rng.uniform() * 4.0))
            .collect();
        for v in p[..400].iter_mut() {
            *v += 1e-9;
        }
        let mut q: Vec<f64> = p[..200 * d].to_vec();
        q.extend((0..300 * d).map(|_| rng.uniform() * 8.0 - 2.0));
        let mut out = vec![0; q.len() / d];
        nearest_exact(&q, &p, d, &mut out).unwrap();
        assert_eq!(out, brute(&q, &p, d));
        // Large and tiny magnitudes (outside f32's range) are scaled, not overflowed.
        for s in [1e200, 1e-200] {
            let ps: Vec<f64> = p.iter().map(|v| v * s).collect();
            let qs: Vec<f64> = q.iter().map(|v| v * s).collect();
            nearest_exact(&qs, &ps, d, &mut out).unwrap();
            assert_eq!(out, brute(&qs, &ps, d), "scale {s}");
        }
    }

    #[test]
    fn calls_that_f32_cannot_make() {
        // Far from the origin, points whose distances to the query differ by ~1e-4 while f32
        // resolves e_j = ‖p‖² − 2q·p only to ~0.06: the f64 re-check decides. 40 such points
        // fit the candidate list; 300 overflow it and take the second pass; 1 500 overflow
        // that too and take the full scan.
        let mut rng = Rng::new(11);
        let before = SECOND_PASSES.load(core::sync::atomic::Ordering::Relaxed);
        for n in [40usize, 300, 1500] {
            let mut p = Vec::new();
            for _ in 0..n {
                p.extend([1000.0 + (rng.uniform() - 0.5) * 0.04, 1.0, 0.0]);
            }
            for _ in 0..500 {
                p.extend([rng.uniform() * 100.0, 50.0 + rng.uniform(), 3.0]);
            }
            let q = [1000.0, 0.0, 0.0, 1000.0, 0.0, 1e-7];
            let mut out = vec![0; 2];
            nearest_exact(&q, &p, 3, &mut out).unwrap();
            assert_eq!(out, brute(&q, &p, 3), "{n}");
        }
        // The 300- and 1 500-point clusters went through the second pass (other tests may
        // add to the count meanwhile, never take from it).
        let after = SECOND_PASSES.load(core::sync::atomic::Ordering::Relaxed);
        assert!(after >= before + 4, "{before} -> {after}");
    }

    #[test]
    fn clustered_points_need_the_second_pass() {
        // Tight clusters in 50 dimensions (spectral-embedding-like): many points about as
        // close as the nearest, so first-pass lists overflow; the answers stay exact.
        let mut rng = Rng::new(13);
        let d = 50;
        let centers: Vec<f64> = (0..20 * d).map(|_| normal(&mut rng)).collect();
        let mut p = Vec::new();
        // More points than one block holds, so the second pass streams several.
        for c in 0..5000 {
            let k = c % 20;
            for x in 0..d {
                p.push(centers[k * d + x] + 1e-4 * normal(&mut rng));
            }
        }
        let q: Vec<f64> = (0..600)
            .flat_map(|i| {
                let k = i % 20;
                let off = 3e-4 * normal(&mut rng);
                (0..d).map(move |x| (k, x, off))
            })
            .map(|(k, x, off)| centers[k * d + x] + off * (1.0 + x as f64 / 50.0))
            .collect();
        let before = SECOND_PASSES.load(core::sync::atomic::Ordering::Relaxed);
        let mut out = vec![0; 600];
        nearest_exact(&q, &p, d, &mut out).unwrap();
        assert_eq!(out, brute(&q, &p, d));
        assert!(SECOND_PASSES.load(core::sync::atomic::Ordering::Relaxed) > before);
    }

    #[test]
    fn bad_inputs_are_errors() {
        let p = [0.0, 1.0, 2.0, 3.0];
        let mut o = [0usize; 1];
        assert!(nearest_exact(&[0.0, 0.0], &p, 0, &mut o).is_err());
        assert!(nearest_exact(&[0.0, 0.0], &[], 2, &mut o).is_err());
        assert!(nearest_exact(&[0.0, 0.0], &p[..3], 2, &mut o).is_err());
        assert!(nearest_exact(&[0.0, f64::NAN], &p, 2, &mut o).is_err());
        assert!(nearest_exact(&[0.0, 0.0], &[f64::INFINITY, 0.0], 2, &mut o).is_err());
        assert!(nearest_exact(&[0.0, 0.0], &p, 2, &mut [0usize; 2]).is_err());
        nearest_exact(&[2.1, 2.9], &p, 2, &mut o).unwrap();
        assert_eq!(o, [1]);
    }
}
