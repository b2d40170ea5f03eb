//! The C interface called as C calls it (raw pointers, status codes, caller buffers),
//! checked against the command line's own pipeline (`duofm::matcher`) on the bundled
//! default pair and against the kernel's precomputation, and on bad input.
//!
//! Compiled into the library's test harness (`src/lib.rs`: `#[path]`), since the library
//! has no rlib for an integration test to link; the C example in `examples/match.c` and
//! `scripts/ci/capi.sh` check the built `libduofm.so`/`libduofm.a` themselves.

use crate::error::{guard, Status};
use crate::matching::*;
use crate::mesh::*;
use crate::model::*;
use crate::operators::*;
use crate::{duofm_error_message, duofm_last_error, duofm_status_name};
use duofm::matcher::{match_sides, Side};
use duofm::multires::WORKING_VERTICES;
use duofm::pipeline::load_model;
use duofm_kernel::io::write_off;
use duofm_kernel::mesh::shapes::{demo_blob, demo_pair};
use duofm_kernel::mesh::TriMesh;
use std::ffi::{c_char, c_int, CStr, CString};
use std::path::{Path, PathBuf};
use std::ptr::{null, null_mut};

/// A scratch folder of this test process.
fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("duofm-capi-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// This thread's last message.
fn message() -> String {
    // SAFETY: never NULL, NUL-terminated, valid until the next call.
    unsafe { CStr::from_ptr(duofm_last_error()) }
        .to_string_lossy()
        .into_owned()
}

fn cpath(p: &Path) -> CString {
    CString::new(p.to_str().unwrap()).unwrap()
}

/// `duofm_mesh_read`, with its status.
fn read(p: &Path) -> (c_int, *mut Mesh) {
    let mut m = null_mut();
    // SAFETY: a valid path and out pointer.
    let s = unsafe { duofm_mesh_read(cpath(p).as_ptr(), &mut m) };
    (s, m)
}

/// `duofm_mesh_from_arrays` on a kernel mesh.
fn from_mesh(t: &TriMesh) -> (c_int, *mut Mesh) {
    let v: Vec<f64> = t.vertices().iter().flatten().copied().collect();
    let f: Vec<u32> = t.faces().iter().flatten().copied().collect();
    let mut m = null_mut();
    // SAFETY: arrays of 3·nv and 3·nf elements.
    let s = unsafe {
        duofm_mesh_from_arrays(v.as_ptr(), t.n_vertices(), f.as_ptr(), t.n_faces(), &mut m)
    };
    (s, m)
}

/// Matches two handles with the shipped model and default options; returns the map.
fn match_map(a: *const Mesh, b: *const Mesh) -> (Vec<u32>, *mut Matched) {
    let mut r = null_mut();
    // SAFETY: live handles, NULL model and options.
    let s = unsafe { duofm_match(a, b, null(), null(), &mut r) };
    assert_eq!(s, 0, "{}", message());
    let mut len = 0usize;
    // SAFETY: a live result.
    assert_eq!(unsafe { duofm_match_map_len(r, &mut len) }, 0);
    let mut map = vec![u32::MAX; len];
    // SAFETY: a buffer of `len` indices.
    assert_eq!(unsafe { duofm_match_map(r, map.as_mut_ptr(), len) }, 0);
    (map, r)
}

/// A string through the size query: the length first, then the copy.
fn query_string(f: impl Fn(*mut c_char, usize, *mut usize) -> c_int) -> String {
    let mut needed = 0usize;
    assert_eq!(f(null_mut(), 0, &mut needed), 0, "{}", message());
    let mut buf = vec![1 as c_char; needed];
    assert_eq!(f(buf.as_mut_ptr(), needed, null_mut()), 0);
    assert_eq!(buf[needed - 1], 0, "NUL-terminated");
    // SAFETY: NUL-terminated (checked).
    unsafe { CStr::from_ptr(buf.as_ptr()) }
        .to_string_lossy()
        .into_owned()
}

#[test]
fn default_pair_map_is_the_command_lines() {
    let (a, b) = demo_pair(4);
    let dir = scratch("pair");
    let (pa, pb) = (dir.join("demo_a.off"), dir.join("demo_b.off"));
    std::fs::write(&pa, write_off(&a)).unwrap();
    std::fs::write(&pb, write_off(&b)).unwrap();

    // What `duofm match demo_a.off demo_b.off` computes.
    let net = load_model(None).unwrap();
    let side = |p: &Path| {
        let l = duofm::load::load(p, true).unwrap();
        Side::new(l, WORKING_VERTICES, &net, &p.display().to_string(), 2).unwrap()
    };
    let (sa, sb) = (side(&pa), side(&pb));
    let m = match_sides(&sa, &sb, net.config.c_out, false).unwrap();
    let want = m.file_map(&sa, &sb);
    assert_eq!(want.len(), 2562);

    // The same files through the C interface.
    let ((s1, ma), (s2, mb)) = (read(&pa), read(&pb));
    assert_eq!((s1, s2), (0, 0), "{}", message());
    let (got, r) = match_map(ma, mb);
    assert_eq!(got, want, "duofm_match's map differs from duofm match's");
    let json = query_string(|b, l, n| unsafe { duofm_match_health_json(r, b, l, n) });
    assert_eq!(json, m.report.to_json());
    let summary = query_string(|b, l, n| unsafe { duofm_match_summary(r, b, l, n) });
    assert_eq!(summary, m.report.summary());
    let mut h = Health::default();
    // SAFETY: a live result and a writable struct.
    assert_eq!(unsafe { duofm_match_health(r, &mut h) }, 0);
    assert_eq!(h.orientation_kept, m.report.health.orientation_kept);
    assert_eq!(h.mirrored, m.report.health.mirrored);
    assert_eq!(h.coverage, m.report.health.coverage);
    assert_eq!(h.flagged, (!m.report.ok()) as c_int);
    assert_eq!(h.n_warnings, m.report.warnings.len());
    assert_eq!(message(), "", "no message after a success");

    // The pair given as arrays: the same map (the files hold the same numbers).
    let ((s3, xa), (s4, xb)) = (from_mesh(&a), from_mesh(&b));
    assert_eq!((s3, s4), (0, 0), "{}", message());
    let (got2, r2) = match_map(xa, xb);
    assert_eq!(got2, want, "arrays: the map differs from duofm match's");

    // SAFETY: live handles, freed once.
    unsafe {
        duofm_match_free(r);
        duofm_match_free(r2);
        for m in [ma, mb, xa, xb] {
            duofm_mesh_free(m);
        }
    }
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn spectrum_and_features_are_the_kernels() {
    let blob = demo_blob(2);
    let (s, mesh) = from_mesh(&blob);
    assert_eq!(s, 0, "{}", message());
    let mut shape = null_mut();
    // SAFETY: a live mesh and a writable out pointer.
    assert_eq!(
        unsafe { duofm_spectrum(mesh, 128, 20, 1, &mut shape) },
        0,
        "{}",
        message()
    );
    let (mut n, mut nf, mut k, mut kq) = (0, 0, 0, 0);
    // SAFETY: a live shape and writable counts.
    assert_eq!(
        unsafe { duofm_shape_counts(shape, &mut n, &mut nf, &mut k, &mut kq) },
        0
    );
    assert_eq!((n, nf, k, kq), (162, 320, 128, 20));

    // The kernel's whole precomputation of the same cleaned, unit-area mesh.
    let l = duofm::load::from_arrays(
        blob.vertices().to_vec(),
        blob.faces().to_vec(),
        "blob",
        true,
    )
    .unwrap();
    let d = duofm_kernel::precompute::precompute(&l.mesh, 128, 20).unwrap();
    let array = |which: Array| {
        let mut needed = 0;
        // SAFETY: a size query.
        let q = unsafe { duofm_shape_array(shape, which as c_int, null_mut(), 0, &mut needed) };
        assert_eq!(q, 0);
        let mut v = vec![f64::NAN; needed];
        // SAFETY: a buffer of `needed` doubles.
        let s =
            unsafe { duofm_shape_array(shape, which as c_int, v.as_mut_ptr(), needed, null_mut()) };
        assert_eq!(s, 0);
        v
    };
    let flat: Vec<f64> = d.vertices.iter().flatten().copied().collect();
    assert_eq!(array(Array::Vertices), flat);
    assert_eq!(array(Array::Mass), d.mass);
    assert_eq!(array(Array::MassVoronoi), d.mass_voronoi);
    assert_eq!(array(Array::Evals), d.evals);
    assert_eq!(array(Array::Evecs), d.evecs);
    assert_eq!(array(Array::Cevals), d.cevals);
    let cv: Vec<f64> = d.cevecs.iter().flat_map(|z| [z.re, z.im]).collect();
    assert_eq!(array(Array::Cevecs), cv);
    assert_eq!(array(Array::Frames).len(), 9 * n);
    assert_eq!(array(Array::NormalizationScale).len(), 1);

    // gradX as CSR, against the kernel's.
    let (mut r, mut c, mut nnz, mut cplx) = (0, 0, 0, -1);
    let gx = Matrix::GradX as c_int;
    // SAFETY: a live shape and writable outputs.
    assert_eq!(
        unsafe { duofm_shape_csr_size(shape, gx, &mut r, &mut c, &mut nnz, &mut cplx) },
        0
    );
    assert_eq!((r, c, nnz, cplx), (n, n, d.grad_x.nnz(), 0));
    let (mut ip, mut ix, mut dv) = (vec![0i64; r + 1], vec![0i64; nnz], vec![0f64; nnz]);
    // SAFETY: buffers of the sizes given.
    let s = unsafe {
        duofm_shape_csr(
            shape,
            gx,
            ip.as_mut_ptr(),
            r + 1,
            ix.as_mut_ptr(),
            nnz,
            dv.as_mut_ptr(),
            nnz,
        )
    };
    assert_eq!(s, 0, "{}", message());
    assert!(ip
        .iter()
        .zip(d.grad_x.indptr())
        .all(|(&a, &b)| a as usize == b));
    assert!(ix
        .iter()
        .zip(d.grad_x.indices())
        .all(|(&a, &b)| a as usize == b));
    assert_eq!(dv, d.grad_x.data());
    // gradC is complex: 2·nnz doubles, one short is too small and writes nothing.
    let gc = Matrix::GradC as c_int;
    // SAFETY: as above.
    unsafe { duofm_shape_csr_size(shape, gc, &mut r, &mut c, &mut nnz, &mut cplx) };
    assert_eq!(cplx, 1);
    let (mut ip, mut ix, mut dv) = (vec![-7i64; r + 1], vec![0i64; nnz], vec![0f64; 2 * nnz - 1]);
    // SAFETY: buffers of the sizes given.
    let s = unsafe {
        duofm_shape_csr(
            shape,
            gc,
            ip.as_mut_ptr(),
            r + 1,
            ix.as_mut_ptr(),
            nnz,
            dv.as_mut_ptr(),
            dv.len(),
        )
    };
    assert_eq!(s, Status::BufferTooSmall as c_int);
    assert!(ip.iter().all(|&x| x == -7), "nothing written");
    assert!(message().contains("data"), "{}", message());

    // Features: the network's output as matching computes it.
    let net = load_model(None).unwrap();
    let want = duofm_kernel::matching::prepare(&net, d, 2)
        .unwrap()
        .features;
    let mut needed = 0;
    // SAFETY: a size query, then a buffer of `needed` floats.
    let q = unsafe { duofm_features(null(), shape, null_mut(), 0, &mut needed) };
    assert_eq!((q, needed), (0, n * net.config.c_out));
    let mut f = vec![0f32; needed];
    // SAFETY: as above.
    let s = unsafe { duofm_features(null(), shape, f.as_mut_ptr(), needed, null_mut()) };
    assert_eq!(s, 0, "{}", message());
    assert!(f.iter().zip(&want).all(|(&a, &b)| a as f64 == b));

    // Operators only: no eigenpairs, so no features.
    let mut ops = null_mut();
    // SAFETY: a live mesh.
    assert_eq!(unsafe { duofm_operators(mesh, 0, &mut ops) }, 0);
    // SAFETY: a live shape.
    let s = unsafe { duofm_features(null(), ops, f.as_mut_ptr(), f.len(), null_mut()) };
    assert_eq!(s, Status::Mesh as c_int);
    assert!(message().contains("no eigenpairs"), "{}", message());
    // SAFETY: a live shape (not normalised: no normalisation arrays).
    let s = unsafe {
        duofm_shape_array(
            ops,
            Array::NormalizationScale as c_int,
            null_mut(),
            0,
            &mut needed,
        )
    };
    assert_eq!((s, needed), (0, 0));
    // SAFETY: a live shape; 99 is no duofm_array.
    let s = unsafe { duofm_shape_array(ops, 99, null_mut(), 0, &mut needed) };
    assert_eq!(s, Status::Invalid as c_int);
    // SAFETY: live handles, freed once.
    unsafe {
        duofm_shape_free(ops);
        duofm_shape_free(shape);
        duofm_mesh_free(mesh);
    }
}

#[test]
fn bad_files_give_their_codes_and_messages() {
    let dir = scratch("bad");
    let cases: [(&str, &[u8], Status, &str); 5] = [
        (
            "garbage.off",
            b"\x00\x01 this is not a mesh \xff",
            Status::Parse,
            "OFF parse error",
        ),
        (
            "garbage.bin",
            b"neither a header nor a mesh",
            Status::Parse,
            "unknown mesh format",
        ),
        ("empty.off", b"", Status::Parse, "OFF parse error"),
        (
            "index.off",
            b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n",
            Status::Parse,
            "index",
        ),
        (
            "nofaces.off",
            b"OFF\n3 0 0\n0 0 0\n1 0 0\n0 1 0\n",
            Status::Mesh,
            "nofaces.off",
        ),
    ];
    for (name, bytes, status, text) in cases {
        let p = dir.join(name);
        std::fs::write(&p, bytes).unwrap();
        let (s, m) = read(&p);
        assert_eq!(Status::from_code(s), Some(status), "{name}: {}", message());
        assert!(m.is_null(), "{name}: no handle on failure");
        let msg = message();
        assert!(msg.contains(name) && msg.contains(text), "{name}: {msg}");
    }
    let (s, m) = read(&dir.join("missing.off"));
    assert_eq!((s, m.is_null()), (Status::Io as c_int, true));
    assert!(message().starts_with("cannot read"), "{}", message());
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn bad_arguments_give_their_codes_and_messages() {
    let mut m = null_mut();
    // SAFETY: NULL path and NULL out are what is checked.
    assert_eq!(
        unsafe { duofm_mesh_read(null(), &mut m) },
        Status::Null as c_int
    );
    assert_eq!(message(), "path is NULL");
    let p = CString::new("x.off").unwrap();
    // SAFETY: as above.
    assert_eq!(
        unsafe { duofm_mesh_read(p.as_ptr(), null_mut()) },
        Status::Null as c_int
    );
    assert_eq!(message(), "out is NULL");

    // An out-of-range index in arrays is DUOFM_ERR_INVALID, naming the face.
    let v = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0];
    let f = [0u32, 1, 3];
    // SAFETY: 3 vertices, 1 face.
    let s = unsafe { duofm_mesh_from_arrays(v.as_ptr(), 3, f.as_ptr(), 1, &mut m) };
    assert_eq!((s, m.is_null()), (Status::Invalid as c_int, true));
    assert!(message().contains("face 0"), "{}", message());
    // SAFETY: a NULL vertex array with a nonzero count.
    let s = unsafe { duofm_mesh_from_arrays(null(), 3, f.as_ptr(), 1, &mut m) };
    assert_eq!(
        (s, message().as_str()),
        (Status::Null as c_int, "V is NULL")
    );
    // SAFETY: counts whose sizes overflow are refused before any read.
    let s = unsafe { duofm_mesh_from_arrays(v.as_ptr(), usize::MAX / 2, f.as_ptr(), 1, &mut m) };
    assert_eq!(s, Status::Invalid as c_int);

    // A good tetrahedron: buffers too small, the size query, matching too small a mesh.
    let v = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
    let f = [0u32, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3];
    // SAFETY: 4 vertices, 4 faces.
    let s = unsafe { duofm_mesh_from_arrays(v.as_ptr(), 4, f.as_ptr(), 4, &mut m) };
    assert_eq!(s, 0, "{}", message());
    let mut out = [0f64; 11];
    // SAFETY: a buffer of 11 doubles, one short.
    let s = unsafe { duofm_mesh_vertices(m, out.as_mut_ptr(), out.len()) };
    assert_eq!(s, Status::BufferTooSmall as c_int);
    assert!(message().contains("12 are needed"), "{}", message());
    assert!(out.iter().all(|&x| x == 0.0), "nothing written");
    let mut out = [0f64; 12];
    // SAFETY: a buffer of 12.
    assert_eq!(unsafe { duofm_mesh_vertices(m, out.as_mut_ptr(), 12) }, 0);
    assert_eq!(out, v);
    let mut fo = [0u32; 12];
    // SAFETY: a buffer of 12; then NULL with a length.
    assert_eq!(unsafe { duofm_mesh_faces(m, fo.as_mut_ptr(), 12) }, 0);
    assert_eq!(fo, f);
    assert_eq!(
        unsafe { duofm_mesh_faces(m, null_mut(), 12) },
        Status::Null as c_int
    );
    let mut r = null_mut();
    // SAFETY: live meshes, NULL model and options.
    let s = unsafe { duofm_match(m, m, null(), null(), &mut r) };
    assert_eq!((s, r.is_null()), (Status::Mesh as c_int, true));
    assert!(message().contains("at least 50"), "{}", message());
    let o = MatchOptions {
        zoomout: 0,
        working_vertices: 10,
    };
    // SAFETY: as above, with options.
    let s = unsafe { duofm_match(m, m, null(), &o, &mut r) };
    assert_eq!(s, Status::Invalid as c_int);
    assert!(
        message().starts_with("working_vertices is 10"),
        "{}",
        message()
    );
    // SAFETY: NULL meshes.
    let s = unsafe { duofm_match(null(), m, null(), null(), &mut r) };
    assert_eq!(
        (s, message().as_str()),
        (Status::Null as c_int, "a is NULL")
    );

    // The message copied out: the size query, then too small a buffer.
    let mut needed = 0;
    // SAFETY: a size query.
    assert_eq!(
        unsafe { duofm_error_message(null_mut(), 0, &mut needed) },
        0
    );
    assert_eq!(needed, "a is NULL".len() + 1);
    let mut buf = [0 as c_char; 4];
    // SAFETY: a 4-byte buffer.
    let s = unsafe { duofm_error_message(buf.as_mut_ptr(), 4, &mut needed) };
    assert_eq!(s, Status::BufferTooSmall as c_int);
    assert_eq!(
        message(),
        "a is NULL",
        "duofm_error_message keeps the message"
    );

    // Models: a missing file, bytes that are not safetensors.
    let mut model = null_mut();
    let missing = CString::new("/nonexistent/model.safetensors").unwrap();
    // SAFETY: a path and an out pointer.
    assert_eq!(
        unsafe { duofm_model_load(missing.as_ptr(), &mut model) },
        Status::Io as c_int
    );
    let junk = b"not a model";
    // SAFETY: 11 bytes.
    let s = unsafe { duofm_model_from_memory(junk.as_ptr(), junk.len(), &mut model) };
    assert_eq!((s, model.is_null()), (Status::Model as c_int, true));
    // SAFETY: the shipped model.
    assert_eq!(unsafe { duofm_model_load(null(), &mut model) }, 0);
    let (mut ci, mut co) = (0, 0);
    // SAFETY: a live model.
    assert_eq!(unsafe { duofm_model_channels(model, &mut ci, &mut co) }, 0);
    assert_eq!((ci, co), (128, 128));

    // SAFETY: live handles freed once; NULL is accepted.
    unsafe {
        duofm_model_free(model);
        duofm_mesh_free(m);
        duofm_mesh_free(null_mut());
        duofm_shape_free(null_mut());
        duofm_model_free(null_mut());
        duofm_match_free(null_mut());
    }
}

/// The header's thread-safety promise: every handle may be shared between threads.
#[test]
fn handles_are_send_and_sync() {
    fn shared<T: Send + Sync>() {}
    shared::<Mesh>();
    shared::<Shape>();
    shared::<Model>();
    shared::<Matched>();
}

#[test]
fn panics_become_a_status_and_names_are_static() {
    let s = guard(|| panic!("boom"));
    assert_eq!(s, Status::Panic as c_int);
    assert!(message().contains("boom"), "{}", message());
    for st in Status::ALL {
        // SAFETY: a static string.
        let name = unsafe { CStr::from_ptr(duofm_status_name(st as c_int)) };
        assert_eq!(name.to_bytes_with_nul(), st.name());
    }
    // SAFETY: as above.
    let unknown = unsafe { CStr::from_ptr(duofm_status_name(12345)) };
    assert_eq!(unknown.to_str().unwrap(), "DUOFM_ERR_UNKNOWN");
    let mut o = MatchOptions {
        zoomout: 7,
        working_vertices: 0,
    };
    // SAFETY: a writable struct.
    assert_eq!(unsafe { duofm_match_options_init(&mut o) }, 0);
    assert_eq!(o, MatchOptions::default());
    assert_eq!((o.zoomout, o.working_vertices), (1, 5000));
}
