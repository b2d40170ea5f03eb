//! Every mesh reader on arbitrary bytes: a result or an error, never a panic; a mesh that
//! parses is written back as OFF, OBJ and PLY and re-read to the same mesh, and goes
//! through clean-up and topology too.
#![no_main]
use duofm_kernel::io::{
    read_mesh, read_obj, read_off, read_ply, write_obj, write_off, write_ply, MeshFormat,
    ReadLimits,
};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let limits = ReadLimits {
        max_vertices: 100_000,
        max_faces: 200_000,
        max_polygon: 64,
    };
    let fmts = [
        None,
        Some(MeshFormat::Off),
        Some(MeshFormat::Obj),
        Some(MeshFormat::Ply),
        Some(MeshFormat::Stl),
    ];
    // The first byte picks the reader, so each one sees the whole corpus.
    let (sel, body) = match data.split_first() {
        Some((s, b)) => (*s as usize % fmts.len(), b),
        None => (0, data),
    };
    if let Ok(r) = read_mesh(body, fmts[sel], &limits) {
        // Round trip through the writers: the same mesh (coordinates bit for bit, `-0`
        // aside) and, for PLY, the same colours.
        let off = read_off(&write_off(&r.mesh), &limits).expect("re-reading written OFF");
        assert_eq!(off.mesh, r.mesh, "OFF round trip");
        // (An OBJ with neither vertices nor faces is an error by design; other readers
        // accept an empty mesh, e.g. an STL solid without facets.)
        if r.mesh.n_vertices() > 0 {
            let obj = write_obj(&r.mesh, None).unwrap();
            let obj = read_obj(&obj, &limits).expect("re-reading written OBJ");
            assert_eq!(obj.mesh, r.mesh, "OBJ round trip");
        }
        let ply = write_ply(&r.mesh, r.colors.as_deref()).unwrap();
        let ply = read_ply(&ply, &limits).expect("re-reading written PLY");
        assert_eq!(
            (&ply.mesh, &ply.colors),
            (&r.mesh, &r.colors),
            "PLY round trip"
        );
        let _ = duofm_kernel::mesh::topology(&r.mesh);
        if let Ok((m, _)) = duofm_kernel::mesh::clean(&r.mesh) {
            assert!(m.vertices().iter().flatten().all(|x| x.is_finite()));
        }
    }
});
