//! Operator construction on arbitrary small meshes (degenerate, non-manifold, duplicate
//! and flipped faces included): after clean-up, every operator is finite and the
//! Laplacians are Hermitian, or a clear error comes back.
#![no_main]
use arbitrary::Arbitrary;
use duofm_kernel::geometry::ShapeOperators;
use duofm_kernel::mesh::{clean, TriMesh};
use libfuzzer_sys::fuzz_target;

#[derive(Arbitrary, Debug)]
struct Input {
    verts: Vec<[i16; 3]>,
    faces: Vec<[u8; 3]>,
    scale: u8,
}

fuzz_target!(|inp: Input| {
    if inp.verts.is_empty() || inp.verts.len() > 64 || inp.faces.len() > 128 {
        return;
    }
    let s = 10f64.powi(inp.scale as i32 % 40 - 20);
    let v: Vec<[f64; 3]> = inp.verts.iter().map(|p| p.map(|c| c as f64 * s)).collect();
    let n = v.len() as u32;
    let f: Vec<[u32; 3]> = inp.faces.iter().map(|t| t.map(|i| i as u32 % n)).collect();
    let Ok(m) = TriMesh::new(v, f) else { return };
    let Ok((m, _)) = clean(&m) else { return };
    if let Ok(ops) = ShapeOperators::compute(&m) {
        assert!(ops.laplacian.all_finite() && ops.connection_laplacian.all_finite());
        assert_eq!(ops.laplacian.hermitian_defect(), 0.0);
    }
});
