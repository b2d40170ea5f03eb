//! The per-shape operators DUO-FM precomputes, in f64.
//!
//! | quantity | function | reference |
//! |---|---|---|
//! | cotan Laplacian (weak, PSD) | [`cotan_laplacian`] | potpourri3d `cotan_laplacian(V, F, denom_eps=1e-10)` |
//! | barycentric areas, lumped mass | [`vertex_areas_barycentric`], [`mass_lumped`] | potpourri3d `vertex_areas`, DiffusionNet `+1e-8·mean` |
//! | Voronoi (mixed) mass | [`mass_voronoi`] | libigl `massmatrix(…, VORONOI)` |
//! | vertex normals, tangent frames | [`vertex_normals`], [`tangent_frames`] | DiffusionNet `geometry.py` |
//! | gradients `gradX`, `gradY` | [`diffusionnet_gradients`] | DiffusionNet `build_grad` |
//! | polar coordinates (rescaled angles) | [`polar_coordinates`] | Vector Heat Method; geometry-central |
//! | connection Laplacian (complex, Hermitian PSD) | [`connection_laplacian`] | geometry-central `vertexConnectionLaplacian` |
//! | complex 1-ring gradient | [`complex_gradient`] | DUO-FM `Tools/mesh.py` |
//! | all of the above | [`ShapeOperators::compute`] | |
//!
//! **Frame convention, shared by the vector-valued operators.** A tangent vector at vertex
//! `i` is a complex number in the polar coordinates of [`polar_coordinates`]: the
//! reference outgoing edge of `i` has angle 0 and angles grow counter-clockwise about the
//! outward normal of counter-clockwise faces, rescaled so that they sum to 2π (π at a
//! boundary vertex). Multiplying by `i` rotates a vector by +90°, like `N × ·`.

mod complex_gradient;
mod connection_laplacian;
mod cotan_laplacian;
mod grad_ops;
mod mass_lumped;
mod mass_voronoi;
mod operators;
mod polar;
mod tangent_frames;
mod vertex_normals;

pub use complex_gradient::complex_gradient;
pub use connection_laplacian::connection_laplacian;
pub use cotan_laplacian::{cotan_laplacian, graph_pattern, COTAN_DENOM_EPS};
pub use grad_ops::{diffusionnet_gradients, GRAD_EPS_REG};
pub use mass_lumped::{mass_lumped, vertex_areas_barycentric, MASS_EPS};
pub use mass_voronoi::mass_voronoi;
pub use operators::ShapeOperators;
pub use polar::{polar_coordinates, PolarCoordinates};
pub use tangent_frames::tangent_frames;
pub use vertex_normals::vertex_normals;

/// Half the cotangent of the angle at `k` in the triangle `(i, j, k)`, as potpourri3d
/// computes it: `½ (p_i − p_k)·(p_j − p_k) / (‖(p_i − p_k)×(p_j − p_k)‖ + eps)`.
#[inline]
pub(crate) fn half_cot(pi: [f64; 3], pj: [f64; 3], pk: [f64; 3], eps: f64) -> f64 {
    use crate::mesh::tri_mesh_ops::{cross, dot, norm, sub};
    let (a, b) = (sub(pi, pk), sub(pj, pk));
    0.5 * dot(a, b) / (norm(cross(a, b)) + eps)
}

#[cfg(test)]
mod tests;
