//! Eigenpairs against SciPy (`scripts/reference/make_spectrum_fixtures.py`): the 128
//! smallest of DiffusionNet's `(L + 1e-8 I, M)` and the 20 smallest of DUO-FM's
//! `(Lconn, M_voronoi)`, on closed benchmark meshes.
//!
//! Acceptance: eigenvalues to 1e-8 relative (1e-10 absolute near 0), residuals
//! `‖Aφ − λMφ‖ / ‖λMφ‖ ≤ 1e-8` (measured against `1e-3·λ_k` for eigenvalues below that)
//! and `max |ΦᴴMΦ − I| ≤ 1e-10`. `cargo test` runs a representative subset; the ignored
//! test runs every closed mesh (`cargo test --release --test spectrum_parity -- --ignored`).

mod common;

use common::*;
use duofm_kernel::eigen::{accuracy, generalized_smallest, SpectrumParams};
use duofm_kernel::geometry::{
    connection_laplacian, cotan_laplacian, mass_lumped, mass_voronoi, polar_coordinates,
    COTAN_DENOM_EPS,
};
use std::path::Path;

fn compare(name: &str, ours: &[f64], reference: &[f64]) -> f64 {
    assert_eq!(ours.len(), reference.len(), "{name}");
    let mut worst = 0.0f64;
    for (a, b) in ours.iter().zip(reference) {
        let e = if b.abs() < 1e-2 {
            (a - b).abs() / 1e-2
        } else {
            ((a - b) / b).abs()
        };
        assert!(
            (a - b).abs() <= 1e-8 * b.abs() || (a - b).abs() <= 1e-10,
            "{name}: eigenvalue {a} vs scipy {b}"
        );
        worst = worst.max(e);
    }
    worst
}

fn check_mesh(
    data: &Path,
    rel: &str,
    fx: &std::collections::HashMap<String, duofm_kernel::io::npy::NpyArray>,
) {
    let name = rel.replace('/', "__");
    let name = name
        .rsplit_once('.')
        .map(|x| x.0)
        .unwrap_or(&name)
        .to_string();
    let mesh = read(&data.join(rel)).mesh;
    let l = cotan_laplacian(&mesh, COTAN_DENOM_EPS);
    let m = mass_lumped(&mesh);
    let t = std::time::Instant::now();
    let e = generalized_smallest(&l, &m, &SpectrumParams::diffusionnet(128)).unwrap();
    let dt = t.elapsed().as_secs_f64();
    let rel_err = compare(
        &name,
        &e.values,
        &fx[&format!("{name}__evals")].to_f64().unwrap(),
    );
    let (res, orth) = accuracy(&l, 1e-8, &m, &e);
    assert!(res <= 1e-8, "{name}: residual {res:e}");
    assert!(orth <= 1e-10, "{name}: orthonormality {orth:e}");
    let lc = connection_laplacian(&mesh, &polar_coordinates(&mesh, None));
    let mv = mass_voronoi(&mesh);
    let c = generalized_smallest(&lc, &mv, &SpectrumParams::connection(20)).unwrap();
    let crel = compare(
        &name,
        &c.values,
        &fx[&format!("{name}__cevals")].to_f64().unwrap(),
    );
    let (cres, corth) = accuracy(&lc, 0.0, &mv, &c);
    assert!(cres <= 1e-8, "{name}: complex residual {cres:e}");
    assert!(corth <= 1e-10, "{name}: complex orthonormality {corth:e}");
    println!(
        "{name:40} n={:6} real: rel {rel_err:.1e} res {res:.1e} orth {orth:.1e} ({dt:.2}s) | complex: rel {crel:.1e} res {cres:.1e} orth {corth:.1e}",
        mesh.n_vertices()
    );
}

#[test]
fn spectra_match_scipy_on_representative_meshes() {
    let Some(data) = data_dir() else { return };
    let fx = fixture("spectra/spectra.npz");
    for rel in [
        "FAUST_r/shapes_train/tr_reg_000.off",
        "FAUST_r/shapes_test/tr_reg_080.off",
        "TOSCA_r/off/cat0.off",
        "TOSCA_r/off/centaur1.off",
        "pyFM_examples/cat-00.off",
        "pyFM_examples/lion-00.off",
    ] {
        check_mesh(&data, rel, &fx);
    }
}

#[test]
#[ignore = "every closed mesh (about 180) and the 43k-vertex armadillo: minutes; run with --ignored"]
fn spectra_match_scipy_on_every_closed_mesh() {
    let Some(data) = data_dir() else { return };
    let fx = fixture("spectra/spectra.npz");
    let mut names: Vec<String> = fx
        .keys()
        .filter_map(|k| k.strip_suffix("__evals").map(|s| s.to_string()))
        .collect();
    names.sort();
    for name in names {
        let parts: Vec<&str> = name.split("__").collect();
        let ext = if name.contains("armadillo") {
            "obj"
        } else {
            "off"
        };
        let rel = format!("{}.{ext}", parts.join("/"));
        check_mesh(&data, &rel, &fx);
    }
}
