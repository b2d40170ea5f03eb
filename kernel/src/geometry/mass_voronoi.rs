//! Voronoi ("mixed") lumped mass of Meyer et al. 2003, as libigl's
//! `massmatrix(V, F, MASSMATRIX_TYPE_VORONOI)` computes it.
//!
//! Per triangle with corner cosines `cos_c` and opposite edge lengths `l_c`:
//! - non-obtuse: corner `c` receives the area of its Voronoi region,
//!   `(p_{c+1} + p_{c+2}) / 2` where `p_c = A · b_c / Σ b` and `b_c = cos_c · l_c` are the
//!   (unnormalised) barycentric coordinates of the circumcentre;
//! - obtuse at corner `c`: `c` receives `A/2` and the two others `A/4` each
//!   (the rule is applied for corners 0, 1, 2 in turn, as libigl does).
//!
//! Triangles with a zero-length edge contribute `A/3` to each corner (they have zero area
//! after [`crate::mesh::clean`], so this only keeps the result finite).

use crate::mesh::TriMesh;
use alloc::vec::Vec;

/// The Voronoi mass of each vertex (`#V`).
pub fn mass_voronoi(mesh: &TriMesh) -> Vec<f64> {
    let mut m = alloc::vec![0.0; mesh.n_vertices()];
    let v = mesh.vertices();
    for (fi, f) in mesh.faces().iter().enumerate() {
        let p = f.map(|i| v[i as usize]);
        let d = |a: [f64; 3], b: [f64; 3]| {
            libm::sqrt(
                (a[0] - b[0]) * (a[0] - b[0])
                    + (a[1] - b[1]) * (a[1] - b[1])
                    + (a[2] - b[2]) * (a[2] - b[2]),
            )
        };
        // l[c] is the length of the edge opposite corner c.
        let l = [d(p[1], p[2]), d(p[2], p[0]), d(p[0], p[1])];
        let area = mesh.face_area(fi);
        let quads: [f64; 3] = if l.iter().any(|&x| x.is_nan() || x <= 0.0) {
            [area / 3.0; 3]
        } else {
            let cos = [
                (l[2] * l[2] + l[1] * l[1] - l[0] * l[0]) / (2.0 * l[1] * l[2]),
                (l[0] * l[0] + l[2] * l[2] - l[1] * l[1]) / (2.0 * l[2] * l[0]),
                (l[1] * l[1] + l[0] * l[0] - l[2] * l[2]) / (2.0 * l[0] * l[1]),
            ];
            let b = [cos[0] * l[0], cos[1] * l[1], cos[2] * l[2]];
            let s = b[0] + b[1] + b[2];
            let part = b.map(|x| x / s * area);
            let mut q = [
                0.5 * (part[1] + part[2]),
                0.5 * (part[2] + part[0]),
                0.5 * (part[0] + part[1]),
            ];
            for c in 0..3 {
                if cos[c] < 0.0 {
                    q = [area / 4.0; 3];
                    q[c] = area / 2.0;
                }
            }
            q
        };
        for c in 0..3 {
            m[f[c] as usize] += quads[c];
        }
    }
    m
}
