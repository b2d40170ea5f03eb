//! Lumped barycentric mass.
//!
//! `a_i = ⅓ Σ_{f ∋ i} A_f` (potpourri3d `vertex_areas`), and DiffusionNet's mass
//! `m_i = a_i + 1e-8 · mean(a)`, which keeps `M` invertible at isolated or degenerate
//! vertices.

use crate::mesh::TriMesh;
use alloc::vec::Vec;

/// The regulariser DiffusionNet adds to the barycentric areas, relative to their mean.
pub const MASS_EPS: f64 = 1e-8;

/// Barycentric vertex areas: one third of the area of every incident face.
pub fn vertex_areas_barycentric(mesh: &TriMesh) -> Vec<f64> {
    let mut a = alloc::vec![0.0; mesh.n_vertices()];
    for (fi, f) in mesh.faces().iter().enumerate() {
        let area = mesh.face_area(fi);
        for &i in f {
            a[i as usize] += area;
        }
    }
    a.iter_mut().for_each(|x| *x /= 3.0);
    a
}

/// DiffusionNet's lumped mass `a + 1e-8·mean(a)`.
pub fn mass_lumped(mesh: &TriMesh) -> Vec<f64> {
    let mut a = vertex_areas_barycentric(mesh);
    let mean = a.iter().sum::<f64>() / a.len().max(1) as f64;
    a.iter_mut().for_each(|x| *x += MASS_EPS * mean);
    a
}
