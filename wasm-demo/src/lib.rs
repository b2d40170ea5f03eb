//! The duofm kernel compiled for WebAssembly (the in-browser matcher; filled by a later
//! issue). For now it exposes one function so the build pipeline can be exercised.

/// Parses a mesh from bytes and returns its vertex count, or -1 if it cannot be read.
pub fn vertex_count(bytes: &[u8]) -> i64 {
    match duofm_kernel::io::read_mesh(bytes, None, &duofm_kernel::io::ReadLimits::default()) {
        Ok(m) => m.mesh.n_vertices() as i64,
        Err(_) => -1,
    }
}
