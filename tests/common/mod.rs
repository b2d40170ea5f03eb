//! Helpers shared by the integration tests: locating the benchmark data and the fixtures.
#![allow(dead_code)]

use duofm_kernel::io::npy::NpyArray;
use duofm_kernel::io::npz::read_npz;
use duofm_kernel::io::{read_mesh, MeshFormat, ReadLimits, ReadMesh};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// The data folder: `$DUOFM_DATA`, else `../shared/data` beside the checkout.
///
/// Returns `None` (and says so) when it is missing outside CI; under `CI=true` a missing
/// data folder is a hard failure, as the developers' guide requires.
pub fn data_dir() -> Option<PathBuf> {
    let dir = std::env::var_os("DUOFM_DATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data"));
    if dir.is_dir() {
        return Some(dir);
    }
    let msg = format!(
        "benchmark data not found at {} — set DUOFM_DATA to a folder laid out like \
         shared/data (FAUST_r, TOSCA_r, pyFM_examples, robustness; see shared/data/SOURCES.md \
         for where each file comes from)",
        dir.display()
    );
    if std::env::var("CI").map(|v| v == "true").unwrap_or(false) {
        panic!("{msg}");
    }
    eprintln!("SKIPPED: {msg}");
    None
}

/// Reads a mesh file with the kernel's reader (format from the extension).
pub fn read(path: &Path) -> ReadMesh {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let fmt = MeshFormat::from_extension(path.to_str().unwrap());
    read_mesh(&bytes, fmt, &ReadLimits::default())
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Loads a fixture `.npz` from `tests/fixtures/`.
pub fn fixture(rel: &str) -> HashMap<String, NpyArray> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(rel);
    let bytes = std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    read_npz(&bytes).unwrap().into_iter().collect()
}

/// `max |a − b| / max |b|`.
pub fn rel_err(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    let scale = b.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let d = a
        .iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    if scale == 0.0 {
        d
    } else {
        d / scale
    }
}

/// The probe vectors of `scripts/reference/make_operator_fixtures.py`, row-major `n × 2`.
pub fn probes(v: &[[f64; 3]]) -> Vec<f64> {
    let mut p = Vec::with_capacity(2 * v.len());
    for (i, x) in v.iter().enumerate() {
        p.push(x[0] + 2.0 * x[1] * x[1] - 3.0 * x[0] * x[2] + 0.5);
        let h = (i as u64).wrapping_mul(2654435761) % (1u64 << 32);
        p.push(h as f64 / 4294967296.0 - 0.5);
    }
    p
}

/// Generalized eigenvalues of a complex Hermitian `L` with diagonal mass `m`, by the dense
/// real symmetric embedding `[[A, −B], [B, A]]` of `M^{-1/2} L M^{-1/2}` (each eigenvalue
/// appears twice there; one copy is returned), ascending.
pub fn dense_hermitian_spectrum(
    l: &duofm_kernel::sparse::Csr<duofm_kernel::Complex64>,
    m: &[f64],
) -> Vec<f64> {
    let n = l.nrows();
    let mut a = nalgebra::DMatrix::<f64>::zeros(2 * n, 2 * n);
    for i in 0..n {
        let (cols, vals) = l.row(i);
        for (&j, z) in cols.iter().zip(vals) {
            let s = 1.0 / (m[i] * m[j]).sqrt();
            a[(i, j)] = z.re * s;
            a[(n + i, n + j)] = z.re * s;
            a[(i, n + j)] = -z.im * s;
            a[(n + i, j)] = z.im * s;
        }
    }
    let mut ev: Vec<f64> = nalgebra::SymmetricEigen::new(a)
        .eigenvalues
        .iter()
        .copied()
        .collect();
    ev.sort_by(|x, y| x.partial_cmp(y).unwrap());
    ev.iter().step_by(2).copied().collect()
}
