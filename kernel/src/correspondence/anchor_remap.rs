//! Re-mapping a torn map from the anchors it keeps consistent with one another.
//!
//! A map that sends a part to the wrong place (a leg onto the other leg, twisted) is still
//! right on the rest of the surface, and the geodesic distances say which part is which: on
//! a near-isometric pair, two source points `x, y` that the map sends to the right places
//! have `d_A(x, y) ≈ d_B(T x, T y)`, while a point on the misplaced part is as far from its
//! neighbours on `A` as before but not from their images on `B`. So, for a vertex map
//! `T: A → B`:
//!
//! 1. anchors `a₁ … a_m`: farthest points on `A` (the first is vertex 0, each next a vertex
//!    farthest from those chosen, lowest index among ties), with their images `T aᵢ`;
//! 2. the disagreement of two anchors, `E_ij = |d_A(aᵢ, a_j) − d_B(T aᵢ, T a_j)|`, and the
//!    consistent set `R`: starting from all anchors, the one with the largest mean
//!    disagreement with the others of `R` leaves it (lowest index among ties) until every
//!    mean is below [`AnchorParams::tolerance`] or [`AnchorParams::min_kept`] are left;
//! 3. every source vertex `x` is described by its distances to the consistent anchors,
//!    `(d_A(x, aᵣ))_{r ∈ R}`, every target vertex `y` by `(d_B(y, T aᵣ))_{r ∈ R}`, and `x`
//!    goes to the target vertex with the nearest description (`nearest_exact`).
//!
//! This is the geodesic-distance descriptor of GMDS-style matching (Bronstein, Bronstein &
//! Kimmel, PNAS 2006) and of landmark-based remapping (the "geodesic distance to landmarks"
//! embedding), with the landmarks taken from the map itself by a consensus of its pairwise
//! distances, much as RANSAC keeps the matches that agree. Distances cannot tell a map from
//! its mirror image, nor a person from the same person turned front to back (orientation
//! kept, nearly every distance too): when the consistent anchors are too few to pin the
//! whole shape, the remap may come out so, and the caller must check it (`matching` hands it
//! over only when it keeps most of the map where it was and tears less). The remap is raw (a
//! nearest description per vertex); the caller refines it by ZoomOut.

use super::geodesic::{geodesic_distances, DijkstraWork, EdgeGraph};
use super::nearest::nearest_exact;
use crate::error::{Error, Result};
use alloc::vec;
use alloc::vec::Vec;

/// Settings of [`anchor_remap`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AnchorParams {
    /// Farthest-point anchors on the source.
    pub anchors: usize,
    /// Mean disagreement (in the shapes' units: `√area` on unit-area shapes) below which
    /// the remaining anchors are all kept.
    pub tolerance: f64,
    /// Anchors kept at least.
    pub min_kept: usize,
}

impl Default for AnchorParams {
    fn default() -> Self {
        AnchorParams {
            anchors: 64,
            tolerance: 0.02,
            min_kept: 8,
        }
    }
}

/// The anchors of [`anchor_remap`] (module docs) and the ones the map `t` keeps consistent:
/// `(kept, da, db)`, `kept` the rows (in anchor order) of `da`, which holds `d_A(aᵣ, ·)` (`na`
/// per anchor), and of `db`, which holds `d_B(T aᵣ, ·)` (`nb` per anchor).
fn consistent_anchors(
    graph_a: &EdgeGraph,
    graph_b: &EdgeGraph,
    t: &[usize],
    p: &AnchorParams,
) -> Result<(Vec<usize>, Vec<f64>, Vec<f64>)> {
    let (na, nb) = (graph_a.n_vertices(), graph_b.n_vertices());
    let m = p.anchors.min(na);
    let mut work_a = DijkstraWork::for_graph(graph_a)?;
    let mut work_b = DijkstraWork::for_graph(graph_b)?;
    let mut da = vec![0.0; m * na];
    let mut db = vec![0.0; m * nb];
    let mut anchors = Vec::with_capacity(m);
    let mut nearest_anchor = vec![f64::INFINITY; na];
    let mut s = 0;
    for r in 0..m {
        anchors.push(s);
        let row = &mut da[r * na..(r + 1) * na];
        geodesic_distances(row, graph_a, s, &mut work_a)?;
        geodesic_distances(&mut db[r * nb..(r + 1) * nb], graph_b, t[s], &mut work_b)?;
        for (n, &d) in nearest_anchor.iter_mut().zip(row.iter()) {
            if d < *n {
                *n = d;
            }
        }
        // Next anchor: the vertex farthest from the chosen ones (unreachable ones first).
        s = (0..na).fold(0, |best, v| {
            if nearest_anchor[v] > nearest_anchor[best] {
                v
            } else {
                best
            }
        });
    }
    // Disagreements; an anchor pair in different components disagrees by nothing it
    // can be judged on, so it counts as 0 (it is no evidence either way).
    let mut e = vec![0.0; m * m];
    for i in 0..m {
        for j in 0..m {
            let (x, y) = (da[i * na + anchors[j]], db[i * nb + t[anchors[j]]]);
            if x.is_finite() && y.is_finite() {
                e[i * m + j] = (x - y).abs();
            }
        }
    }
    let mut kept: Vec<usize> = (0..m).collect();
    while kept.len() > p.min_kept.max(1) {
        let mean = |i: usize| kept.iter().map(|&j| e[i * m + j]).sum::<f64>() / kept.len() as f64;
        let (worst, worst_mean) =
            kept.iter()
                .enumerate()
                .fold((0, f64::NEG_INFINITY), |b, (k, &i)| {
                    let v = mean(i);
                    if v > b.1 {
                        (k, v)
                    } else {
                        b
                    }
                });
        if worst_mean < p.tolerance {
            break;
        }
        kept.remove(worst);
    }
    Ok((kept, da, db))
}

/// The remap of `t` (one vertex of `B` per vertex of `A`) from the anchors it keeps
/// consistent (module docs): one vertex of `B` per vertex of `A`, raw (no ZoomOut).
///
/// Errors: [`Error::ShapeMismatch`] when `t` is not one image per vertex of `A`,
/// [`Error::InvalidParameter`] when an image is not a vertex of `B` or `p` asks for no
/// anchor, and [`Error::OutOfMemory`].
pub fn anchor_remap(
    graph_a: &EdgeGraph,
    graph_b: &EdgeGraph,
    t: &[usize],
    p: &AnchorParams,
) -> Result<Vec<usize>> {
    let (na, nb) = (graph_a.n_vertices(), graph_b.n_vertices());
    if t.len() != na {
        return Err(Error::ShapeMismatch {
            what: "anchor remap map (one image per source vertex)",
            expected: na,
            got: t.len(),
        });
    }
    if t.iter().any(|&j| j >= nb) {
        return Err(Error::InvalidParameter {
            what: "map index out of range",
        });
    }
    if p.anchors == 0 || na == 0 {
        return Err(Error::InvalidParameter {
            what: "anchor remap needs at least one anchor",
        });
    }
    let (kept, da, db) = consistent_anchors(graph_a, graph_b, t, p)?;
    let k = kept.len();
    // Descriptions row by row (a vertex's distances to the kept anchors); a vertex another
    // component holds gets the largest finite distance of its shape instead of infinity.
    let rows = |d: &[f64], n: usize| -> Vec<f64> {
        let cap = kept
            .iter()
            .flat_map(|&r| &d[r * n..(r + 1) * n])
            .filter(|v| v.is_finite())
            .fold(0.0f64, |m, &v| m.max(v));
        let mut x = vec![0.0; n * k];
        for (c, &r) in kept.iter().enumerate() {
            for v in 0..n {
                let d = d[r * n + v];
                x[v * k + c] = if d.is_finite() { d } else { cap };
            }
        }
        x
    };
    let (xa, xb) = (rows(&da, na), rows(&db, nb));
    let mut out = vec![0usize; na];
    nearest_exact(&xa, &xb, k, &mut out)?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::correspondence::geodesic_distortion;

    /// The distortion tests' bumpy sphere (162 vertices, only the mirror `x → −x`).
    fn shape() -> (Vec<[f64; 3]>, Vec<[usize; 3]>) {
        let (v, f, _) = crate::correspondence::distortion::tests::shape();
        (v, f)
    }

    #[test]
    fn a_map_wrong_on_one_part_is_set_right_from_the_rest() {
        let (v, f) = shape();
        let g = EdgeGraph::new(&v, &f).unwrap();
        let n = v.len();
        let id: Vec<usize> = (0..n).collect();
        // The identity, scrambled on the cap z > 0.6: those vertices go to a fixed vertex
        // of the other end, as a misplaced part does.
        let far = (0..n).fold(0, |b, i| if v[i][2] < v[b][2] { i } else { b });
        let broken: Vec<usize> = (0..n)
            .map(|i| if v[i][2] > 0.6 { (far + i) % n } else { i })
            .collect();
        let wrong = (0..n).filter(|&i| broken[i] != i).count();
        assert!(wrong > 10, "{wrong}");
        let p = AnchorParams {
            anchors: 24,
            tolerance: 0.05,
            min_kept: 6,
        };
        let fixed = anchor_remap(&g, &g, &broken, &p).unwrap();
        let still = (0..n).filter(|&i| fixed[i] != i).count();
        assert!(still * 10 < wrong, "{still} of {n} wrong, {wrong} before");
        let m = vec![1.0; n];
        let before = geodesic_distortion(&g, &m, &g, &broken, 8).unwrap();
        let after = geodesic_distortion(&g, &m, &g, &fixed, 8).unwrap();
        assert!(after < 0.5 * before, "{after} against {before}");
        // A map it already keeps consistent everywhere comes back as it is.
        assert_eq!(anchor_remap(&g, &g, &id, &p).unwrap(), id);
    }

    #[test]
    fn bad_input_is_an_error() {
        let (v, f) = shape();
        let g = EdgeGraph::new(&v, &f).unwrap();
        let id: Vec<usize> = (0..v.len()).collect();
        let p = AnchorParams::default();
        assert!(anchor_remap(&g, &g, &id[1..], &p).is_err());
        let mut out = id.clone();
        out[5] = v.len();
        assert!(anchor_remap(&g, &g, &out, &p).is_err());
        let none = AnchorParams { anchors: 0, ..p };
        assert!(anchor_remap(&g, &g, &id, &none).is_err());
    }
}
