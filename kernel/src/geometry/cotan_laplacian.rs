//! Cotan Laplacian in weak form.
//!
//! `L_ij = −½ (cot α_ij + cot β_ij)` for every edge `ij` (α, β the angles opposite the edge
//! in its faces; one term on a boundary edge, more on a non-manifold edge) and
//! `L_ii = −Σ_j L_ij`. So `L·1 = 0` and `L` is symmetric, positive semi-definite on
//! Delaunay-like meshes; there is no mass inverse. Each cotangent is computed as
//! `dot / (‖cross‖ + denom_eps)`, exactly as potpourri3d's `cotan_laplacian`, which
//! DiffusionNet calls with `denom_eps = 1e-10`.
//!
//! Every edge is stored even when its weight is exactly zero: the pattern is the mesh's
//! edge graph plus the diagonal.

use super::half_cot;
use crate::mesh::TriMesh;
use crate::scalar::Scalar;
use crate::sparse::Csr;
use alloc::vec::Vec;

/// The denominator guard DiffusionNet passes to potpourri3d.
pub const COTAN_DENOM_EPS: f64 = 1e-10;

/// The `#V × #V` cotan Laplacian (see the module docs).
pub fn cotan_laplacian(mesh: &TriMesh, denom_eps: f64) -> Csr<f64> {
    let v = mesh.vertices();
    assemble_on_graph(mesh, -0.0, |i, j, k| {
        let w = half_cot(v[i], v[j], v[k], denom_eps);
        [w, w, -w, -w]
    })
}

/// A matrix on [`graph_pattern`]'s pattern from per-corner terms: for each face corner `i`
/// with the edge `ij` opposite `k`, `corner(i, j, k)` gives the terms of `(i, i)`, `(j, j)`,
/// `(i, j)` and `(j, i)`. Each entry starts from `zero` (−0 for real values, so that the
/// first term is kept exactly) and sums its terms face by face, corner by corner — the
/// order `Triplets::into_csr` sums them in, so the same bits as assembling the same
/// entries through `Triplets`.
pub(crate) fn assemble_on_graph<T: Scalar>(
    mesh: &TriMesh,
    zero: T,
    mut corner: impl FnMut(usize, usize, usize) -> [T; 4],
) -> Csr<T> {
    let n = mesh.n_vertices();
    let (indptr, indices) = graph_pattern(mesh);
    let mut data = alloc::vec![zero; indices.len()];
    let pos = |r: usize, c: usize| -> usize {
        let row = &indices[indptr[r]..indptr[r + 1]];
        indptr[r] + row.iter().position(|&x| x == c).unwrap_or(0)
    };
    for (i, j, k) in corners(mesh) {
        let [ii, jj, ij, ji] = corner(i, j, k);
        data[pos(i, i)] += ii;
        data[pos(j, j)] += jj;
        data[pos(i, j)] += ij;
        data[pos(j, i)] += ji;
    }
    Csr::from_parts_unchecked(n, n, indptr, indices, data)
}

/// Every face corner as `(i, j, k)`: the corner's vertex `i`, the next one `j` (the edge
/// `ij`) and the opposite one `k`, face by face, corner by corner.
pub(crate) fn corners(mesh: &TriMesh) -> impl Iterator<Item = (usize, usize, usize)> + '_ {
    mesh.faces().iter().flat_map(|f| {
        (0..3).map(move |c| {
            (
                f[c] as usize,
                f[(c + 1) % 3] as usize,
                f[(c + 2) % 3] as usize,
            )
        })
    })
}

/// The pattern of [`cotan_laplacian`] (and of every operator on the same graph): each
/// row's columns, ascending — the vertex itself and the vertices sharing a face edge with
/// it (`indptr`, `indices`), by a counting pass and a per-row sort.
pub fn graph_pattern(mesh: &TriMesh) -> (Vec<usize>, Vec<usize>) {
    let n = mesh.n_vertices();
    let faces = mesh.faces();
    let mut start = alloc::vec![0usize; n + 1];
    for f in faces {
        for c in 0..3 {
            let (i, j) = (f[c] as usize, f[(c + 1) % 3] as usize);
            start[i + 1] += 2;
            start[j + 1] += 2;
        }
    }
    for i in 0..n {
        start[i + 1] += start[i];
    }
    let mut next = start.clone();
    let mut cols = alloc::vec![0u32; start[n]];
    for f in faces {
        for c in 0..3 {
            let (i, j) = (f[c] as usize, f[(c + 1) % 3] as usize);
            for (r, x) in [(i, i), (j, j), (i, j), (j, i)] {
                cols[next[r]] = x as u32;
                next[r] += 1;
            }
        }
    }
    let mut indptr = Vec::with_capacity(n + 1);
    let mut indices: Vec<usize> = Vec::with_capacity(start[n] / 2);
    indptr.push(0);
    for r in 0..n {
        let row = &mut cols[start[r]..start[r + 1]];
        crate::small_sort::sort_small_by_key(row, |&c| c);
        let mut last = u32::MAX;
        for &c in row.iter() {
            if c != last {
                indices.push(c as usize);
                last = c;
            }
        }
        indptr.push(indices.len());
    }
    (indptr, indices)
}
