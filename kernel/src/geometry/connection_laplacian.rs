//! The vertex connection Laplacian of the Vector Heat Method (Sharp, Soliman & Crane 2019),
//! a complex Hermitian positive semi-definite `#V × #V` matrix.
//!
//! With `θ` the polar coordinates of [`super::polar_coordinates`], the transport of a
//! tangent vector from `i` to `j` along edge `ij` is the unit complex number
//! `r_ij = exp(i(θ_ji + π − θ_ij))` (so `r_ji = conj(r_ij)`). Each face corner opposite
//! edge `ij`, with half-cotangent weight `w = ½ cot`, adds
//! `L_ii += w, L_jj += w, L_ij −= w·r_ji, L_ji −= w·r_ij`, i.e.
//! `uᴴ L u = Σ_edges w_ij |u_j − r_ij u_i|²`: the discrete Dirichlet energy of a vector
//! field, zero exactly on parallel fields. This is geometry-central's
//! `vertexConnectionLaplacian` (cotangents without a denominator guard), in our frames.

use super::cotan_laplacian::assemble_on_graph;
use super::half_cot;
use super::PolarCoordinates;
use crate::mesh::TriMesh;
use crate::sparse::Csr;
use num_complex::Complex64;

/// The transport `r_ij` from `i` to `j` (`None` when `ij` is not an edge).
pub(crate) fn transport(polar: &PolarCoordinates, i: usize, j: usize) -> Option<Complex64> {
    let (tij, tji) = (polar.angle(i, j)?, polar.angle(j, i)?);
    // libm's sin and cos (not the platform's, which the compiler may or may not merge into
    // one `sincos` call depending on inlining): the same bits in every build.
    let a = tji + core::f64::consts::PI - tij;
    Some(Complex64::new(libm::cos(a), libm::sin(a)))
}

/// Builds the connection Laplacian (see the module docs), on the mesh's edge graph and
/// diagonal (the cotan Laplacian's pattern).
pub fn connection_laplacian(mesh: &TriMesh, polar: &PolarCoordinates) -> Csr<Complex64> {
    let v = mesh.vertices();
    assemble_on_graph(mesh, Complex64::new(-0.0, -0.0), |i, j, k| {
        let w = half_cot(v[i], v[j], v[k], 0.0);
        let w = if w.is_finite() { w } else { 0.0 };
        let rij = transport(polar, i, j).unwrap_or(Complex64::new(1.0, 0.0));
        let wc = Complex64::new(w, 0.0);
        [wc, wc, -(rij.conj() * w), -(rij * w)]
    })
}
