//! Property tests of the operators on random small meshes (proptest), against dense
//! linear algebra and exact identities.

use super::*;
use crate::mesh::shapes::{grid, icosphere};
use crate::mesh::TriMesh;
use crate::sparse::Csr;
use alloc::vec::Vec;
use nalgebra::{DMatrix, SymmetricEigen};
use num_complex::Complex64;
use proptest::prelude::*;

/// An icosphere (level 1 or 2) with every vertex moved radially and tangentially by up to
/// `jitter`, then rotated, scaled and translated.
fn random_sphere(level: u32, jitter: f64, seed: u64) -> TriMesh {
    let mut rng = vertex_normals::SplitMix(seed);
    let (mut v, f) = icosphere(level).into_parts();
    for p in &mut v {
        for x in p.iter_mut() {
            *x += jitter * (rng.next_f64() - 0.5);
        }
    }
    let r = random_rotation(&mut rng);
    let s = 0.5 + 2.0 * rng.next_f64();
    let t = [rng.next_f64(), rng.next_f64(), rng.next_f64()];
    for p in &mut v {
        *p = apply(&r, s, t, *p);
    }
    TriMesh::new(v, f).unwrap()
}

fn random_rotation(rng: &mut vertex_normals::SplitMix) -> [[f64; 3]; 3] {
    // Unit quaternion → rotation matrix.
    let mut q = [0.0; 4];
    let mut n = 0.0;
    while n < 1e-3 {
        q = [
            rng.next_f64() - 0.5,
            rng.next_f64() - 0.5,
            rng.next_f64() - 0.5,
            rng.next_f64() - 0.5,
        ];
        n = libm::sqrt(q.iter().map(|x| x * x).sum());
    }
    let [w, x, y, z] = q.map(|c| c / n);
    [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - w * z),
            2.0 * (x * z + w * y),
        ],
        [
            2.0 * (x * y + w * z),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - w * x),
        ],
        [
            2.0 * (x * z - w * y),
            2.0 * (y * z + w * x),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ]
}

fn apply(r: &[[f64; 3]; 3], s: f64, t: [f64; 3], p: [f64; 3]) -> [f64; 3] {
    let mut o = [0.0; 3];
    for i in 0..3 {
        o[i] = s * (r[i][0] * p[0] + r[i][1] * p[1] + r[i][2] * p[2]) + t[i];
    }
    o
}

fn dense_real(l: &Csr<f64>) -> DMatrix<f64> {
    let n = l.nrows();
    let mut a = DMatrix::zeros(n, n);
    for i in 0..n {
        let (c, v) = l.row(i);
        for (&j, &x) in c.iter().zip(v) {
            a[(i, j)] = x;
        }
    }
    a
}

/// Eigenvalues of `M^{-1/2} L M^{-1/2}` for complex Hermitian `L` via the real embedding
/// (each eigenvalue once), ascending.
fn hermitian_spectrum(l: &Csr<Complex64>, m: &[f64]) -> Vec<f64> {
    let n = l.nrows();
    let mut a = DMatrix::zeros(2 * n, 2 * n);
    for i in 0..n {
        let (c, v) = l.row(i);
        for (&j, z) in c.iter().zip(v) {
            let s = 1.0 / libm::sqrt(m[i] * m[j]);
            a[(i, j)] = z.re * s;
            a[(n + i, n + j)] = z.re * s;
            a[(i, n + j)] = -z.im * s;
            a[(n + i, j)] = z.im * s;
        }
    }
    let mut ev: Vec<f64> = SymmetricEigen::new(a).eigenvalues.iter().copied().collect();
    ev.sort_by(|x, y| x.partial_cmp(y).unwrap());
    ev.iter().step_by(2).copied().collect()
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    /// L·1 = 0, L = Lᵀ exactly, L positive semi-definite; the lumped masses are positive
    /// and sum to the area.
    #[test]
    fn laplacian_is_symmetric_psd_with_constant_null_space(seed in any::<u64>(), jitter in 0.0f64..0.15) {
        let m = random_sphere(1, jitter, seed);
        let l = cotan_laplacian(&m, COTAN_DENOM_EPS);
        prop_assert_eq!(l.hermitian_defect(), 0.0);
        let mut y = alloc::vec![0.0; m.n_vertices()];
        l.mul_vec(&alloc::vec![1.0; m.n_vertices()], &mut y).unwrap();
        let scale = max_abs(l.data());
        prop_assert!(max_abs(&y) <= 1e-13 * scale, "L·1 = {}", max_abs(&y));
        let ev = SymmetricEigen::new(dense_real(&l)).eigenvalues;
        let min = ev.iter().fold(f64::INFINITY, |a, &b| a.min(b));
        prop_assert!(min >= -1e-12 * scale, "min eigenvalue {min}");
        let area = m.area();
        let a = vertex_areas_barycentric(&m);
        let v = mass_voronoi(&m);
        prop_assert!((a.iter().sum::<f64>() - area).abs() <= 1e-12 * area);
        prop_assert!((v.iter().sum::<f64>() - area).abs() <= 1e-12 * area);
        prop_assert!(a.iter().chain(&v).all(|&x| x > 0.0));
    }

    /// Operators are invariant under rigid motions (and scale as they should).
    #[test]
    fn operators_are_invariant_to_rigid_motions(seed in any::<u64>()) {
        let m = random_sphere(1, 0.1, seed);
        let mut rng = vertex_normals::SplitMix(seed ^ 0xABCD);
        let r = random_rotation(&mut rng);
        let moved: Vec<[f64; 3]> = m.vertices().iter().map(|&p| apply(&r, 1.0, [3.0, -1.0, 2.0], p)).collect();
        let m2 = TriMesh::new(moved, m.faces().to_vec()).unwrap();
        let (l1, l2) = (cotan_laplacian(&m, 0.0), cotan_laplacian(&m2, 0.0));
        let d: Vec<f64> = l1.data().iter().zip(l2.data()).map(|(a, b)| a - b).collect();
        prop_assert!(max_abs(&d) <= 1e-11 * max_abs(l1.data()));
        let (v1, v2) = (mass_voronoi(&m), mass_voronoi(&m2));
        let d: Vec<f64> = v1.iter().zip(&v2).map(|(a, b)| a - b).collect();
        prop_assert!(max_abs(&d) <= 1e-12 * max_abs(&v1));
        let s1 = hermitian_spectrum(&connection_laplacian(&m, &polar_coordinates(&m, None)), &v1);
        let s2 = hermitian_spectrum(&connection_laplacian(&m2, &polar_coordinates(&m2, None)), &v2);
        for (a, b) in s1.iter().zip(&s2) {
            prop_assert!((a - b).abs() <= 1e-9 * (1.0 + a.abs()));
        }
    }

    /// Relabelling the vertices permutes every operator accordingly.
    #[test]
    fn operators_follow_vertex_relabelling(seed in any::<u64>()) {
        let m = random_sphere(1, 0.1, seed);
        let n = m.n_vertices();
        let mut rng = vertex_normals::SplitMix(seed);
        let mut perm: Vec<usize> = (0..n).collect();
        for i in (1..n).rev() {
            let j = (rng.next_f64() * (i + 1) as f64) as usize;
            perm.swap(i, j.min(i));
        }
        // new vertex perm[i] = old vertex i
        let mut v2 = alloc::vec![[0.0; 3]; n];
        for i in 0..n {
            v2[perm[i]] = m.vertices()[i];
        }
        let f2: Vec<[u32; 3]> = m.faces().iter().map(|f| f.map(|i| perm[i as usize] as u32)).collect();
        let m2 = TriMesh::new(v2, f2).unwrap();
        let (l1, l2) = (cotan_laplacian(&m, COTAN_DENOM_EPS), cotan_laplacian(&m2, COTAN_DENOM_EPS));
        for i in 0..n {
            let (c, v) = l1.row(i);
            for (&j, &x) in c.iter().zip(v) {
                let y = l2.get(perm[i], perm[j]).unwrap();
                prop_assert!((x - y).abs() <= 1e-12 * x.abs().max(1.0));
            }
        }
        let (g1, g2) = (vertex_areas_barycentric(&m), vertex_areas_barycentric(&m2));
        for i in 0..n {
            prop_assert!((g1[i] - g2[perm[i]]).abs() <= 1e-14);
        }
        let s1 = hermitian_spectrum(&connection_laplacian(&m, &polar_coordinates(&m, None)), &mass_voronoi(&m));
        let s2 = hermitian_spectrum(&connection_laplacian(&m2, &polar_coordinates(&m2, None)), &mass_voronoi(&m2));
        for (a, b) in s1.iter().zip(&s2) {
            prop_assert!((a - b).abs() <= 1e-9 * (1.0 + a.abs()));
        }
    }

    /// Rotating every vertex frame by φ_i maps Lconn ↦ D·Lconn·Dᴴ and gradC ↦ D·gradC with
    /// D = diag(e^{iφ}), so the spectrum (and pinv(Ψ)·gradC) is unchanged.
    #[test]
    fn frame_rotations_change_lconn_and_gradc_together(seed in any::<u64>()) {
        let m = random_sphere(1, 0.1, seed);
        let n = m.n_vertices();
        let mut rng = vertex_normals::SplitMix(seed ^ 7);
        let phi: Vec<f64> = (0..n).map(|_| 2.0 * core::f64::consts::PI * rng.next_f64()).collect();
        let (p0, p1) = (polar_coordinates(&m, None), polar_coordinates(&m, Some(&phi)));
        let (l0, l1) = (connection_laplacian(&m, &p0), connection_laplacian(&m, &p1));
        let (g0, g1) = (complex_gradient(&m, &p0), complex_gradient(&m, &p1));
        let d: Vec<Complex64> = phi.iter().map(|&a| Complex64::from_polar(1.0, a)).collect();
        let scale = l0.data().iter().fold(0.0f64, |a, z| a.max(z.norm()));
        for i in 0..n {
            let (c, v) = l0.row(i);
            for (&j, &z) in c.iter().zip(v) {
                let expect = d[i] * z * d[j].conj();
                prop_assert!((l1.get(i, j).unwrap() - expect).norm() <= 1e-12 * scale);
            }
            let (c, v) = g0.row(i);
            for (&j, &z) in c.iter().zip(v) {
                prop_assert!((g1.get(i, j).unwrap() - d[i] * z).norm() <= 1e-10 * z.norm().max(1.0));
            }
        }
        let mv = mass_voronoi(&m);
        let (s0, s1) = (hermitian_spectrum(&l0, &mv), hermitian_spectrum(&l1, &mv));
        for (a, b) in s0.iter().zip(&s1) {
            prop_assert!((a - b).abs() <= 1e-9 * (1.0 + a.abs()));
        }
        prop_assert!(s0[0] >= -1e-9, "Lconn must be PSD, min eigenvalue {}", s0[0]);
        prop_assert!(l0.hermitian_defect() <= 1e-15 * scale);
    }

    /// Gradients of constants vanish; the gradient of a linear function is its tangent
    /// projection up to discretisation error on a fine sphere.
    #[test]
    fn gradients_of_constant_and_linear_functions(seed in any::<u64>(), a in prop::array::uniform3(-1.0f64..1.0)) {
        let mut m = random_sphere(3, 0.0, seed);
        // Radius ~10 so DiffusionNet's absolute 1e-5 regulariser is negligible.
        for p in m.vertices_mut() {
            *p = p.map(|x| x * 10.0);
        }
        let n = m.n_vertices();
        let l = cotan_laplacian(&m, COTAN_DENOM_EPS);
        let frames = tangent_frames(&vertex_normals(&m));
        let (gx, gy) = diffusionnet_gradients(m.vertices(), &frames, &l);
        let polar = polar_coordinates(&m, None);
        let gc = complex_gradient(&m, &polar);
        let ones = alloc::vec![1.0; n];
        let mut y = alloc::vec![0.0; n];
        for g in [&gx, &gy] {
            g.mul_vec(&ones, &mut y).unwrap();
            prop_assert!(max_abs(&y) <= 1e-12 * max_abs(g.data()));
        }
        let mut yc = alloc::vec![Complex64::new(0.0, 0.0); n];
        let onesc = alloc::vec![Complex64::new(1.0, 0.0); n];
        gc.mul_vec(&onesc, &mut yc).unwrap();
        prop_assert!(yc.iter().all(|z| z.norm() <= 1e-12));
        let f: Vec<f64> = m.vertices().iter().map(|p| a[0] * p[0] + a[1] * p[1] + a[2] * p[2]).collect();
        let (mut fx, mut fy) = (alloc::vec![0.0; n], alloc::vec![0.0; n]);
        gx.mul_vec(&f, &mut fx).unwrap();
        gy.mul_vec(&f, &mut fy).unwrap();
        let fc: Vec<Complex64> = f.iter().map(|&x| Complex64::new(x, 0.0)).collect();
        gc.mul_vec(&fc, &mut yc).unwrap();
        let na = libm::sqrt(a.iter().map(|x| x * x).sum::<f64>()).max(1e-3);
        for i in 0..n {
            let [x, yv, nn] = frames[i];
            let an = a[0] * nn[0] + a[1] * nn[1] + a[2] * nn[2];
            let at = [a[0] - an * nn[0], a[1] - an * nn[1], a[2] - an * nn[2]];
            let ex = at[0] * x[0] + at[1] * x[1] + at[2] * x[2];
            let ey = at[0] * yv[0] + at[1] * yv[1] + at[2] * yv[2];
            prop_assert!(libm::hypot(fx[i] - ex, fy[i] - ey) <= 0.05 * na, "DiffusionNet gradient at {i}");
            let tnorm = libm::sqrt(at.iter().map(|c| c * c).sum::<f64>());
            prop_assert!((yc[i].norm() - tnorm).abs() <= 0.05 * na, "complex gradient magnitude at {i}");
        }
    }
}

/// On a flat grid (angle sums 2π inside, π along straight sides) the complex gradient of a
/// linear function is exact, and the field that is constant in the plane is parallel:
/// `Lconn·u = 0` away from the four corners (where the π/2 angle sum is rescaled).
#[test]
fn flat_grid_gradient_is_exact_and_parallel_fields_are_harmonic() {
    let m = grid(8, 6);
    let n = m.n_vertices();
    let polar = polar_coordinates(&m, None);
    let gc = complex_gradient(&m, &polar);
    let lc = connection_laplacian(&m, &polar);
    let a = [0.7, -1.3];
    let f: Vec<Complex64> = m
        .vertices()
        .iter()
        .map(|p| Complex64::new(a[0] * p[0] + a[1] * p[1], 0.0))
        .collect();
    let mut g = alloc::vec![Complex64::new(0.0, 0.0); n];
    gc.mul_vec(&f, &mut g).unwrap();
    // Global angle of each vertex's reference edge, and the parallel field e^{-i·ref}.
    let v = m.vertices();
    let corner = |p: [f64; 3]| (p[0] == 0.0 || p[0] == 1.0) && (p[1] == 0.0 || p[1] == 1.0);
    let mut u = alloc::vec![Complex64::new(0.0, 0.0); n];
    for i in 0..n {
        let (s, e) = (polar.indptr[i], polar.indptr[i + 1]);
        let k = (s..e).find(|&k| polar.angles[k] == 0.0).unwrap();
        let j = polar.neighbors[k];
        let r = libm::atan2(v[j][1] - v[i][1], v[j][0] - v[i][0]);
        u[i] = Complex64::from_polar(1.0, -r);
        if corner(v[i]) {
            continue;
        }
        // g in global coordinates = e^{i·ref} g must be (a0, a1).
        let gg = g[i] * Complex64::from_polar(1.0, r);
        assert!(
            (gg - Complex64::new(a[0], a[1])).norm() < 1e-12,
            "vertex {i}: {gg}"
        );
    }
    let mut lu = alloc::vec![Complex64::new(0.0, 0.0); n];
    lc.mul_vec(&u, &mut lu).unwrap();
    for i in 0..n {
        let near_corner = polar.neighbors[polar.indptr[i]..polar.indptr[i + 1]]
            .iter()
            .chain(core::iter::once(&i))
            .any(|&j| corner(v[j]));
        if !near_corner {
            assert!(lu[i].norm() < 1e-12, "vertex {i}: (L u)_i = {}", lu[i]);
        }
    }
    // DiffusionNet's gradient is exact up to its 1e-5 regulariser on the flat grid.
    let l = cotan_laplacian(&m, COTAN_DENOM_EPS);
    let frames = tangent_frames(&vertex_normals(&m));
    let (gx, gy) = diffusionnet_gradients(m.vertices(), &frames, &l);
    let fr: Vec<f64> = f.iter().map(|z| z.re).collect();
    let (mut x, mut y) = (alloc::vec![0.0; n], alloc::vec![0.0; n]);
    gx.mul_vec(&fr, &mut x).unwrap();
    gy.mul_vec(&fr, &mut y).unwrap();
    for i in 0..n {
        let [fxv, fyv, _] = frames[i];
        let ex = a[0] * fxv[0] + a[1] * fxv[1];
        let ey = a[0] * fyv[0] + a[1] * fyv[1];
        assert!(libm::hypot(x[i] - ex, y[i] - ey) < 2e-2, "vertex {i}");
    }
}

/// Boundaries, several components and non-manifold edges still give finite, Hermitian
/// operators.
#[test]
fn awkward_topologies_give_finite_hermitian_operators() {
    // Two triangles sharing an edge with a third "fin" triangle (non-manifold edge), plus a
    // separate component.
    let v = alloc::vec![
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, -1.0, 0.2],
        [0.3, 0.3, 1.0],
        [5.0, 5.0, 5.0],
        [6.0, 5.0, 5.0],
        [5.0, 6.0, 5.0],
    ];
    let f = alloc::vec![[0, 1, 2], [1, 0, 3], [0, 1, 4], [5, 6, 7]];
    let m = TriMesh::new(v, f).unwrap();
    let ops = ShapeOperators::compute(&m).unwrap();
    assert_eq!(ops.laplacian.hermitian_defect(), 0.0);
    assert!(ops.connection_laplacian.hermitian_defect() < 1e-15);
    assert!(ops.grad_complex.all_finite() && ops.grad_x.all_finite());
    let p = polar_coordinates(&m, None);
    assert!(
        p.fans[0] >= 2,
        "the non-manifold edge splits the fans at vertex 0"
    );
    assert!(p.boundary[5]);
}

/// A matrix from per-corner terms summed through `Triplets` (the definition that
/// `assemble_on_graph` must reproduce bit for bit): for each face corner `i` with the edge
/// `ij` opposite `k`, the terms of `(i, i)`, `(j, j)`, `(i, j)` and `(j, i)`.
fn by_triplets<T: crate::scalar::Scalar>(
    m: &crate::mesh::TriMesh,
    mut corner: impl FnMut(usize, usize, usize) -> [T; 4],
) -> crate::sparse::Csr<T> {
    let n = m.n_vertices();
    let mut t = crate::sparse::Triplets::new(n, n);
    for (i, j, k) in super::cotan_laplacian::corners(m) {
        let [ii, jj, ij, ji] = corner(i, j, k);
        t.push(i, i, ii);
        t.push(j, j, jj);
        t.push(i, j, ij);
        t.push(j, i, ji);
    }
    t.into_csr()
}

/// The direct CSR assembly of the cotan and connection Laplacians gives the same bits,
/// pattern and order as summing the same per-corner entries through `Triplets` (the
/// definition).
#[test]
fn cotan_assembly_matches_triplets() {
    use crate::mesh::shapes::demo_blob;
    use num_complex::Complex64;
    // A closed mesh, one with a boundary, and one with a duplicated face (a non-manifold
    // edge: three faces) and a vertex used by no face.
    let mut extra = grid(5, 4);
    let mut faces = extra.faces().to_vec();
    faces.push(faces[3]);
    let mut verts = extra.vertices().to_vec();
    verts.push([9.0, 9.0, 9.0]);
    extra = crate::mesh::TriMesh::new(verts, faces).unwrap();
    for m in [icosphere(2), grid(7, 3), demo_blob(1), extra] {
        let v = m.vertices();
        let want = by_triplets(&m, |i, j, k| {
            let w = super::half_cot(v[i], v[j], v[k], COTAN_DENOM_EPS);
            [w, w, -w, -w]
        });
        let got = cotan_laplacian(&m, COTAN_DENOM_EPS);
        assert_eq!(got.indptr(), want.indptr());
        assert_eq!(got.indices(), want.indices());
        let bits = |c: &crate::sparse::Csr<f64>| {
            c.data()
                .iter()
                .map(|x| x.to_bits())
                .collect::<alloc::vec::Vec<_>>()
        };
        assert_eq!(bits(&got), bits(&want));
        // The connection Laplacian, as it was assembled before (complex entries).
        let polar = super::polar_coordinates(&m, None);
        let want = by_triplets(&m, |i, j, k| {
            let w = super::half_cot(v[i], v[j], v[k], 0.0);
            let w = if w.is_finite() { w } else { 0.0 };
            let rij = super::connection_laplacian::transport(&polar, i, j)
                .unwrap_or(Complex64::new(1.0, 0.0));
            let wc = Complex64::new(w, 0.0);
            [wc, wc, -(rij.conj() * w), -(rij * w)]
        });
        let got = super::connection_laplacian(&m, &polar);
        assert_eq!(got.indptr(), want.indptr());
        assert_eq!(got.indices(), want.indices());
        let cbits = |c: &crate::sparse::Csr<Complex64>| {
            c.data()
                .iter()
                .map(|x| (x.re.to_bits(), x.im.to_bits()))
                .collect::<alloc::vec::Vec<_>>()
        };
        assert_eq!(cbits(&got), cbits(&want));
    }
}
