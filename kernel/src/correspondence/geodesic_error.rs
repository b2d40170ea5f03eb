//! The benchmark score of a vertex map: normalised geodesic error and mirror fraction.
//!
//! **Error** (digest §5; the protocol of DUO-FM, GeomFmaps and ULRSSM). Given a map `T12`
//! (one target vertex per source vertex), the ground truth `vts1`, `vts2` (template point
//! `k` is `vts1[k]` on shape 1 and `vts2[k]` on shape 2) and the geodesic distance `d₂` on
//! shape 2,
//!
//! `err_k = d₂(vts2[k], T12[vts1[k]]) / sqrt(area₂)`, for every template point `k`,
//!
//! averaged over all `k` (repeats included). Papers report the mean ×100. `sqrt(area₂)`
//! is 1 on unit-area shapes (the shipped DUO-FM data); on shapes in another frame pass
//! `sqrt` of the target's total area.
//!
//! **Mirror fraction.** With `vts2_sym` (from `.sym.vts`: the template points sent to their
//! left/right mirror positions) and `p_k = T12[vts1[k]]`, template point `k` is
//! **mirrored** when `d₂(vts2_sym[k], p_k) < d₂(vts2[k], p_k)` (strictly): the map lands
//! closer to the mirror image of the right answer than to the right answer. Equal
//! distances are **ties**, counted apart; they include every point on the symmetry plane
//! (`vts2_sym[k] = vts2[k]`), and pairs where both distances are infinite or NaN. The
//! fraction is `mirrored / total` ([`MirrorReport::fraction`]); a perfect map scores 0, a
//! perfect left/right flip scores `1 − ties/total`. [`MirrorReport::fraction_decided`]
//! divides by `total − ties` instead.
//!
//! Distances come from a [`DistanceOracle`]: a full matrix ([`DistanceMatrix`], e.g. from
//! [`geodesic_matrix`](super::geodesic_matrix)), Dijkstra on demand ([`DijkstraOracle`],
//! O(#V) memory) or any closure ([`FnOracle`]). Both functions ask for distances from the
//! ground-truth point (`from = vts2[k]` or `vts2_sym[k]`) to the mapped point.

use super::geodesic::{geodesic_distances, DijkstraWork, EdgeGraph};
use crate::error::{Error, Result};
use alloc::vec::Vec;
use core::cmp::Ordering;

/// Geodesic distances on the target shape.
pub trait DistanceOracle {
    /// Number of vertices of the shape.
    fn n_vertices(&self) -> usize;
    /// The distance from vertex `from` to vertex `to` (both `< n_vertices()`);
    /// `f64::INFINITY` when they are not connected.
    fn distance(&mut self, from: usize, to: usize) -> Result<f64>;
}

/// A borrowed full `#V × #V` distance matrix, row-major `f32` (row `i` holds the distances
/// from vertex `i`), as [`geodesic_matrix`](super::geodesic_matrix) writes it for
/// `sources = 0..#V`.
#[derive(Copy, Clone, Debug)]
pub struct DistanceMatrix<'a> {
    values: &'a [f32],
    n: usize,
}

impl<'a> DistanceMatrix<'a> {
    /// Wraps `values` (`n × n`, row-major).
    ///
    /// Errors: [`Error::ShapeMismatch`] when `values.len() != n²`.
    pub fn new(values: &'a [f32], n: usize) -> Result<Self> {
        let expected = n.checked_mul(n).ok_or(Error::OutOfMemory)?;
        if values.len() != expected {
            return Err(Error::ShapeMismatch {
                what: "distance matrix (n × n)",
                expected,
                got: values.len(),
            });
        }
        Ok(DistanceMatrix { values, n })
    }
}

impl DistanceOracle for DistanceMatrix<'_> {
    fn n_vertices(&self) -> usize {
        self.n
    }
    /// Errors: [`Error::InvalidParameter`] when an index is out of range.
    fn distance(&mut self, from: usize, to: usize) -> Result<f64> {
        if from >= self.n || to >= self.n {
            return Err(Error::InvalidParameter {
                what: "distance oracle: vertex index out of range",
            });
        }
        Ok(self.values[from * self.n + to] as f64)
    }
}

/// Distances by Dijkstra on an [`EdgeGraph`], one source row at a time: the row of the
/// last `from` is cached, so consecutive calls with the same `from` cost O(1). Memory is
/// O(#V + #E) instead of the matrix's #V².
#[derive(Clone, Debug)]
pub struct DijkstraOracle<'g> {
    graph: &'g EdgeGraph,
    row: Vec<f64>,
    source: Option<usize>,
    work: DijkstraWork,
}

impl<'g> DijkstraOracle<'g> {
    /// An oracle over `graph`, with its row and heap allocated up front.
    ///
    /// Errors: [`Error::OutOfMemory`].
    pub fn new(graph: &'g EdgeGraph) -> Result<Self> {
        let mut row = Vec::new();
        row.try_reserve_exact(graph.n_vertices())?;
        row.resize(graph.n_vertices(), f64::INFINITY);
        Ok(DijkstraOracle {
            graph,
            row,
            source: None,
            work: DijkstraWork::for_graph(graph)?,
        })
    }
}

impl DistanceOracle for DijkstraOracle<'_> {
    fn n_vertices(&self) -> usize {
        self.graph.n_vertices()
    }
    /// Errors: [`Error::InvalidParameter`] when an index is out of range.
    fn distance(&mut self, from: usize, to: usize) -> Result<f64> {
        let n = self.graph.n_vertices();
        if from >= n || to >= n {
            return Err(Error::InvalidParameter {
                what: "distance oracle: vertex index out of range",
            });
        }
        if self.source != Some(from) {
            self.source = None;
            geodesic_distances(&mut self.row, self.graph, from, &mut self.work)?;
            self.source = Some(from);
        }
        Ok(self.row[to])
    }
}

/// Any function `(from, to) ↦ distance` on a shape with `n` vertices.
#[derive(Clone, Debug)]
pub struct FnOracle<F> {
    n: usize,
    f: F,
}

impl<F: FnMut(usize, usize) -> f64> FnOracle<F> {
    /// Wraps `f`, which is only called with indices below `n`.
    pub fn new(n: usize, f: F) -> Self {
        FnOracle { n, f }
    }
}

impl<F: FnMut(usize, usize) -> f64> DistanceOracle for FnOracle<F> {
    fn n_vertices(&self) -> usize {
        self.n
    }
    /// Errors: [`Error::InvalidParameter`] when an index is out of range.
    fn distance(&mut self, from: usize, to: usize) -> Result<f64> {
        if from >= self.n || to >= self.n {
            return Err(Error::InvalidParameter {
                what: "distance oracle: vertex index out of range",
            });
        }
        Ok((self.f)(from, to))
    }
}

/// Checks `T12` and the template lists against each other and the target size `n2`.
fn check_inputs(t12: &[usize], vts1: &[usize], lists2: &[&[usize]], n2: usize) -> Result<()> {
    for l in lists2 {
        if l.len() != vts1.len() {
            return Err(Error::ShapeMismatch {
                what: "template correspondence lists (vts1 and vts2 lengths)",
                expected: vts1.len(),
                got: l.len(),
            });
        }
    }
    if vts1.is_empty() {
        return Err(Error::InvalidParameter {
            what: "geodesic error: no template point",
        });
    }
    if vts1.iter().any(|&v| v >= t12.len()) {
        return Err(Error::InvalidParameter {
            what: "geodesic error: a vts1 index is not a vertex of shape 1 (≥ map length)",
        });
    }
    if t12.iter().any(|&v| v >= n2) {
        return Err(Error::InvalidParameter {
            what: "geodesic error: the map sends a vertex outside shape 2",
        });
    }
    if lists2.iter().any(|l| l.iter().any(|&v| v >= n2)) {
        return Err(Error::InvalidParameter {
            what: "geodesic error: a vts2 index is not a vertex of shape 2",
        });
    }
    Ok(())
}

/// Writes `out[k] = d₂(vts2[k], T12[vts1[k]]) / sqrt_area2` for every template point `k`
/// and returns their mean (the benchmark number before the ×100).
///
/// `t12` has one entry per vertex of shape 1, each `< dist.n_vertices()`; `vts1`, `vts2`
/// and `out` have one entry per template point. Unreachable pairs give `∞`, and so does
/// the mean then.
///
/// Errors: [`Error::ShapeMismatch`] when the lengths disagree, [`Error::InvalidParameter`]
/// when there is no template point, an index is out of range or `sqrt_area2` is not a
/// positive finite number, and whatever `dist` returns.
pub fn geodesic_errors<D: DistanceOracle + ?Sized>(
    out: &mut [f64],
    t12: &[usize],
    vts1: &[usize],
    vts2: &[usize],
    dist: &mut D,
    sqrt_area2: f64,
) -> Result<f64> {
    if out.len() != vts1.len() {
        return Err(Error::ShapeMismatch {
            what: "geodesic error output (one per template point)",
            expected: vts1.len(),
            got: out.len(),
        });
    }
    if !(sqrt_area2 > 0.0 && sqrt_area2.is_finite()) {
        return Err(Error::InvalidParameter {
            what: "geodesic error: sqrt(area) must be positive and finite",
        });
    }
    check_inputs(t12, vts1, &[vts2], dist.n_vertices())?;
    let mut sum = 0.0;
    for ((e, &a), &b) in out.iter_mut().zip(vts1).zip(vts2) {
        *e = dist.distance(b, t12[a])? / sqrt_area2;
        sum += *e;
    }
    Ok(sum / out.len() as f64)
}

/// How often a map lands on the mirror side; see the [module docs](self) for the rule.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub struct MirrorReport {
    /// Template points with `d₂(vts2_sym[k], p_k) < d₂(vts2[k], p_k)`.
    pub mirrored: usize,
    /// Template points with equal distances (or NaN): on the symmetry plane, or undecided.
    pub ties: usize,
    /// All template points.
    pub total: usize,
}

impl MirrorReport {
    /// `mirrored / total`: 0 for a correct map, `1 − ties/total` for a perfect flip.
    pub fn fraction(&self) -> f64 {
        self.mirrored as f64 / self.total.max(1) as f64
    }
    /// `mirrored / (total − ties)`, the fraction among the points that decide (0 when
    /// every point ties).
    pub fn fraction_decided(&self) -> f64 {
        let decided = self.total - self.ties;
        if decided == 0 {
            0.0
        } else {
            self.mirrored as f64 / decided as f64
        }
    }
}

/// Counts the template points that `t12` sends closer to their mirror image `vts2_sym[k]`
/// than to their true image `vts2[k]` (see the [module docs](self) for the exact rule).
///
/// Errors: as [`geodesic_errors`] (`vts2_sym` must be as long as `vts1` and in range).
pub fn mirror_fraction<D: DistanceOracle + ?Sized>(
    t12: &[usize],
    vts1: &[usize],
    vts2: &[usize],
    vts2_sym: &[usize],
    dist: &mut D,
) -> Result<MirrorReport> {
    check_inputs(t12, vts1, &[vts2, vts2_sym], dist.n_vertices())?;
    let mut report = MirrorReport {
        mirrored: 0,
        ties: 0,
        total: vts1.len(),
    };
    for k in 0..vts1.len() {
        let p = t12[vts1[k]];
        let d_true = dist.distance(vts2[k], p)?;
        let d_sym = dist.distance(vts2_sym[k], p)?;
        match d_sym.partial_cmp(&d_true) {
            Some(Ordering::Less) => report.mirrored += 1,
            Some(Ordering::Greater) => {}
            // Equal, or NaN.
            _ => report.ties += 1,
        }
    }
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::super::geodesic::geodesic_matrix;
    use super::*;
    use crate::mesh::shapes::grid;
    use alloc::vec;

    /// A path of 7 vertices, distance |i − j|, mirror image i ↦ 6 − i.
    fn line() -> FnOracle<impl FnMut(usize, usize) -> f64> {
        FnOracle::new(7, |i: usize, j: usize| (i as f64 - j as f64).abs())
    }

    #[test]
    fn errors_on_a_line() {
        let vts1: Vec<usize> = (0..7).collect();
        let vts2 = vts1.clone();
        let mut out = vec![0.0; 7];
        let id: Vec<usize> = (0..7).collect();
        assert_eq!(
            geodesic_errors(&mut out, &id, &vts1, &vts2, &mut line(), 1.0).unwrap(),
            0.0
        );
        // Shift by +1 (clamped at the end), sqrt(area) = 2.
        let shift: Vec<usize> = (0..7).map(|i| (i + 1).min(6)).collect();
        let mean = geodesic_errors(&mut out, &shift, &vts1, &vts2, &mut line(), 2.0).unwrap();
        assert_eq!(out, [0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.0]);
        assert!((mean - 3.0 / 7.0).abs() < 1e-15);
        // Template points with repeats and a sparse vts1: shape 1 has 10 vertices.
        let t12 = [6, 0, 0, 3, 0, 0, 0, 0, 5, 0];
        let vts1 = [0, 3, 8, 8];
        let vts2 = [6, 3, 5, 4];
        let mut out = vec![0.0; 4];
        let mean = geodesic_errors(&mut out, &t12, &vts1, &vts2, &mut line(), 1.0).unwrap();
        assert_eq!(out, [0.0, 0.0, 0.0, 1.0]);
        assert_eq!(mean, 0.25);
    }

    #[test]
    fn mirror_on_a_line() {
        let vts1: Vec<usize> = (0..7).collect();
        let vts2 = vts1.clone();
        let sym: Vec<usize> = (0..7).map(|i| 6 - i).collect();
        let id = vts1.clone();
        let r = mirror_fraction(&id, &vts1, &vts2, &sym, &mut line()).unwrap();
        assert_eq!(
            r,
            MirrorReport {
                mirrored: 0,
                ties: 1,
                total: 7
            }
        );
        assert_eq!(r.fraction(), 0.0);
        let r = mirror_fraction(&sym, &vts1, &vts2, &sym, &mut line()).unwrap();
        assert_eq!((r.mirrored, r.ties), (6, 1));
        assert!((r.fraction() - 6.0 / 7.0).abs() < 1e-15);
        assert_eq!(r.fraction_decided(), 1.0);
        // Half-way maps: 1 → 4 is nearer 6 − 1 = 5 (distance 1) than 1 (distance 3).
        let t12 = [0, 4, 2, 3, 4, 5, 6];
        let r = mirror_fraction(&t12, &vts1, &vts2, &sym, &mut line()).unwrap();
        assert_eq!((r.mirrored, r.ties), (1, 1));
    }

    #[test]
    fn oracles_agree_on_a_grid() {
        let mesh = grid(4, 3);
        let g = EdgeGraph::from_mesh(&mesh).unwrap();
        let n = g.n_vertices();
        let mut full = vec![0.0f32; n * n];
        geodesic_matrix(&mut full, &g, &(0..n).collect::<Vec<_>>()).unwrap();
        let mut m = DistanceMatrix::new(&full, n).unwrap();
        let mut dj = DijkstraOracle::new(&g).unwrap();
        // A map that reverses the vertex order, template = every vertex twice.
        let t12: Vec<usize> = (0..n).rev().collect();
        let vts1: Vec<usize> = (0..n).chain(0..n).collect();
        let vts2 = vts1.clone();
        let mut e1 = vec![0.0; 2 * n];
        let mut e2 = vec![0.0; 2 * n];
        let m1 = geodesic_errors(&mut e1, &t12, &vts1, &vts2, &mut m, 1.0).unwrap();
        let m2 = geodesic_errors(&mut e2, &t12, &vts1, &vts2, &mut dj, 1.0).unwrap();
        for k in 0..2 * n {
            assert!((e1[k] - e2[k]).abs() < 1e-6);
        }
        assert!((m1 - m2).abs() < 1e-6 && m1 > 0.5);
        // Grid (4, 3) is symmetric under x ↦ 1 − x: vertex (i, j) ↦ (4 − i, j).
        let sym: Vec<usize> = (0..2 * n)
            .map(|k| {
                let v = k % n;
                (v / 5) * 5 + (4 - v % 5)
            })
            .collect();
        let r1 = mirror_fraction(&t12, &vts1, &vts2, &sym, &mut m).unwrap();
        let r2 = mirror_fraction(&t12, &vts1, &vts2, &sym, &mut dj).unwrap();
        assert_eq!(r1.total, 2 * n);
        // The diagonal split is not mirror symmetric, so near-ties may differ by rounding
        // between the f32 matrix and the f64 rows; the middle column always ties.
        assert!(r1.ties >= 2 * 4 && r2.ties >= 2 * 4);
        assert!(r1.mirrored.abs_diff(r2.mirrored) <= 2);
    }

    #[test]
    fn bad_input_is_an_error() {
        let mut out = vec![0.0; 2];
        let id: Vec<usize> = (0..7).collect();
        let e = |r: Result<f64>| r.unwrap_err();
        assert!(matches!(
            e(geodesic_errors(
                &mut out,
                &id,
                &[0, 1],
                &[0],
                &mut line(),
                1.0
            )),
            Error::ShapeMismatch { .. }
        ));
        assert!(matches!(
            e(geodesic_errors(&mut out, &id, &[0], &[0], &mut line(), 1.0)),
            Error::ShapeMismatch { .. }
        ));
        assert!(matches!(
            e(geodesic_errors(&mut [], &id, &[], &[], &mut line(), 1.0)),
            Error::InvalidParameter { .. }
        ));
        for sa in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(matches!(
                e(geodesic_errors(
                    &mut out,
                    &id,
                    &[0, 1],
                    &[0, 1],
                    &mut line(),
                    sa
                )),
                Error::InvalidParameter { .. }
            ));
        }
        assert!(matches!(
            e(geodesic_errors(
                &mut out,
                &id,
                &[0, 7],
                &[0, 1],
                &mut line(),
                1.0
            )),
            Error::InvalidParameter { .. }
        ));
        assert!(matches!(
            e(geodesic_errors(
                &mut out,
                &id,
                &[0, 1],
                &[0, 7],
                &mut line(),
                1.0
            )),
            Error::InvalidParameter { .. }
        ));
        let bad_map = [0, 9];
        assert!(matches!(
            e(geodesic_errors(
                &mut out,
                &bad_map,
                &[0, 1],
                &[0, 1],
                &mut line(),
                1.0
            )),
            Error::InvalidParameter { .. }
        ));
        assert!(matches!(
            mirror_fraction(&id, &[0, 1], &[0, 1], &[0], &mut line()),
            Err(Error::ShapeMismatch { .. })
        ));
        assert!(matches!(
            mirror_fraction(&id, &[0, 1], &[0, 1], &[0, 8], &mut line()),
            Err(Error::InvalidParameter { .. })
        ));
        assert!(matches!(
            DistanceMatrix::new(&[0.0; 5], 2),
            Err(Error::ShapeMismatch { .. })
        ));
        let mut m = DistanceMatrix::new(&[0.0; 4], 2).unwrap();
        assert!(m.distance(0, 2).is_err());
        assert!(line().distance(7, 0).is_err());
    }
}
