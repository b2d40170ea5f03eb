//! The page's bundled default pair, made by the project (nothing third-party): the demo
//! blob (`duofm demo-mesh`, an asymmetric bumpy ellipsoid) and a smooth non-rigid
//! deformation of it — bent along its long axis and twisted about it (mildly: the blob is
//! thick, so a strong bend is far from isometric). Both have the same
//! connectivity and vertex order, so the ground-truth map is the identity.

use duofm_kernel::mesh::shapes::demo_blob;
use duofm_kernel::mesh::TriMesh;

/// Subdivision level of the default pair (2 562 vertices, 5 120 triangles).
pub const LEVEL: u32 = 4;

/// Curvature of the bend (1 / radius) in the blob's own units (long axis ≈ ±1.3).
pub const BEND: f64 = 0.35;
/// Twist about the long axis, radians per unit length.
pub const TWIST: f64 = 0.3;

/// The deformation applied to one point of the blob.
pub fn deform(p: [f64; 3]) -> [f64; 3] {
    let [x, y, z] = p;
    // Twist about the x axis (libm, not std: the same bits natively and in wasm).
    let (s, c) = (libm::sin(TWIST * x), libm::cos(TWIST * x));
    let (y, z) = (c * y - s * z, s * y + c * z);
    // Bend the x axis into an arc of radius 1/BEND in the x-y plane.
    let r = 1.0 / BEND;
    let (s, c) = (libm::sin(BEND * x), libm::cos(BEND * x));
    [(r - y) * s, r - (r - y) * c, z]
}

/// The pair at `level`: the blob and its deformation.
pub fn pair(level: u32) -> (TriMesh, TriMesh) {
    let a = demo_blob(level);
    let v: Vec<[f64; 3]> = a.vertices().iter().map(|&p| deform(p)).collect();
    let b = TriMesh::new(v, a.faces().to_vec()).expect("same faces, finite vertices");
    (a, b)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_connectivity_and_smooth() {
        let (a, b) = pair(2);
        assert_eq!(a.faces(), b.faces());
        // Near-isometric: every edge keeps its length within 35 %.
        for f in a.faces() {
            for e in 0..3 {
                let (i, j) = (f[e] as usize, f[(e + 1) % 3] as usize);
                let d = |m: &TriMesh| {
                    let (p, q) = (m.vertices()[i], m.vertices()[j]);
                    ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt()
                };
                let r = d(&b) / d(&a);
                assert!((0.65..1.35).contains(&r), "edge ratio {r}");
            }
        }
    }
}
