//! `duofm demo-mesh [--out FILE] [--level K]`.

use duofm_kernel::io::{write_obj, write_off, write_ply};
use duofm_kernel::mesh::shapes::demo_blob;
use std::path::Path;

/// Writes the generated demo mesh in the format its extension names.
pub fn demo_mesh(out: &Path, level: u32) -> Result<(), String> {
    let m = demo_blob(level);
    let ext = out
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    let bytes = match ext.as_str() {
        "off" => write_off(&m),
        "obj" => write_obj(&m, None).map_err(|e| e.to_string())?,
        "ply" => write_ply(&m, None).map_err(|e| e.to_string())?,
        _ => {
            return Err(format!(
                "{}: unknown extension (use .off, .obj or .ply)",
                out.display()
            ))
        }
    };
    std::fs::write(out, bytes).map_err(|e| format!("cannot write {}: {e}", out.display()))?;
    eprintln!(
        "duofm: wrote {} ({} vertices, {} faces)",
        out.display(),
        m.n_vertices(),
        m.n_faces()
    );
    Ok(())
}
