//! The on-disk cache of per-shape precomputations: the `.npz` of `duofm spectrum`, keyed
//! by a hash of the mesh file's bytes and the settings, so training and evaluation compute
//! each shape's spectra once. Entries are written to a temporary name and renamed, so an
//! interrupted run never leaves a truncated entry behind.

use crate::cmd::precompute_npz;
use duofm_kernel::io::shape_npz::ShapeData;
use std::path::{Path, PathBuf};

/// Bumped whenever the precomputation changes.
const VERSION: &str = "duofm-precompute-1";

/// 64-bit FNV-1a.
fn fnv1a(parts: &[&[u8]]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for p in parts {
        for &b in *p {
            h ^= b as u64;
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
        h ^= 0xff;
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

/// Loads (or computes and stores) the precomputation of `mesh` with `k`/`kq` eigenpairs,
/// normalised to unit area. Returns the data and whether it came from the cache.
pub fn precomputed(
    mesh: &Path,
    cache: &Path,
    k: usize,
    kq: usize,
) -> Result<(ShapeData, bool), String> {
    let bytes = std::fs::read(mesh).map_err(|e| format!("cannot read {}: {e}", mesh.display()))?;
    let settings = format!("{VERSION} k={k} kq={kq} normalize=1");
    let key = fnv1a(&[&bytes, settings.as_bytes()]);
    let stem = mesh.file_stem().and_then(|s| s.to_str()).unwrap_or("shape");
    let entry: PathBuf = cache.join(format!("{stem}-{key:016x}.npz"));
    if let Ok(b) = std::fs::read(&entry) {
        if let Ok(d) = ShapeData::from_npz(&b) {
            return Ok((d, true));
        }
    }
    let (npz, _) = precompute_npz(mesh, true, k, kq)?;
    std::fs::create_dir_all(cache)
        .map_err(|e| format!("cannot create {}: {e}", cache.display()))?;
    let tmp = entry.with_extension(format!("tmp{}", std::process::id()));
    std::fs::write(&tmp, &npz).map_err(|e| format!("cannot write {}: {e}", tmp.display()))?;
    std::fs::rename(&tmp, &entry).map_err(|e| format!("cannot write {}: {e}", entry.display()))?;
    let d = ShapeData::from_npz(&npz).map_err(|e| format!("{}: {e}", mesh.display()))?;
    Ok((d, false))
}
