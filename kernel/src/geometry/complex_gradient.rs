//! The complex 1-ring vertex gradient of DUO-FM (`Tools/mesh.py`).
//!
//! Each outgoing edge `i→j` is embedded in the tangent plane of `i` as
//! `v_ij = ℓ_ij (cos θ_ij, sin θ_ij)` (3-D edge length, polar angle of
//! [`super::polar_coordinates`]). The gradient at `i` is the unweighted least-squares fit
//! `g_i = argmin_g Σ_j (⟨g, v_ij⟩ − (f_j − f_i))² = E⁺ (f_N − f_i)` with the Moore–Penrose
//! pseudo-inverse of the `deg × 2` matrix `E` and **no** regularisation. It is stored as the
//! complex matrix `G_c` with `(G_c f)_i = g_x + i·g_y`, in the same frames as the
//! connection Laplacian, so that a change of frames `D = diag(e^{iφ})` maps
//! `G_c ↦ Dᴴ G_c` and `L ↦ Dᴴ L D` together.
//!
//! `E⁺ = V Σ⁻² Vᵀ Eᵀ` from the eigen-decomposition of the 2×2 matrix `EᵀE`, dropping
//! eigenvalues below `(1e-15 σ_max)²` as NumPy's `pinv` drops singular values.

use super::PolarCoordinates;
use crate::mesh::TriMesh;
use crate::sparse::Csr;
use alloc::vec::Vec;
use num_complex::Complex64;

/// Builds `G_c` (`#V × #V`, pattern: the 1-ring plus the diagonal).
pub fn complex_gradient(mesh: &TriMesh, polar: &PolarCoordinates) -> Csr<Complex64> {
    let n = mesh.n_vertices();
    let v = mesh.vertices();
    let mut indptr = Vec::with_capacity(n + 1);
    let mut indices = Vec::with_capacity(polar.neighbors.len() + n);
    let mut data = Vec::with_capacity(polar.neighbors.len() + n);
    indptr.push(0);
    let mut e: Vec<[f64; 2]> = Vec::new();
    for i in 0..n {
        let (a, b) = (polar.indptr[i], polar.indptr[i + 1]);
        e.clear();
        for k in a..b {
            let j = polar.neighbors[k];
            let d = [v[j][0] - v[i][0], v[j][1] - v[i][1], v[j][2] - v[i][2]];
            let l = libm::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
            let t = polar.angles[k];
            e.push([l * libm::cos(t), l * libm::sin(t)]);
        }
        // EᵀE = [[p, q], [q, r]]; its eigen-decomposition in closed form.
        let (mut p, mut q, mut r) = (0.0, 0.0, 0.0);
        for w in &e {
            p += w[0] * w[0];
            q += w[0] * w[1];
            r += w[1] * w[1];
        }
        let mean = 0.5 * (p + r);
        let dev = libm::sqrt(0.25 * (p - r) * (p - r) + q * q);
        let (l1, l2) = (mean + dev, mean - dev);
        // Unit eigenvector for l1.
        // Of the two algebraically equivalent forms, take the one without cancellation.
        let (mut c, mut s) = if p >= r { (l1 - r, q) } else { (q, l1 - p) };
        let nn = libm::sqrt(c * c + s * s);
        if nn > 0.0 {
            c /= nn;
            s /= nn;
        } else {
            (c, s) = (1.0, 0.0);
        }
        let tol = 1e-30 * l1.max(0.0);
        let inv1 = if l1 > tol && l1 > 0.0 { 1.0 / l1 } else { 0.0 };
        let inv2 = if l2 > tol && l2 > 0.0 { 1.0 / l2 } else { 0.0 };
        // (EᵀE)⁺ = inv1·u uᵀ + inv2·w wᵀ with u = (c, s), w = (−s, c).
        let m00 = inv1 * c * c + inv2 * s * s;
        let m01 = (inv1 - inv2) * c * s;
        let m11 = inv1 * s * s + inv2 * c * c;
        let mut diag = Complex64::new(0.0, 0.0);
        let mut row: Vec<(usize, Complex64)> = Vec::with_capacity(b - a + 1);
        for (k, w) in (a..b).zip(&e) {
            let gx = m00 * w[0] + m01 * w[1];
            let gy = m01 * w[0] + m11 * w[1];
            let z = Complex64::new(gx, gy);
            diag -= z;
            row.push((polar.neighbors[k], z));
        }
        if b > a {
            row.push((i, diag));
        }
        row.sort_unstable_by_key(|x| x.0);
        for (j, z) in row {
            indices.push(j);
            data.push(z);
        }
        indptr.push(indices.len());
    }
    Csr::from_parts_unchecked(n, n, indptr, indices, data)
}
