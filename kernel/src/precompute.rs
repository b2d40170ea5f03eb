//! A shape's whole precomputation in one call: DiffusionNet's operators (lumped mass,
//! gradients), the `k` smallest Laplacian eigenpairs, and — when `kq > 0` — the `kq`
//! connection-Laplacian eigenpairs with the complex gradient, gathered in a
//! [`ShapeData`] (the same content as the `.npz` of `duofm spectrum`).

use alloc::vec::Vec;

use crate::eigen::{generalized_smallest_with, SpectrumParams};
use crate::error::Result;
use crate::geometry::ShapeOperators;
use crate::io::shape_npz::ShapeData;
use crate::mesh::TriMesh;
use crate::sparse::LdltSymbolic;

/// Operators and spectra of a (cleaned, normalised) mesh.
pub fn precompute(mesh: &TriMesh, k: usize, kq: usize) -> Result<ShapeData> {
    let ops = ShapeOperators::compute(mesh)?;
    let n = mesh.n_vertices();
    // The two Laplacians share their pattern (the edge graph and the diagonal), hence one
    // LDLᴴ analysis (ordering, elimination tree, column counts).
    let analysis = LdltSymbolic::new(&ops.laplacian)?;
    let e = generalized_smallest_with(
        &ops.laplacian,
        &ops.mass,
        &SpectrumParams::diffusionnet(k.min(n)),
        Some(&analysis),
    )?;
    let (cevals, cevecs, grad_c) = if kq > 0 {
        let c = generalized_smallest_with(
            &ops.connection_laplacian,
            &ops.mass_voronoi,
            &SpectrumParams::connection(kq.min(n)),
            Some(&analysis),
        )?;
        (c.values, c.vectors, Some(ops.grad_complex.clone()))
    } else {
        (Vec::new(), Vec::new(), None)
    };
    Ok(ShapeData {
        vertices: mesh.vertices().to_vec(),
        faces: mesh
            .faces()
            .iter()
            .map(|f| [f[0] as usize, f[1] as usize, f[2] as usize])
            .collect(),
        vertex_map: Vec::new(),
        evals: e.values,
        evecs: e.vectors,
        mass: ops.mass,
        grad_x: ops.grad_x,
        grad_y: ops.grad_y,
        cevals,
        cevecs,
        grad_c,
        mass_voronoi: ops.mass_voronoi,
    })
}
