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
use crate::sparse::{Csr, Triplets};

/// The denominator guard DiffusionNet passes to potpourri3d.
pub const COTAN_DENOM_EPS: f64 = 1e-10;

/// The `#V × #V` cotan Laplacian (see the module docs).
pub fn cotan_laplacian(mesh: &TriMesh, denom_eps: f64) -> Csr<f64> {
    let n = mesh.n_vertices();
    let v = mesh.vertices();
    let mut t = Triplets::with_capacity(n, n, 12 * mesh.n_faces());
    for f in mesh.faces() {
        for c in 0..3 {
            let (i, j, k) = (
                f[c] as usize,
                f[(c + 1) % 3] as usize,
                f[(c + 2) % 3] as usize,
            );
            let w = half_cot(v[i], v[j], v[k], denom_eps);
            t.push(i, i, w);
            t.push(j, j, w);
            t.push(i, j, -w);
            t.push(j, i, -w);
        }
    }
    t.into_csr()
}
