//! Combinatorial report of a triangle mesh.
//!
//! Definitions (the ones `duofm info` prints):
//! - an *edge* is an unordered vertex pair that bounds at least one face;
//! - a *boundary edge* bounds exactly one face, a *non-manifold edge* more than two;
//! - a *boundary loop* is a connected component of the graph of boundary edges;
//! - *components* are the connected components of the faces (two faces are connected when
//!   they share a vertex); unreferenced vertices are not counted;
//! - the *Euler characteristic* is `V − E + F` over referenced vertices only.

use super::TriMesh;
use alloc::vec::Vec;

/// Counts that describe a mesh's topology.
#[derive(Clone, Debug, PartialEq)]
pub struct Topology {
    /// Vertices used by at least one face.
    pub referenced_vertices: usize,
    /// Vertices used by no face.
    pub unreferenced_vertices: usize,
    /// Unique undirected edges.
    pub edges: usize,
    /// Edges with exactly one incident face.
    pub boundary_edges: usize,
    /// Edges with more than two incident faces.
    pub nonmanifold_edges: usize,
    /// Connected components of the boundary-edge graph.
    pub boundary_loops: usize,
    /// Connected components of the faces.
    pub components: usize,
    /// `V − E + F` (referenced vertices).
    pub euler: i64,
    /// Total surface area.
    pub area: f64,
}

/// Union-find with path halving.
pub(crate) struct DisjointSets {
    parent: Vec<u32>,
}

impl DisjointSets {
    pub(crate) fn new(n: usize) -> Self {
        DisjointSets {
            parent: (0..n as u32).collect(),
        }
    }
    pub(crate) fn find(&mut self, mut x: u32) -> u32 {
        while self.parent[x as usize] != x {
            let g = self.parent[self.parent[x as usize] as usize];
            self.parent[x as usize] = g;
            x = g;
        }
        x
    }
    pub(crate) fn union(&mut self, a: u32, b: u32) {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra != rb {
            self.parent[ra.max(rb) as usize] = ra.min(rb);
        }
    }
}

/// Sorted unique undirected edges `(min, max)` with the number of incident faces.
pub(crate) fn edge_face_counts(mesh: &TriMesh) -> Vec<(u32, u32, u32)> {
    // A counting sort by the smaller endpoint, then an insertion sort of each (short)
    // bucket by the larger one: the same order as sorting the pairs, in linear time.
    let n = mesh.n_vertices();
    let mut start = alloc::vec![0usize; n + 1];
    let edges = || {
        mesh.faces().iter().flat_map(|f| {
            (0..3).filter_map(move |k| {
                let (a, b) = (f[k], f[(k + 1) % 3]);
                (a != b).then(|| (a.min(b), a.max(b)))
            })
        })
    };
    for (a, _) in edges() {
        start[a as usize + 1] += 1;
    }
    for i in 0..n {
        start[i + 1] += start[i];
    }
    let mut next = start.clone();
    let mut other = alloc::vec![0u32; start[n]];
    for (a, b) in edges() {
        other[next[a as usize]] = b;
        next[a as usize] += 1;
    }
    let mut out: Vec<(u32, u32, u32)> = Vec::with_capacity(start[n] / 2 + 1);
    for a in 0..n {
        let bucket = &mut other[start[a]..start[a + 1]];
        crate::small_sort::sort_small_by_key(bucket, |&b| b);
        for &b in bucket.iter() {
            match out.last_mut() {
                Some(last) if last.0 == a as u32 && last.1 == b => last.2 += 1,
                _ => out.push((a as u32, b, 1)),
            }
        }
    }
    out
}

/// Computes the [`Topology`] report.
pub fn topology(mesh: &TriMesh) -> Topology {
    let n = mesh.n_vertices();
    let mut used = alloc::vec![false; n];
    let mut ds = DisjointSets::new(n);
    for f in mesh.faces() {
        for &i in f {
            used[i as usize] = true;
        }
        ds.union(f[0], f[1]);
        ds.union(f[1], f[2]);
    }
    let referenced = used.iter().filter(|&&u| u).count();
    let mut components = 0;
    for i in 0..n {
        if used[i] && ds.find(i as u32) == i as u32 {
            components += 1;
        }
    }
    let edges = edge_face_counts(mesh);
    let boundary_edges = edges.iter().filter(|e| e.2 == 1).count();
    let nonmanifold_edges = edges.iter().filter(|e| e.2 > 2).count();
    let mut bds = DisjointSets::new(n);
    let mut on_boundary = alloc::vec![false; n];
    for &(a, b, c) in &edges {
        if c == 1 {
            bds.union(a, b);
            on_boundary[a as usize] = true;
            on_boundary[b as usize] = true;
        }
    }
    let boundary_loops = (0..n)
        .filter(|&i| on_boundary[i] && bds.find(i as u32) == i as u32)
        .count();
    Topology {
        referenced_vertices: referenced,
        unreferenced_vertices: n - referenced,
        edges: edges.len(),
        boundary_edges,
        nonmanifold_edges,
        boundary_loops,
        components,
        euler: referenced as i64 - edges.len() as i64 + mesh.n_faces() as i64,
        area: mesh.area(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tetrahedron_and_square() {
        let v = alloc::vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0]
        ];
        let f = alloc::vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]];
        let t = topology(&TriMesh::new(v.clone(), f).unwrap());
        assert_eq!(
            (t.edges, t.boundary_edges, t.components, t.euler),
            (6, 0, 1, 2)
        );
        let sq = topology(&TriMesh::new(v, alloc::vec![[0, 1, 2]]).unwrap());
        assert_eq!(sq.boundary_edges, 3);
        assert_eq!(sq.boundary_loops, 1);
        assert_eq!(sq.unreferenced_vertices, 1);
        assert_eq!(sq.euler, 1);
    }
}
