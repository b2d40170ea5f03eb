//! `duofm cache`: where the precomputation cache of `train` and `eval` is, what it holds,
//! and `--clear` to empty it.

use crate::cache::{entries, resolve};
use std::path::Path;

/// Runs `duofm cache`.
pub fn cache(flag: Option<&Path>, clear: bool) -> Result<(), String> {
    let dir = resolve(flag)?;
    let list = entries(&dir)?;
    let bytes: u64 = list.iter().map(|(_, n)| n).sum();
    let mb = bytes as f64 / 1e6;
    if clear {
        for (p, _) in &list {
            std::fs::remove_file(p).map_err(|e| format!("cannot remove {}: {e}", p.display()))?;
        }
        // The folder itself goes too when nothing else is in it.
        let _ = std::fs::remove_dir(&dir);
        println!(
            "{}: removed {} entries ({mb:.1} MB)",
            dir.display(),
            list.len()
        );
    } else {
        println!("{}: {} entries, {mb:.1} MB", dir.display(), list.len());
    }
    Ok(())
}
