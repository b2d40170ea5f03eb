//! Parity of the kernel's operators with independent Python references on real meshes
//! (fixtures made by `scripts/reference/make_operator_fixtures.py`).
//!
//! Tolerances (normwise relative, `max|ours − ref| / max|ref|`): cotan Laplacian,
//! barycentric areas, Voronoi mass and DiffusionNet gradients 1e-10; connection Laplacian
//! spectrum 1e-8 relative per eigenvalue (1e-10 absolute near 0; dense on small meshes,
//! our Lanczos against SciPy's `eigsh` on the larger ones) and its gauge-invariant
//! entries (diagonal, |L_ij|, face holonomies) 1e-10.

mod common;

use common::*;
use duofm_kernel::eigen::{generalized_smallest, SpectrumParams};
use duofm_kernel::geometry::{
    connection_laplacian, cotan_laplacian, diffusionnet_gradients, mass_voronoi, polar_coordinates,
    tangent_frames, vertex_areas_barycentric, vertex_normals, COTAN_DENOM_EPS,
};
use duofm_kernel::sparse::Csr;

const MESHES: &[(&str, &str, bool)] = &[
    (
        "faust_tr_reg_000",
        "FAUST_r/shapes_train/tr_reg_000.off",
        true,
    ),
    ("tosca_cat0", "TOSCA_r/off/cat0.off", true),
    ("pyfm_lion", "pyFM_examples/lion-00.off", true),
    (
        "knight",
        "robustness/libigl_tutorial/decimated-knight.off",
        true,
    ),
    (
        "camelhead",
        "robustness/libigl_tutorial/camelhead.off",
        true,
    ),
    ("hemisphere", "robustness/libigl_tests/hemisphere.obj", true),
    ("tinytorus", "robustness/libigl_tests/TinyTorus.obj", true),
    ("beetle", "robustness/common3d/beetle.obj", false),
];

fn select(v: &[f64], rows: &[usize], width: usize) -> Vec<f64> {
    rows.iter()
        .flat_map(|&r| v[r * width..(r + 1) * width].iter().copied())
        .collect()
}

fn probe(m: &Csr<f64>, p: &[f64]) -> Vec<f64> {
    let mut y = vec![0.0; m.nrows() * 2];
    m.mul_dense(p, 2, &mut y).unwrap();
    y
}

fn check(name: &str, what: &str, ours: &[f64], reference: &[f64], tol: f64) {
    let e = rel_err(ours, reference);
    println!("{name:18} {what:22} rel err {e:.2e}");
    assert!(
        e <= tol,
        "{name}: {what} differs from the reference: {e:e} > {tol:e}"
    );
}

#[test]
fn operators_match_python_references() {
    let Some(data) = data_dir() else { return };
    for &(name, rel, vhm) in MESHES {
        let fx = fixture(&format!("operators/{name}.npz"));
        let mesh = read(&data.join(rel)).mesh;
        let n = mesh.n_vertices();
        assert_eq!(
            n as i64,
            fx["n_vertices"].to_i64().unwrap()[0],
            "{name}: vertex count"
        );
        assert_eq!(
            mesh.n_faces() as i64,
            fx["n_faces"].to_i64().unwrap()[0],
            "{name}: face count"
        );
        let vsum: Vec<f64> = (0..3)
            .map(|k| mesh.vertices().iter().map(|p| p[k]).sum())
            .collect();
        check(
            name,
            "vertex sum",
            &vsum,
            &fx["vertex_sum"].to_f64().unwrap(),
            1e-12,
        );
        let rows: Vec<usize> = fx["rows"]
            .to_i64()
            .unwrap()
            .iter()
            .map(|&r| r as usize)
            .collect();
        let p = probes(mesh.vertices());

        let l = cotan_laplacian(&mesh, COTAN_DENOM_EPS);
        let diag = l.diagonal();
        check(
            name,
            "L diagonal",
            &select(&diag, &rows, 1),
            &fx["L_diag"].to_f64().unwrap(),
            1e-10,
        );
        check(
            name,
            "L probes",
            &select(&probe(&l, &p), &rows, 2),
            &fx["L_probe"].to_f64().unwrap(),
            1e-10,
        );
        let areas = vertex_areas_barycentric(&mesh);
        check(
            name,
            "barycentric areas",
            &select(&areas, &rows, 1),
            &fx["areas"].to_f64().unwrap(),
            1e-10,
        );
        let mv = mass_voronoi(&mesh);
        check(
            name,
            "Voronoi mass",
            &select(&mv, &rows, 1),
            &fx["mass_voronoi"].to_f64().unwrap(),
            1e-10,
        );

        let frames = tangent_frames(&vertex_normals(&mesh));
        let flat: Vec<f64> = frames.iter().flatten().flatten().copied().collect();
        check(
            name,
            "frames",
            &select(&flat, &rows, 9),
            &fx["frames"].to_f64().unwrap(),
            1e-10,
        );
        let (gx, gy) = diffusionnet_gradients(mesh.vertices(), &frames, &l);
        check(
            name,
            "gradX probes",
            &select(&probe(&gx, &p), &rows, 2),
            &fx["gradX_probe"].to_f64().unwrap(),
            1e-10,
        );
        check(
            name,
            "gradY probes",
            &select(&probe(&gy, &p), &rows, 2),
            &fx["gradY_probe"].to_f64().unwrap(),
            1e-10,
        );

        if !vhm {
            continue;
        }
        let lc = connection_laplacian(&mesh, &polar_coordinates(&mesh, None));
        let cdiag: Vec<f64> = lc.diagonal().iter().map(|z| z.re).collect();
        check(
            name,
            "Lconn diagonal",
            &select(&cdiag, &rows, 1),
            &fx["Lconn_diag"].to_f64().unwrap(),
            1e-10,
        );
        let fsel: Vec<usize> = fx["faces_sel"]
            .to_i64()
            .unwrap()
            .iter()
            .map(|&x| x as usize)
            .collect();
        let ref_abs = fx["Lconn_face_abs"].to_f64().unwrap();
        let ref_hol = fx["Lconn_face_holonomy"].to_f64().unwrap();
        let mut abs = Vec::new();
        let mut worst_hol = 0.0f64;
        let scale = ref_abs.iter().fold(0.0f64, |m, x| m.max(*x));
        for (k, &f) in fsel.iter().enumerate() {
            let [i, j, kk] = mesh.faces()[f].map(|x| x as usize);
            let (a, b, c) = (
                lc.get(i, j).unwrap(),
                lc.get(j, kk).unwrap(),
                lc.get(kk, i).unwrap(),
            );
            abs.extend([a.norm(), b.norm(), c.norm()]);
            let prod = -(a * b * c);
            if ref_abs[3 * k..3 * k + 3].iter().all(|&x| x > 1e-6 * scale) {
                let d = (prod.arg() - ref_hol[k] + std::f64::consts::PI)
                    .rem_euclid(2.0 * std::f64::consts::PI)
                    - std::f64::consts::PI;
                worst_hol = worst_hol.max(d.abs());
            }
        }
        check(name, "Lconn |L_ij| on faces", &abs, &ref_abs, 1e-10);
        println!(
            "{name:18} {:22} max angle err {worst_hol:.2e}",
            "Lconn face holonomy"
        );
        assert!(worst_hol < 1e-9, "{name}: holonomy differs by {worst_hol}");
        if n > 600 {
            // Larger meshes: our shift-invert Lanczos against SciPy's eigsh (k = 20) on the
            // potpourri3d matrix, both with the Voronoi mass.
            let e = generalized_smallest(&lc, &mv, &SpectrumParams::connection(20)).unwrap();
            let reference = fx["Lconn_evals_voronoi"].to_f64().unwrap();
            let mut worst = 0.0f64;
            for (a, b) in e.values.iter().zip(&reference) {
                worst = worst.max(((a - b) / b).abs());
            }
            println!(
                "{name:18} {:22} rel err {worst:.2e} over 20 eigenvalues (Lanczos)",
                "Lconn spectrum"
            );
            assert!(
                worst <= 1e-8,
                "{name}: connection Laplacian spectrum differs: {worst:e}"
            );
        }
        if n <= 600 {
            let ours = dense_hermitian_spectrum(&lc, &mv);
            let reference = fx["Lconn_evals_voronoi"].to_f64().unwrap();
            let mut worst = 0.0f64;
            for (a, b) in ours.iter().zip(&reference) {
                let e = if b.abs() < 1e-2 {
                    (a - b).abs() / 1e-2
                } else {
                    ((a - b) / b).abs()
                };
                worst = worst.max(e);
            }
            println!(
                "{name:18} {:22} rel err {worst:.2e} over {} eigenvalues",
                "Lconn spectrum",
                reference.len()
            );
            assert!(
                worst <= 1e-8,
                "{name}: connection Laplacian spectrum differs: {worst:e}"
            );
        }
    }
}
