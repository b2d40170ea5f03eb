//! `duofm operators MESH --out FILE.npz [--no-normalize] [--k K] [--kq KQ]` and
//! `duofm spectrum` (the same with `--k 128 --kq 20` by default).

use duofm::load::load;
use std::path::Path;
use std::time::Instant;

/// Computes the operators and writes the `.npz` (array names are a contract; see the
/// README).
pub fn operators(
    path: &Path,
    out: &Path,
    normalize: bool,
    k: usize,
    kq: usize,
) -> Result<(), String> {
    let (bytes, summary) = precompute_npz(path, normalize, k, kq)?;
    std::fs::write(out, bytes).map_err(|e| format!("cannot write {}: {e}", out.display()))?;
    eprintln!("duofm: {summary} -> {}", out.display());
    Ok(())
}

/// Reads a mesh and computes its precomputation archive (`duofm::archive`).
pub fn precompute_npz(
    path: &Path,
    normalize: bool,
    k: usize,
    kq: usize,
) -> Result<(Vec<u8>, String), String> {
    let t0 = Instant::now();
    let l = load(path, normalize)?;
    duofm::archive::precompute_npz(&l, &path.display().to_string(), k, kq, t0, true)
}
