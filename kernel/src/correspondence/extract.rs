//! From functional maps to vertex maps (digest §4e), and ZoomOut refinement
//! (Melzi et al., SIGGRAPH Asia 2019).
//!
//! With `C` (`k × k`) taking coefficients on shape 1 to shape 2 (`Φ₂ C ≈ Π₂₁ Φ₁`), DUO-FM
//! sends each source vertex `x` to the target vertex whose row of `Φ₂[:, :k] C` is nearest
//! to `Φ₁[x, :k]` ([`map_from_fmap`]; the search is exact, by blocked products with an `f64`
//! re-check, [`nearest_exact`], the same answer as a k-d tree in a fraction of its time).
//!
//! ZoomOut ([`zoomout`]) alternates, for `k = k_init, k_init + step, …, k_final`:
//! `C₂₁ = Φ₁[:, :k]ᵀ M₁ Φ₂[T₁₂, :k]` (the pull-back of the target basis through the current
//! map, projected on the source basis), then the map of `C = C₂₁ᵀ` the same way as above:
//! `T₁₂(x) = argmin_j ‖Φ₁[x, :k] − (Φ₂[:, :k] C₂₁ᵀ)[j]‖`. This is pyFM's `zoomout_refine`
//! (its default conversion `FM_to_p2p(use_adj=False)`, with the area matrix) with the two
//! shapes' roles exchanged so that it returns `T₁₂`; the other conversion,
//! `argmin_j ‖Φ₂[j] − (Φ₁ C₂₁)[x]‖`, refines far worse (FAUST_r pair 080 → 081 from the
//! unrefined DUO-FM map: 1.95 → 1.22 this way, → 2.29 that way).
//! Its nearest neighbours are found by blocked `f32` products
//! (`‖q − p‖² = ‖p‖² − 2 q·p + ‖q‖²`), which in 30–100 dimensions beat a tree.

use alloc::vec;
use alloc::vec::Vec;

use crate::correspondence::nearest::nearest_exact;
use crate::dense::ordered::{add_products_ordered, Strided};
use crate::dense::{gemm, gemm_req, gemm_req_for, MatMut, MatRef};
use crate::error::{Error, Result};

/// Copies the first `k` columns of an `n × ld` row-major basis.
fn leading(phi: &[f64], n: usize, ld: usize, k: usize) -> Result<Vec<f64>> {
    if k > ld || phi.len() < n * ld {
        return Err(Error::ShapeMismatch {
            what: "basis size (k ≤ eigenvectors available)",
            expected: k,
            got: ld,
        });
    }
    let mut out = vec![0.0; n * k];
    for i in 0..n {
        out[i * k..(i + 1) * k].copy_from_slice(&phi[i * ld..i * ld + k]);
    }
    Ok(out)
}

/// `T₁₂` from `C` (`k × k`, row-major): `phi1` is `n1 × ld1`, `phi2` is `n2 × ld2`.
#[allow(clippy::too_many_arguments)]
pub fn map_from_fmap(
    phi1: &[f64],
    n1: usize,
    ld1: usize,
    phi2: &[f64],
    n2: usize,
    ld2: usize,
    c: &[f64],
    k: usize,
) -> Result<Vec<usize>> {
    if c.len() != k * k {
        return Err(Error::ShapeMismatch {
            what: "functional map (k × k)",
            expected: k * k,
            got: c.len(),
        });
    }
    let q = leading(phi1, n1, ld1, k)?;
    let p2 = leading(phi2, n2, ld2, k)?;
    let mut emb = vec![0.0; n2 * k];
    // Two workspaces, each sized for this product: it may use two threads (with the
    // `parallel` feature), and a small heap need not find room for the largest product's.
    let mut work = vec![0.0; 2 * gemm_req_for(n2, k, k)];
    gemm(
        1.0,
        MatRef::row_major(&p2, n2, k)?,
        MatRef::row_major(c, k, k)?,
        0.0,
        MatMut::row_major(&mut emb, n2, k)?,
        &mut work,
    )?;
    let mut t12 = vec![0usize; n1];
    nearest_exact(&q, &emb, k, &mut t12)?;
    Ok(t12)
}

/// For each row of `queries` (`nq × d`), the index of the nearest row of `points`
/// (`np × d`), by blocked `f32` products. Ties go to the lowest index.
pub fn nearest_rows(queries: &[f32], points: &[f32], d: usize) -> Result<Vec<usize>> {
    if d == 0
        || !queries.len().is_multiple_of(d)
        || !points.len().is_multiple_of(d)
        || points.is_empty()
    {
        return Err(Error::InvalidParameter {
            what: "nearest_rows: bad dimensions or no points",
        });
    }
    let (nq, np) = (queries.len() / d, points.len() / d);
    let pn: Vec<f32> = points
        .chunks_exact(d)
        .map(|p| p.iter().map(|v| v * v).sum())
        .collect();
    const BLOCK: usize = 256;
    let mut dots = vec![0.0f32; BLOCK * np];
    // Two workspaces: the products may use two threads (with the `parallel` feature).
    let mut work = vec![0.0f32; 2 * gemm_req()];
    let mut out = vec![0usize; nq];
    let pm = MatRef::row_major(points, np, d)?.t();
    let mut q0 = 0;
    while q0 < nq {
        let b = BLOCK.min(nq - q0);
        gemm(
            1.0,
            MatRef::row_major(&queries[q0 * d..(q0 + b) * d], b, d)?,
            pm,
            0.0,
            MatMut::row_major(&mut dots[..b * np], b, np)?,
            &mut work,
        )?;
        for i in 0..b {
            let row = &dots[i * np..(i + 1) * np];
            let (mut best, mut arg) = (f32::INFINITY, 0);
            for (j, (&dp, &n2)) in row.iter().zip(&pn).enumerate() {
                let v = n2 - 2.0 * dp;
                if v < best {
                    best = v;
                    arg = j;
                }
            }
            out[q0 + i] = arg;
        }
        q0 += b;
    }
    Ok(out)
}

/// ZoomOut refinement of `t12` in place, from `k_init` to `k_final` eigenvectors in steps of
/// `step`. `phi1` (`n1 × ld1`) and `phi2` (`n2 × ld2`) are M-orthonormal bases, `mass1` the
/// source's lumped mass.
#[allow(clippy::too_many_arguments)]
pub fn zoomout(
    phi1: &[f64],
    n1: usize,
    ld1: usize,
    mass1: &[f64],
    phi2: &[f64],
    n2: usize,
    ld2: usize,
    t12: &mut [usize],
    k_init: usize,
    k_final: usize,
    step: usize,
) -> Result<()> {
    if step == 0 || k_init == 0 || k_init > k_final || k_final > ld1.min(ld2) {
        return Err(Error::InvalidParameter {
            what: "ZoomOut sizes (0 < k_init ≤ k_final ≤ eigenvectors, step > 0)",
        });
    }
    if t12.len() != n1 || mass1.len() != n1 || t12.iter().any(|&t| t >= n2) {
        return Err(Error::ShapeMismatch {
            what: "ZoomOut map or mass",
            expected: n1,
            got: t12.len(),
        });
    }
    // The buffers of the largest step, allocated once; each step uses their leading parts.
    let kf = k_final;
    let mut c21t = vec![0.0f64; kf * kf];
    // One part's workspace per thread of the largest step (no smaller step splits if it does not).
    let parts = if two_parts(n1, kf) { 2 } else { 1 };
    let mut work = vec![0.0f64; parts * pulled_back_req(kf)];
    let mut q = vec![0.0f64; n1 * kf];
    let mut pts = vec![0.0f64; n2 * kf];
    let mut t = vec![0usize; n1];
    let mut k = k_init;
    loop {
        // C21 = Φ1ᵀ M1 Φ2[T12]  (k × k), kept transposed.
        let c21t = &mut c21t[..k * k];
        pulled_back_fmap(phi1, ld1, mass1, phi2, ld2, t12, k, &mut work, c21t);
        // Queries Φ1[x, :k], points Φ2[:, :k] C21ᵀ, searched exactly in f64: with the two
        // products' fixed rounding, the same map on every platform.
        let q = &mut q[..n1 * k];
        for x in 0..n1 {
            q[x * k..(x + 1) * k].copy_from_slice(&phi1[x * ld1..x * ld1 + k]);
        }
        let pts = &mut pts[..n2 * k];
        embed_points(phi2, ld2, k, c21t, pts);
        crate::correspondence::nearest_exact(q, pts, k, &mut t)?;
        t12.copy_from_slice(&t);
        if k == k_final {
            break;
        }
        k = (k + step).min(k_final);
    }
    Ok(())
}

/// Source vertices per block of the pulled-back map's sum: their weighted rows and their
/// images' rows are gathered once and stay in cache while the output's tiles run past.
const PULL_ROWS: usize = 64;

/// Workspace of one part of [`pulled_back_fmap`] for `k` eigenvectors (floats).
const fn pulled_back_req(k: usize) -> usize {
    2 * PULL_ROWS * k
}

/// Whether ZoomOut's products of `n` rows on `k` eigenvectors run on a second thread: when
/// there is one ([`crate::par::forks`]) and the work is worth its start.
fn two_parts(n: usize, k: usize) -> bool {
    crate::par::forks(2) && n * k * k >= 1 << 20
}

/// ZoomOut's functional map from a vertex map, transposed (`c21t[b·k + a] = C21[a, b]`,
/// `C21 = Φ1ᵀ M1 Φ2[T12]` on `k` eigenvectors; `work`: `pulled_back_req(k)` floats for each
/// part, two when [`two_parts`]):
/// each entry the sum over `x` in order of `(m_x Φ1[x, a]) · Φ2[T12 x, b]`, one rounded
/// product at a time (`dense::ordered`), so the same bits on every platform and with one
/// thread or two (which take half of the rows `b` each).
#[allow(clippy::too_many_arguments)]
fn pulled_back_fmap(
    phi1: &[f64],
    ld1: usize,
    mass1: &[f64],
    phi2: &[f64],
    ld2: usize,
    t12: &[usize],
    k: usize,
    work: &mut [f64],
    c21t: &mut [f64],
) {
    // Each part weighs the source rows itself (`n·k` products against its `n·k·nb` sums)
    // rather than sharing them and waiting for the other.
    let part = |b0: usize, nb: usize, work: &mut [f64], out: &mut [f64]| {
        out.fill(0.0);
        let (w, g) = work[..pulled_back_req(k)].split_at_mut(PULL_ROWS * k);
        for x0 in (0..t12.len()).step_by(PULL_ROWS) {
            let r = PULL_ROWS.min(t12.len() - x0);
            for (s, x) in (x0..x0 + r).enumerate() {
                let m = mass1[x];
                for (o, &u) in w[s * k..(s + 1) * k].iter_mut().zip(&phi1[x * ld1..]) {
                    *o = m * u;
                }
                g[s * nb..(s + 1) * nb].copy_from_slice(&phi2[t12[x] * ld2 + b0..][..nb]);
            }
            let l = Strided {
                data: &g[..r * nb],
                ss: nb,
                si: 1,
            };
            add_products_ordered(l, &w[..r * k], k, r, nb, k, out, k);
        }
    };
    let c21t = &mut c21t[..k * k];
    if two_parts(t12.len(), k) {
        let h = k / 2;
        let (oa, ob) = c21t.split_at_mut(h * k);
        let (wa, wb) = work.split_at_mut(pulled_back_req(k));
        crate::par::join(2, || part(0, h, wa, oa), || part(h, k - h, wb, ob));
    } else {
        part(0, k, work, c21t);
    }
}

/// ZoomOut's target points `Φ2[:, :k] C21ᵀ` (`pts`: `n2 × k`) from the transposed map
/// `c21t`: each entry summed over `b` in order from −0, as `Iterator::sum` does
/// (`dense::ordered`: the same bits on every platform and with one thread or two, which
/// take half of the rows each).
fn embed_points(phi2: &[f64], ld2: usize, k: usize, c21t: &[f64], pts: &mut [f64]) {
    let part = |j0: usize, out: &mut [f64]| {
        out.fill(-0.0);
        let l = Strided {
            data: &phi2[j0 * ld2..],
            ss: 1,
            si: ld2,
        };
        add_products_ordered(l, c21t, k, k, out.len() / k, k, out, k);
    };
    let n2 = pts.len() / k;
    if two_parts(n2, k) {
        let h = n2 / 2;
        let (pa, pb) = pts.split_at_mut(h * k);
        crate::par::join(2, || part(0, pa), || part(h, pb));
    } else {
        part(0, pts);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_values::uniform as values;

    /// ZoomOut's two products, in one or two parts, give the plain loops' bits (the map
    /// they decide must not depend on the machine or the threads).
    #[test]
    fn products_keep_the_plain_loops_bits() {
        // 900 · 37² is above the two-part threshold, 50 · 37² below.
        for &(n1, n2, k, ld) in &[(900, 1000, 37, 40), (50, 60, 37, 37), (700, 650, 44, 50)] {
            let (phi1, phi2) = (values(n1 * ld, 1), values(n2 * ld, 2));
            let mass1: Vec<f64> = values(n1, 3).iter().map(|v| v + 1.0).collect();
            let t12: Vec<usize> = (0..n1).map(|x| (x * 7919 + 13) % n2).collect();
            let mut work = vec![0.0; 2 * pulled_back_req(k)];
            let mut c21t = vec![0.0; k * k];
            pulled_back_fmap(&phi1, ld, &mass1, &phi2, ld, &t12, k, &mut work, &mut c21t);
            let mut want = vec![0.0f64; k * k];
            for (x, &tx) in t12.iter().enumerate() {
                for b in 0..k {
                    for a in 0..k {
                        want[b * k + a] += (mass1[x] * phi1[x * ld + a]) * phi2[tx * ld + b];
                    }
                }
            }
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&c21t), bits(&want), "C21, {n1} × {k}");
            let mut pts = vec![0.0; n2 * k];
            embed_points(&phi2, ld, k, &c21t, &mut pts);
            let want: Vec<f64> = (0..n2 * k)
                .map(|e| {
                    let (j, a) = (e / k, e % k);
                    (0..k).map(|b| phi2[j * ld + b] * c21t[b * k + a]).sum()
                })
                .collect();
            assert_eq!(bits(&pts), bits(&want), "points, {n2} × {k}");
        }
    }
}
