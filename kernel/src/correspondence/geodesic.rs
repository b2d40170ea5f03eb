//! Exact shortest-path distances on a mesh's edge graph (Dijkstra).
//!
//! The graph has one node per vertex and one undirected edge per mesh edge (each pair of
//! distinct vertices sharing a triangle), weighted by its Euclidean length
//! `‖p_i − p_j‖`. The distance `d(s, v)` is the length of the shortest edge path from `s`
//! to `v`, computed exactly (up to the rounding of the path sums) by Dijkstra's algorithm
//! with a binary heap, O(E log V) per source. Vertices not connected to the source (other
//! components, or vertices no face uses) get `f64::INFINITY`; `d(s, s) = 0`.
//!
//! This is the evaluation metric ULRSSM uses for DUO-FM-style benchmarks (digest §5:
//! exact Dijkstra on the edge graph with Euclidean edge lengths). It overestimates the
//! true surface geodesic (paths are confined to edges), by a few percent on regular
//! meshes.
//!
//! Memory is declared up front: [`DijkstraWork`] holds the heap, reserved once for the
//! worst case (one entry per directed edge plus one), so a run allocates nothing.

use crate::error::{Error, Result};
use crate::mesh::TriMesh;
use alloc::collections::BinaryHeap;
use alloc::vec::Vec;
use core::cmp::Ordering;

/// The edge graph of a triangle mesh in compressed-row form, with Euclidean edge lengths.
#[derive(Clone, Debug, PartialEq)]
pub struct EdgeGraph {
    /// `offsets[v]..offsets[v + 1]` indexes the neighbours of `v`; length `#V + 1`.
    offsets: Vec<usize>,
    /// Neighbours of each vertex, ascending, no repeats and no self-loops.
    neighbors: Vec<usize>,
    /// `lengths[e]` is the Euclidean length of the edge to `neighbors[e]`.
    lengths: Vec<f64>,
}

impl EdgeGraph {
    /// The edge graph of a validated mesh.
    ///
    /// Errors: [`Error::OutOfMemory`].
    pub fn from_mesh(mesh: &TriMesh) -> Result<Self> {
        let faces = mesh
            .faces()
            .iter()
            .map(|f| [f[0] as usize, f[1] as usize, f[2] as usize]);
        build(mesh.vertices(), faces, mesh.n_faces())
    }

    /// The edge graph of `vertices` (`#V × 3`) and `faces` (`#F × 3`, 0-based).
    ///
    /// Faces with a repeated corner contribute only their distinct edges.
    ///
    /// Errors: [`Error::NonFinite`] naming the first vertex with a NaN or infinite
    /// coordinate, [`Error::IndexOutOfRange`] naming the first face with an index
    /// `≥ #V`, and [`Error::OutOfMemory`].
    pub fn new(vertices: &[[f64; 3]], faces: &[[usize; 3]]) -> Result<Self> {
        if let Some(v) = vertices
            .iter()
            .position(|p| !(p[0].is_finite() && p[1].is_finite() && p[2].is_finite()))
        {
            return Err(Error::NonFinite { vertex: v });
        }
        let n = vertices.len();
        for (fi, f) in faces.iter().enumerate() {
            if let Some(&i) = f.iter().find(|&&i| i >= n) {
                return Err(Error::IndexOutOfRange {
                    face: fi,
                    index: i64::try_from(i).unwrap_or(i64::MAX),
                    n_vertices: n,
                });
            }
        }
        build(vertices, faces.iter().copied(), faces.len())
    }

    /// Number of vertices `#V`.
    pub fn n_vertices(&self) -> usize {
        self.offsets.len() - 1
    }

    /// Number of undirected edges.
    pub fn n_edges(&self) -> usize {
        self.neighbors.len() / 2
    }

    /// The neighbours of vertex `v` (ascending) and the lengths of the edges to them;
    /// empty slices when `v` is out of range.
    pub fn neighbors(&self, v: usize) -> (&[usize], &[f64]) {
        if v >= self.n_vertices() {
            return (&[], &[]);
        }
        let r = self.offsets[v]..self.offsets[v + 1];
        (&self.neighbors[r.clone()], &self.lengths[r])
    }
}

fn build(
    vertices: &[[f64; 3]],
    faces: impl Iterator<Item = [usize; 3]>,
    n_faces: usize,
) -> Result<EdgeGraph> {
    let n = vertices.len();
    let mut directed: Vec<(usize, usize)> = Vec::new();
    directed.try_reserve_exact(6 * n_faces)?;
    for f in faces {
        for (a, b) in [(f[0], f[1]), (f[1], f[2]), (f[2], f[0])] {
            if a != b {
                directed.push((a, b));
                directed.push((b, a));
            }
        }
    }
    directed.sort_unstable();
    directed.dedup();
    let mut offsets = Vec::new();
    offsets.try_reserve_exact(n + 1)?;
    offsets.resize(n + 1, 0);
    for &(a, _) in &directed {
        offsets[a + 1] += 1;
    }
    for v in 0..n {
        offsets[v + 1] += offsets[v];
    }
    let mut neighbors = Vec::new();
    neighbors.try_reserve_exact(directed.len())?;
    let mut lengths = Vec::new();
    lengths.try_reserve_exact(directed.len())?;
    for &(a, b) in &directed {
        let (p, q) = (vertices[a], vertices[b]);
        let d = [p[0] - q[0], p[1] - q[1], p[2] - q[2]];
        neighbors.push(b);
        lengths.push(libm::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]));
    }
    Ok(EdgeGraph {
        offsets,
        neighbors,
        lengths,
    })
}

/// A heap entry: tentative distance and vertex, ordered so that the max-heap pops the
/// smallest distance (then the smallest vertex).
#[derive(Copy, Clone, Debug)]
struct Entry {
    dist: f64,
    vertex: usize,
}

impl PartialEq for Entry {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl Eq for Entry {}
impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Entry {
    fn cmp(&self, other: &Self) -> Ordering {
        other
            .dist
            .total_cmp(&self.dist)
            .then(other.vertex.cmp(&self.vertex))
    }
}

/// Reusable scratch of [`geodesic_distances`]: the binary heap.
#[derive(Clone, Debug, Default)]
pub struct DijkstraWork {
    heap: BinaryHeap<Entry>,
}

impl DijkstraWork {
    /// An empty workspace; the first run reserves what its graph needs.
    pub fn new() -> Self {
        Self::default()
    }

    /// A workspace already sized for `graph` (one heap slot per directed edge, plus one).
    ///
    /// Errors: [`Error::OutOfMemory`].
    pub fn for_graph(graph: &EdgeGraph) -> Result<Self> {
        let mut w = Self::new();
        w.reserve(graph)?;
        Ok(w)
    }

    fn reserve(&mut self, graph: &EdgeGraph) -> Result<()> {
        self.heap.clear();
        let need = graph.neighbors.len() + 1;
        self.heap.try_reserve(need)?;
        Ok(())
    }
}

/// Writes `out[v] = d(source, v)` for every vertex `v` of `graph` (`out.len() == #V`):
/// the exact shortest edge-path length, `f64::INFINITY` where `v` is not connected to
/// `source`.
///
/// Errors: [`Error::ShapeMismatch`] when `out.len() != #V`, [`Error::InvalidParameter`]
/// when `source ≥ #V`, and [`Error::OutOfMemory`] (only when `work` is not yet sized for
/// `graph`).
pub fn geodesic_distances(
    out: &mut [f64],
    graph: &EdgeGraph,
    source: usize,
    work: &mut DijkstraWork,
) -> Result<()> {
    let n = graph.n_vertices();
    if out.len() != n {
        return Err(Error::ShapeMismatch {
            what: "geodesic distances output (one per vertex)",
            expected: n,
            got: out.len(),
        });
    }
    if source >= n {
        return Err(Error::InvalidParameter {
            what: "geodesic source vertex is out of range",
        });
    }
    work.reserve(graph)?;
    out.fill(f64::INFINITY);
    out[source] = 0.0;
    let heap = &mut work.heap;
    heap.push(Entry {
        dist: 0.0,
        vertex: source,
    });
    while let Some(Entry { dist, vertex: u }) = heap.pop() {
        if dist > out[u] {
            continue; // stale entry
        }
        let r = graph.offsets[u]..graph.offsets[u + 1];
        for (&v, &len) in graph.neighbors[r.clone()].iter().zip(&graph.lengths[r]) {
            let nd = dist + len;
            if nd < out[v] {
                out[v] = nd;
                // Each directed edge pushes at most once (its tail is settled once), so
                // the reserved capacity is never exceeded.
                heap.push(Entry {
                    dist: nd,
                    vertex: v,
                });
            }
        }
    }
    Ok(())
}

/// Fills `out` (`sources.len() × #V`, row-major, `f32`) with `out[r·#V + v] =
/// d(sources[r], v)`; with `sources = 0..#V` this is the full, symmetric `#V × #V`
/// geodesic matrix (symmetric up to the rounding of path sums in opposite orders).
/// Unreachable entries are `f32::INFINITY`.
///
/// Errors: [`Error::ShapeMismatch`] when `out.len() != sources.len() · #V`,
/// [`Error::InvalidParameter`] when a source is `≥ #V`, and [`Error::OutOfMemory`].
pub fn geodesic_matrix(out: &mut [f32], graph: &EdgeGraph, sources: &[usize]) -> Result<()> {
    let n = graph.n_vertices();
    let expected = sources.len().checked_mul(n).ok_or(Error::OutOfMemory)?;
    if out.len() != expected {
        return Err(Error::ShapeMismatch {
            what: "geodesic matrix output (sources × vertices)",
            expected,
            got: out.len(),
        });
    }
    if sources.iter().any(|&s| s >= n) {
        return Err(Error::InvalidParameter {
            what: "geodesic source vertex is out of range",
        });
    }
    if n == 0 {
        return Ok(());
    }
    let mut row = Vec::new();
    row.try_reserve_exact(n)?;
    row.resize(n, 0.0);
    let mut work = DijkstraWork::for_graph(graph)?;
    for (&s, dst) in sources.iter().zip(out.chunks_exact_mut(n)) {
        geodesic_distances(&mut row, graph, s, &mut work)?;
        for (d, &x) in dst.iter_mut().zip(&row) {
            *d = x as f32;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::shapes::{grid, icosphere};
    use alloc::vec;

    const S2: f64 = core::f64::consts::SQRT_2;

    #[test]
    fn unit_square_by_hand() {
        // grid(1, 1): vertices 0 (0,0), 1 (1,0), 2 (0,1), 3 (1,1); diagonal 0–3.
        let g = EdgeGraph::from_mesh(&grid(1, 1)).unwrap();
        assert_eq!(g.n_edges(), 5);
        let mut d = vec![0.0; 4];
        let mut w = DijkstraWork::new();
        geodesic_distances(&mut d, &g, 0, &mut w).unwrap();
        assert_eq!(d, [0.0, 1.0, 1.0, S2]);
        geodesic_distances(&mut d, &g, 1, &mut w).unwrap();
        assert_eq!(d, [1.0, 0.0, 2.0, 1.0]);
        geodesic_distances(&mut d, &g, 2, &mut w).unwrap();
        assert_eq!(d, [1.0, 2.0, 0.0, 1.0]);
    }

    #[test]
    fn grid_by_hand() {
        // grid(2, 2): spacing ½. Cells (i+j) even have the diagonal from their lower-left
        // corner, odd ones from their lower-right corner:
        //   6 7 8
        //   3 4 5      diagonals 0–4, 2–4 (cells (0,0), (1,0)), 4–6, 4–8 (cells (0,1), (1,1))
        //   0 1 2
        let g = EdgeGraph::from_mesh(&grid(2, 2)).unwrap();
        let mut d = vec![0.0; 9];
        geodesic_distances(&mut d, &g, 0, &mut DijkstraWork::new()).unwrap();
        let h = 0.5;
        let want = [
            0.0,
            h,
            2.0 * h,
            h,
            h * S2,
            h * S2 + h,
            2.0 * h,
            h * S2 + h,
            2.0 * h * S2,
        ];
        for v in 0..9 {
            assert!((d[v] - want[v]).abs() < 1e-15, "vertex {v}: {}", d[v]);
        }
    }

    /// Floyd–Warshall on the same graph: an independent reference.
    fn floyd(g: &EdgeGraph) -> Vec<f64> {
        let n = g.n_vertices();
        let mut m = vec![f64::INFINITY; n * n];
        for i in 0..n {
            m[i * n + i] = 0.0;
            let (nb, len) = g.neighbors(i);
            for (&j, &l) in nb.iter().zip(len) {
                m[i * n + j] = l;
            }
        }
        for k in 0..n {
            for i in 0..n {
                for j in 0..n {
                    let via = m[i * n + k] + m[k * n + j];
                    if via < m[i * n + j] {
                        m[i * n + j] = via;
                    }
                }
            }
        }
        m
    }

    #[test]
    fn matches_floyd_warshall_and_is_symmetric() {
        let mesh = icosphere(1);
        let g = EdgeGraph::from_mesh(&mesh).unwrap();
        let n = g.n_vertices();
        let reference = floyd(&g);
        let mut full = vec![0.0f32; n * n];
        let sources: Vec<usize> = (0..n).collect();
        geodesic_matrix(&mut full, &g, &sources).unwrap();
        let mut row = vec![0.0; n];
        let mut w = DijkstraWork::for_graph(&g).unwrap();
        for s in 0..n {
            geodesic_distances(&mut row, &g, s, &mut w).unwrap();
            for v in 0..n {
                assert!((row[v] - reference[s * n + v]).abs() < 1e-12);
                assert_eq!(full[s * n + v], row[v] as f32);
                let asym = (full[s * n + v] - full[v * n + s]).abs();
                assert!(asym <= 1e-6 * full[s * n + v].max(1.0), "{s} {v}");
            }
        }
        // A subset of sources gives the same rows.
        let mut part = vec![0.0f32; 2 * n];
        geodesic_matrix(&mut part, &g, &[5, 0]).unwrap();
        assert_eq!(&part[..n], &full[5 * n..6 * n]);
        assert_eq!(&part[n..], &full[..n]);
    }

    #[test]
    fn disconnected_vertices_are_infinite() {
        // Two separate triangles and an unreferenced vertex 6.
        let v = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [5.0, 0.0, 0.0],
            [6.0, 0.0, 0.0],
            [5.0, 1.0, 0.0],
            [9.0, 9.0, 9.0],
        ];
        let f = [[0, 1, 2], [3, 4, 5], [3, 3, 4]];
        let g = EdgeGraph::new(&v, &f).unwrap();
        assert_eq!(g.n_edges(), 6);
        let mut d = vec![0.0; 7];
        geodesic_distances(&mut d, &g, 1, &mut DijkstraWork::new()).unwrap();
        assert_eq!(&d[..3], &[1.0, 0.0, S2]);
        assert!(d[3..].iter().all(|x| *x == f64::INFINITY));
        geodesic_distances(&mut d, &g, 6, &mut DijkstraWork::new()).unwrap();
        assert_eq!(d[6], 0.0);
        assert!(d[..6].iter().all(|x| *x == f64::INFINITY));
        let mut m = vec![0.0f32; 7];
        geodesic_matrix(&mut m, &g, &[0]).unwrap();
        assert_eq!(m[4], f32::INFINITY);
    }

    #[test]
    fn constructors_agree_and_bad_input_is_an_error() {
        let mesh = grid(3, 2);
        let faces: Vec<[usize; 3]> = mesh
            .faces()
            .iter()
            .map(|f| [f[0] as usize, f[1] as usize, f[2] as usize])
            .collect();
        assert_eq!(
            EdgeGraph::new(mesh.vertices(), &faces).unwrap(),
            EdgeGraph::from_mesh(&mesh).unwrap()
        );
        let v = [[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        assert_eq!(
            EdgeGraph::new(&v, &[[0, 1, 3]]).unwrap_err(),
            Error::IndexOutOfRange {
                face: 0,
                index: 3,
                n_vertices: 3
            }
        );
        let bad = [[0.0; 3], [f64::NAN, 0.0, 0.0], [0.0, 1.0, 0.0]];
        assert_eq!(
            EdgeGraph::new(&bad, &[[0, 1, 2]]).unwrap_err(),
            Error::NonFinite { vertex: 1 }
        );
        let g = EdgeGraph::new(&v, &[[0, 1, 2]]).unwrap();
        let mut w = DijkstraWork::new();
        assert!(matches!(
            geodesic_distances(&mut [0.0; 2], &g, 0, &mut w),
            Err(Error::ShapeMismatch { .. })
        ));
        assert!(matches!(
            geodesic_distances(&mut [0.0; 3], &g, 3, &mut w),
            Err(Error::InvalidParameter { .. })
        ));
        assert!(matches!(
            geodesic_matrix(&mut [0.0; 5], &g, &[0, 1]),
            Err(Error::ShapeMismatch { .. })
        ));
        assert!(matches!(
            geodesic_matrix(&mut [0.0; 3], &g, &[7]),
            Err(Error::InvalidParameter { .. })
        ));
        assert_eq!(g.neighbors(99), (&[][..], &[][..]));
        // An empty graph has no valid source but an empty matrix is fine.
        let empty = EdgeGraph::new(&[], &[]).unwrap();
        assert_eq!(empty.n_vertices(), 0);
        geodesic_matrix(&mut [], &empty, &[]).unwrap();
    }
}
