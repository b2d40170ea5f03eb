//! `duofm_mesh`: a mesh read from a file or given as arrays, cleaned and normalised as
//! `duofm match` prepares it (`duofm::load`), with accessors for the mesh as read.

use crate::buffers::{
    copy_out, elements, free_handle, handle, input, path as c_path, put_handle, put_required,
};
use crate::error::{guard, guard_free, Error, Result, Status};
use duofm::load::{prepare, Loaded};
use duofm_kernel::io::{read_mesh, MeshFormat, ReadLimits, ReadMesh};
use duofm_kernel::mesh::TriMesh;
use std::ffi::{c_char, c_int};
use std::path::Path;

/// The name a mesh given as arrays has in messages.
pub const ARRAYS_NAME: &str = "the mesh given as arrays";

/// The object behind `duofm_mesh*`: the mesh as read, its clean-up and unit-area
/// normalisation, and the name messages use (the path, or [`ARRAYS_NAME`]).
pub struct Mesh {
    /// The file's path or [`ARRAYS_NAME`].
    pub name: String,
    /// The mesh as read, cleaned and normalised (`loaded.read` is the mesh as read).
    pub loaded: Loaded,
}

impl Mesh {
    /// Reads `path` as `duofm match` does (`duofm::load::load`: the format from the
    /// extension, else sniffed; the default read limits), with the failure classified:
    /// `Io` when the file cannot be read, `Parse` when it is not a mesh, `Mesh` when
    /// nothing usable is left after clean-up.
    pub fn read(path: &Path) -> Result<Mesh> {
        let name = path.display().to_string();
        let bytes = std::fs::read(path)
            .map_err(|e| Error::new(Status::Io, format!("cannot read {name}: {e}")))?;
        let fmt = path
            .to_str()
            .and_then(MeshFormat::from_extension)
            .or_else(|| MeshFormat::sniff(&bytes));
        let read = read_mesh(&bytes, fmt, &ReadLimits::default())
            .map_err(|e| Error::new(Status::Parse, format!("{name}: {e}")))?;
        Mesh::from_read(read, name)
    }

    /// A mesh from vertices and 0-based triangles (`duofm::load::from_arrays`): an index
    /// out of range or a non-finite coordinate is `Invalid`.
    pub fn from_arrays(vertices: Vec<[f64; 3]>, faces: Vec<[u32; 3]>) -> Result<Mesh> {
        let source_faces = faces.len();
        let mesh = TriMesh::new(vertices, faces)
            .map_err(|e| Error::invalid(format!("{ARRAYS_NAME}: {e}")))?;
        let read = ReadMesh {
            mesh,
            source_faces,
            polygons: 0,
            colors: None,
        };
        Mesh::from_read(read, ARRAYS_NAME.to_string())
    }

    /// Cleans and normalises a mesh as read.
    fn from_read(read: ReadMesh, name: String) -> Result<Mesh> {
        let loaded = prepare(read, &name, true).map_err(|e| Error::new(Status::Mesh, e))?;
        Ok(Mesh { name, loaded })
    }

    /// A fresh copy of the clean-up (`normalize`: with the unit-area normalisation), for the
    /// calls that need one of their own (`duofm::matcher::Side` owns its mesh).
    pub fn prepared(&self, normalize: bool) -> Result<Loaded> {
        prepare(self.loaded.read.clone(), &self.name, normalize)
            .map_err(|e| Error::new(Status::Mesh, e))
    }

    /// The mesh as read (triangulated, file order).
    pub fn as_read(&self) -> &TriMesh {
        &self.loaded.read.mesh
    }
}

/// Reads a mesh file (OFF, OBJ, PLY or STL) into a new handle.
///
/// # Safety
/// `path` is NULL or NUL-terminated; `out` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn duofm_mesh_read(path: *const c_char, out: *mut *mut Mesh) -> c_int {
    guard(|| {
        // SAFETY: the caller's contract.
        let p = unsafe { c_path(path, "path") }?;
        // SAFETY: the caller's contract.
        unsafe { put_handle(out, "out", || Mesh::read(&p)) }
    })
}

/// A mesh from `nv` vertices (`3·nv` doubles, x y z per vertex) and `nf` triangles
/// (`3·nf` 0-based indices).
///
/// # Safety
/// `v` holds `3·nv` doubles, `f` holds `3·nf` indices (either may be NULL when its count
/// is 0); `out` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn duofm_mesh_from_arrays(
    v: *const f64,
    nv: usize,
    f: *const u32,
    nf: usize,
    out: *mut *mut Mesh,
) -> c_int {
    guard(|| {
        // SAFETY: the caller's contract.
        let vs = unsafe { input(v, elements::<f64>(nv, 3, "V")?, "V") }?;
        // SAFETY: the caller's contract.
        let fs = unsafe { input(f, elements::<u32>(nf, 3, "F")?, "F") }?;
        let vertices = vs.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
        let faces = fs.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
        // SAFETY: the caller's contract.
        unsafe { put_handle(out, "out", || Mesh::from_arrays(vertices, faces)) }
    })
}

/// Frees a mesh (NULL is accepted).
///
/// # Safety
/// `mesh` is NULL or a live handle, not used afterwards.
#[no_mangle]
pub unsafe extern "C" fn duofm_mesh_free(mesh: *mut Mesh) {
    // SAFETY: the caller's contract.
    guard_free(|| unsafe { free_handle(mesh) })
}

/// The number of vertices of the mesh as read.
///
/// # Safety
/// `mesh` is NULL or a live handle; `n` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn duofm_mesh_vertex_count(mesh: *const Mesh, n: *mut usize) -> c_int {
    guard(|| {
        // SAFETY: the caller's contract.
        let m = unsafe { handle(mesh, "mesh") }?;
        // SAFETY: the caller's contract.
        unsafe { put_required(n, m.as_read().n_vertices(), "n") }
    })
}

/// The number of triangles of the mesh as read (polygons fan-triangulated).
///
/// # Safety
/// `mesh` is NULL or a live handle; `n` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn duofm_mesh_face_count(mesh: *const Mesh, n: *mut usize) -> c_int {
    guard(|| {
        // SAFETY: the caller's contract.
        let m = unsafe { handle(mesh, "mesh") }?;
        // SAFETY: the caller's contract.
        unsafe { put_required(n, m.as_read().n_faces(), "n") }
    })
}

/// Copies the vertices as read (`3·vertex_count` doubles) into `out` of `len` doubles.
///
/// # Safety
/// `mesh` is NULL or a live handle; `out` is NULL or holds `len` doubles.
#[no_mangle]
pub unsafe extern "C" fn duofm_mesh_vertices(
    mesh: *const Mesh,
    out: *mut f64,
    len: usize,
) -> c_int {
    guard(|| {
        // SAFETY: the caller's contract.
        let m = unsafe { handle(mesh, "mesh") }?;
        let flat: Vec<f64> = m.as_read().vertices().iter().flatten().copied().collect();
        // SAFETY: the caller's contract.
        unsafe { copy_out(&flat, out, len, "vertices") }
    })
}

/// Copies the triangles as read (`3·face_count` 0-based indices) into `out` of `len`.
///
/// # Safety
/// `mesh` is NULL or a live handle; `out` is NULL or holds `len` indices.
#[no_mangle]
pub unsafe extern "C" fn duofm_mesh_faces(mesh: *const Mesh, out: *mut u32, len: usize) -> c_int {
    guard(|| {
        // SAFETY: the caller's contract.
        let m = unsafe { handle(mesh, "mesh") }?;
        let flat: Vec<u32> = m.as_read().faces().iter().flatten().copied().collect();
        // SAFETY: the caller's contract.
        unsafe { copy_out(&flat, out, len, "faces") }
    })
}
