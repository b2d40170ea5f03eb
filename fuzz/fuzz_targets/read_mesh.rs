//! Every mesh reader on arbitrary bytes: a result or an error, never a panic; a mesh that
//! parses goes through clean-up and topology too.
#![no_main]
use duofm_kernel::io::{read_mesh, MeshFormat, ReadLimits};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let limits = ReadLimits { max_vertices: 100_000, max_faces: 200_000, max_polygon: 64 };
    let fmts = [None, Some(MeshFormat::Off), Some(MeshFormat::Obj), Some(MeshFormat::Ply), Some(MeshFormat::Stl)];
    // The first byte picks the reader, so each one sees the whole corpus.
    let (sel, body) = match data.split_first() {
        Some((s, b)) => (*s as usize % fmts.len(), b),
        None => (0, data),
    };
    if let Ok(r) = read_mesh(body, fmts[sel], &limits) {
        let _ = duofm_kernel::mesh::topology(&r.mesh);
        if let Ok((m, _)) = duofm_kernel::mesh::clean(&r.mesh) {
            assert!(m.vertices().iter().flatten().all(|x| x.is_finite()));
        }
    }
});
