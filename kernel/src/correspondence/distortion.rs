//! A map's geodesic distortion: how far it is from an isometry, without ground truth.
//!
//! For a vertex map `T: A → B`, sources `S` on `A` and vertex masses `m` on `A`,
//!
//! ```text
//! D(T) = 1/|S| · Σ_{s ∈ S} Σ_v m_v |d_A(s, v) − d_B(T(s), T(v))| / Σ_v m_v
//! ```
//!
//! with `d` the exact edge-graph distances of [`geodesic`](super::geodesic): the mean
//! change of geodesic distance the map makes, in the shapes' own units (`√area` on the unit-area
//! shapes matching works on). It is the averaged form of the metric distortion that
//! Bronstein, Bronstein & Kimmel (GMDS, PNAS 2006) minimise. The sources are `n` farthest
//! points on `A` (the first is vertex 0, each next is a vertex farthest from those chosen,
//! lowest index among ties), so the figure is deterministic and covers the whole shape at
//! `2n` Dijkstra runs. Pairs with a vertex the other's source cannot reach (another
//! component) on either side are left out.
//!
//! An intrinsic symmetry has no distortion: `D` cannot tell a map from its mirror image (the
//! health report's orientation figures do). What it tells apart is a map that sends a part
//! to the wrong place (a leg onto the other leg, twisted) from one that does not: the first
//! stretches the distances from that part to the rest.

use super::geodesic::{geodesic_distances, DijkstraWork, EdgeGraph};
use crate::error::{Error, Result};
use alloc::vec;

/// The distortion `D(t)` (module docs) of `t` (one vertex of `B` per vertex of `A`) from `n_sources`
/// farthest-point sources on `A`; `mass_a` holds one mass per vertex of `A`.
///
/// Errors: [`Error::ShapeMismatch`] when `t` or `mass_a` is not one per vertex of `A`,
/// [`Error::InvalidParameter`] when an image is not a vertex of `B`, when `n_sources` is 0
/// or when `A` has no mass, and [`Error::OutOfMemory`].
pub fn geodesic_distortion(
    graph_a: &EdgeGraph,
    mass_a: &[f64],
    graph_b: &EdgeGraph,
    t: &[usize],
    n_sources: usize,
) -> Result<f64> {
    let (na, nb) = (graph_a.n_vertices(), graph_b.n_vertices());
    for (what, len) in [
        ("distortion map (one image per source vertex)", t.len()),
        ("distortion masses (one per source vertex)", mass_a.len()),
    ] {
        if len != na {
            return Err(Error::ShapeMismatch {
                what,
                expected: na,
                got: len,
            });
        }
    }
    if t.iter().any(|&j| j >= nb) {
        return Err(Error::InvalidParameter {
            what: "map index out of range",
        });
    }
    let total_mass: f64 = mass_a.iter().sum();
    if n_sources == 0 || total_mass.is_nan() || total_mass <= 0.0 {
        return Err(Error::InvalidParameter {
            what: "distortion needs at least one source and a positive total mass",
        });
    }
    let mut work = DijkstraWork::for_graph(graph_a)?;
    let mut work_b = DijkstraWork::for_graph(graph_b)?;
    let mut da = vec![0.0; na];
    let mut db = vec![0.0; nb];
    // Distance of every vertex to the sources chosen so far (the farthest-point sampling).
    let mut nearest_source = vec![f64::INFINITY; na];
    let (mut sum, mut weight) = (0.0, 0.0);
    let mut s = 0;
    for _ in 0..n_sources.min(na) {
        geodesic_distances(&mut da, graph_a, s, &mut work)?;
        geodesic_distances(&mut db, graph_b, t[s], &mut work_b)?;
        for v in 0..na {
            let (x, y) = (da[v], db[t[v]]);
            if x.is_finite() && y.is_finite() {
                sum += mass_a[v] * (x - y).abs();
                weight += mass_a[v];
            }
            if da[v] < nearest_source[v] {
                nearest_source[v] = da[v];
            }
        }
        // Next source: the vertex farthest from the chosen ones (unreachable ones first, so
        // every component gets a source).
        s = (0..na).fold(0, |best, v| {
            if nearest_source[v] > nearest_source[best] {
                v
            } else {
                best
            }
        });
    }
    Ok(if weight > 0.0 { sum / weight } else { 0.0 })
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use alloc::vec::Vec;

    /// A bumpy sphere (162 vertices, no symmetry but the mirror `x → −x`), its faces and
    /// unit vertex masses (shared by the anchor remap's tests).
    pub(crate) fn shape() -> (Vec<[f64; 3]>, Vec<[usize; 3]>, Vec<f64>) {
        let m = crate::mesh::shapes::icosphere(2);
        let v: Vec<[f64; 3]> = m
            .vertices()
            .iter()
            .map(|p| {
                let r = 1.0 + 0.3 * p[1] + 0.2 * p[2] * p[2];
                [r * p[0], r * p[1], r * p[2]]
            })
            .collect();
        let f = m.faces().iter().map(|f| f.map(|i| i as usize)).collect();
        let n = v.len();
        (v, f, vec![1.0; n])
    }

    /// All-pairs distances by Floyd–Warshall on the edge lengths (the independent
    /// reference for Dijkstra's), and the distortion over all vertices as sources.
    fn dense(v: &[[f64; 3]], f: &[[usize; 3]]) -> Vec<Vec<f64>> {
        let n = v.len();
        let mut d = vec![vec![f64::INFINITY; n]; n];
        for i in 0..n {
            d[i][i] = 0.0;
        }
        for t in f {
            for (i, j) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
                let l = libm::sqrt((0..3).map(|k| (v[i][k] - v[j][k]).powi(2)).sum::<f64>());
                d[i][j] = l;
                d[j][i] = l;
            }
        }
        for k in 0..n {
            for i in 0..n {
                for j in 0..n {
                    if d[i][k] + d[k][j] < d[i][j] {
                        d[i][j] = d[i][k] + d[k][j];
                    }
                }
            }
        }
        d
    }

    /// The vertex of `v` nearest the point `m`.
    fn nearest(v: &[[f64; 3]], m: [f64; 3]) -> usize {
        let dist = |a: usize| (0..3).map(|k| (v[a][k] - m[k]).powi(2)).sum::<f64>();
        (0..v.len())
            .min_by(|&a, &b| dist(a).total_cmp(&dist(b)))
            .unwrap()
    }

    fn mirror_map(v: &[[f64; 3]]) -> Vec<usize> {
        v.iter().map(|p| nearest(v, [-p[0], p[1], p[2]])).collect()
    }

    #[test]
    fn isometries_have_none_and_all_sources_match_the_dense_definition() {
        let (v, f, m) = shape();
        let g = EdgeGraph::new(&v, &f).unwrap();
        let id: Vec<usize> = (0..v.len()).collect();
        assert_eq!(geodesic_distortion(&g, &m, &g, &id, 8).unwrap(), 0.0);
        // The mirror is an isometry of the mesh (up to its vertex snapping): no distortion,
        // far less than a map that sends the upper half onto the lower one.
        let mir = mirror_map(&v);
        let dm = geodesic_distortion(&g, &m, &g, &mir, 8).unwrap();
        let folded: Vec<usize> = (0..v.len())
            .map(|i| if v[i][1] > 0.0 { mir_y(&v, i) } else { i })
            .collect();
        let df = geodesic_distortion(&g, &m, &g, &folded, 8).unwrap();
        assert!(dm < 1e-9, "{dm}");
        assert!(df > 0.1, "{df}");
        // With every vertex as a source, the definition from the dense distance matrix.
        let d = dense(&v, &f);
        let n = v.len();
        let mut want = 0.0;
        for s in 0..n {
            for u in 0..n {
                want += (d[s][u] - d[folded[s]][folded[u]]).abs();
            }
        }
        want /= (n * n) as f64;
        let got = geodesic_distortion(&g, &m, &g, &folded, n).unwrap();
        assert!((got - want).abs() < 1e-12 * want.max(1.0), "{got} {want}");
    }

    /// The vertex nearest the reflection of vertex `i` through the plane `y = 0`.
    fn mir_y(v: &[[f64; 3]], i: usize) -> usize {
        nearest(v, [v[i][0], -v[i][1], v[i][2]])
    }

    #[test]
    fn bad_input_is_an_error() {
        let (v, f, m) = shape();
        let g = EdgeGraph::new(&v, &f).unwrap();
        let id: Vec<usize> = (0..v.len()).collect();
        assert!(geodesic_distortion(&g, &m, &g, &id[1..], 4).is_err());
        assert!(geodesic_distortion(&g, &m[1..], &g, &id, 4).is_err());
        assert!(geodesic_distortion(&g, &m, &g, &id, 0).is_err());
        let mut out = id.clone();
        out[3] = v.len();
        assert!(geodesic_distortion(&g, &m, &g, &out, 4).is_err());
        assert!(geodesic_distortion(&g, &vec![0.0; v.len()], &g, &id, 4).is_err());
    }
}
