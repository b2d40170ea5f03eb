//! The on-disk cache of per-shape precomputations: the `.npz` of `duofm spectrum`, keyed
//! by a hash of the mesh file's bytes and the settings, so training and evaluation compute
//! each shape's spectra once. Entries are written to a temporary name and renamed, so an
//! interrupted run never leaves a truncated entry behind.
//!
//! The cache lives in the user's cache directory (`$XDG_CACHE_HOME/duofm`, else
//! `~/.cache/duofm`; `%LOCALAPPDATA%\duofm` on Windows), never in the shapes folder: a
//! user's data folder is not ours to write into, and it may be read-only. A cache that
//! cannot be written is not an error: the run goes on and computes what it needs.

use crate::cmd::precompute_npz;
use duofm_kernel::io::shape_npz::ShapeData;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

/// Bumped whenever the precomputation changes.
const VERSION: &str = "duofm-precompute-1";

/// Set once a warning about an unwritable cache has been printed.
static WARNED: AtomicBool = AtomicBool::new(false);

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

/// The platform's cache directory for duofm, from the environment: `$XDG_CACHE_HOME/duofm`
/// when that variable holds an absolute path (the XDG base-directory rule), else
/// `$HOME/.cache/duofm`, else (Windows) `%LOCALAPPDATA%\duofm`.
pub fn default_dir() -> Result<PathBuf, String> {
    let var = |k: &str| {
        std::env::var_os(k)
            .filter(|v| !v.is_empty())
            .map(PathBuf::from)
    };
    if let Some(x) = var("XDG_CACHE_HOME").filter(|p| p.is_absolute()) {
        return Ok(x.join("duofm"));
    }
    if let Some(h) = var("HOME") {
        return Ok(h.join(".cache").join("duofm"));
    }
    if let Some(l) = var("LOCALAPPDATA") {
        return Ok(l.join("duofm"));
    }
    Err("no cache directory: set XDG_CACHE_HOME or HOME, or pass --cache DIR".into())
}

/// `--cache DIR` if given, else [`default_dir`].
pub fn resolve(flag: Option<&Path>) -> Result<PathBuf, String> {
    match flag {
        Some(p) => Ok(p.to_path_buf()),
        None => default_dir(),
    }
}

/// Prints where the cache is, once per run, on stderr.
pub fn announce(dir: &Path) {
    eprintln!(
        "duofm: precomputation cache: {} (about 11 MB a shape; `duofm cache --clear` empties it)",
        dir.display()
    );
}

/// Whether `name` is the name of a cache entry (`STEM-HASH.npz`) or of an entry being
/// written (`STEM-HASH.tmpPID`), so that clearing never removes anything else.
fn is_entry(name: &str) -> bool {
    let Some((stem, ext)) = name.rsplit_once('.') else {
        return false;
    };
    let Some((_, hash)) = stem.rsplit_once('-') else {
        return false;
    };
    let hex = hash.len() == 16 && hash.bytes().all(|b| b.is_ascii_hexdigit());
    let ext_ok = ext == "npz"
        || ext
            .strip_prefix("tmp")
            .is_some_and(|p| p.bytes().all(|b| b.is_ascii_digit()));
    hex && ext_ok
}

/// The cache's entries under `dir` with their sizes in bytes (none if `dir` is missing).
pub fn entries(dir: &Path) -> Result<Vec<(PathBuf, u64)>, String> {
    let rd = match std::fs::read_dir(dir) {
        Ok(rd) => rd,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(format!("cannot read {}: {e}", dir.display())),
    };
    let mut v = Vec::new();
    for e in rd {
        let e = e.map_err(|e| format!("cannot read {}: {e}", dir.display()))?;
        let name = e.file_name();
        let meta = e
            .metadata()
            .map_err(|er| format!("{}: {er}", e.path().display()))?;
        if meta.is_file() && name.to_str().is_some_and(is_entry) {
            v.push((e.path(), meta.len()));
        }
    }
    v.sort();
    Ok(v)
}

/// Loads (or computes and stores) the precomputation of `mesh` with `k`/`kq` eigenpairs,
/// normalised to unit area. Returns the data and whether it came from the cache. A cache
/// that cannot be written is reported once on stderr and otherwise ignored.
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
    if let Err(e) = store(cache, &entry, &npz) {
        if !WARNED.swap(true, Ordering::Relaxed) {
            eprintln!("\nduofm: warning: {e}; going on without caching");
        }
    }
    let d = ShapeData::from_npz(&npz).map_err(|e| format!("{}: {e}", mesh.display()))?;
    Ok((d, false))
}

/// Writes one entry through a temporary file and a rename.
fn store(cache: &Path, entry: &Path, npz: &[u8]) -> Result<(), String> {
    std::fs::create_dir_all(cache)
        .map_err(|e| format!("cannot create the cache {}: {e}", cache.display()))?;
    let tmp = entry.with_extension(format!("tmp{}", std::process::id()));
    std::fs::write(&tmp, npz).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        format!("cannot write {}: {e}", tmp.display())
    })?;
    std::fs::rename(&tmp, entry).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        format!("cannot write {}: {e}", entry.display())
    })
}

#[cfg(test)]
mod tests {
    use super::is_entry;

    #[test]
    fn only_cache_entries_are_entries() {
        assert!(is_entry("tr_reg_000-0123456789abcdef.npz"));
        assert!(is_entry("a-b-0123456789ABCDEF.tmp1234"));
        assert!(!is_entry("tr_reg_000.npz"));
        assert!(!is_entry("x-0123456789abcdef.off"));
        assert!(!is_entry("x-0123456789abcde.npz"));
        assert!(!is_entry("x-0123456789abcdeg.npz"));
        assert!(!is_entry("x-0123456789abcdef.tmp12a"));
        assert!(!is_entry("notes.txt"));
    }
}
