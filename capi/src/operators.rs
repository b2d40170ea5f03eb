//! `duofm_shape`: a mesh's operators and spectra, the arrays of the `.npz` that
//! `duofm operators` / `duofm spectrum` write (README, "`duofm operators` output"), copied
//! out into caller buffers: dense arrays row-major, sparse matrices as CSR.

use crate::buffers::{
    copy_out, copy_out_query, elements, free_handle, handle, put, put_handle, too_small,
};
use crate::error::{guard, guard_free, Error, Result};
use crate::mesh::Mesh;
use duofm::load::Loaded;
use duofm_kernel::eigen::{generalized_smallest_with, SpectrumParams};
use duofm_kernel::geometry::ShapeOperators;
use duofm_kernel::mesh::Normalization;
use duofm_kernel::sparse::{Csr, LdltSymbolic};
use duofm_kernel::Complex64;
use std::ffi::c_int;

/// The dense `f64` arrays (`duofm_array` in `duofm.h`; the values are the C enum's).
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Array {
    /// `vertices`, n×3.
    Vertices = 0,
    /// `mass`, n.
    Mass = 1,
    /// `mass_voronoi`, n.
    MassVoronoi = 2,
    /// `frames`, n×3×3.
    Frames = 3,
    /// `normalization_centroid`, 3 (0 without normalisation).
    NormalizationCentroid = 4,
    /// `normalization_scale`, 1 (0 without normalisation).
    NormalizationScale = 5,
    /// `evals`, k.
    Evals = 6,
    /// `evecs`, n×k.
    Evecs = 7,
    /// `cevals`, kq.
    Cevals = 8,
    /// `cevecs`, n×kq complex, as 2·n·kq doubles (re, im).
    Cevecs = 9,
}

impl Array {
    /// The array of a C enum value.
    pub fn from_code(c: c_int) -> Result<Array> {
        use Array::*;
        [
            Vertices,
            Mass,
            MassVoronoi,
            Frames,
            NormalizationCentroid,
            NormalizationScale,
            Evals,
            Evecs,
            Cevals,
            Cevecs,
        ]
        .into_iter()
        .find(|a| *a as c_int == c)
        .ok_or_else(|| Error::invalid(format!("{c} is not a duofm_array")))
    }
}

/// The sparse matrices (`duofm_matrix` in `duofm.h`).
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Matrix {
    /// `L`, real.
    L = 0,
    /// `gradX`, real.
    GradX = 1,
    /// `gradY`, real.
    GradY = 2,
    /// `Lconn`, complex.
    Lconn = 3,
    /// `gradC`, complex.
    GradC = 4,
}

impl Matrix {
    /// The matrix of a C enum value.
    pub fn from_code(c: c_int) -> Result<Matrix> {
        use Matrix::*;
        [L, GradX, GradY, Lconn, GradC]
            .into_iter()
            .find(|m| *m as c_int == c)
            .ok_or_else(|| Error::invalid(format!("{c} is not a duofm_matrix")))
    }
}

/// A CSR matrix of either value type.
enum CsrRef<'a> {
    Real(&'a Csr<f64>),
    Complex(&'a Csr<Complex64>),
}

impl CsrRef<'_> {
    fn dims(&self) -> (usize, usize, usize, bool) {
        match self {
            CsrRef::Real(m) => (m.nrows(), m.ncols(), m.nnz(), false),
            CsrRef::Complex(m) => (m.nrows(), m.ncols(), m.nnz(), true),
        }
    }

    fn indptr(&self) -> &[usize] {
        match self {
            CsrRef::Real(m) => m.indptr(),
            CsrRef::Complex(m) => m.indptr(),
        }
    }

    fn indices(&self) -> &[usize] {
        match self {
            CsrRef::Real(m) => m.indices(),
            CsrRef::Complex(m) => m.indices(),
        }
    }

    /// The values as doubles (complex: re, im interleaved).
    fn data(&self) -> Vec<f64> {
        match self {
            CsrRef::Real(m) => m.data().to_vec(),
            CsrRef::Complex(m) => m.data().iter().flat_map(|z| [z.re, z.im]).collect(),
        }
    }
}

/// The object behind `duofm_shape*`: the cleaned (and normalised) mesh, its operators and
/// its eigenpairs.
pub struct Shape {
    /// The mesh's name (its path, or `mesh::ARRAYS_NAME`), for messages.
    pub name: String,
    /// The cleaned mesh's vertices.
    pub vertices: Vec<[f64; 3]>,
    /// Its triangles.
    pub faces: Vec<[u32; 3]>,
    /// For each cleaned vertex, its index in the input.
    pub vertex_map: Vec<u32>,
    /// The normalisation applied, if any.
    pub normalization: Option<Normalization>,
    /// The operators.
    pub ops: ShapeOperators,
    /// `k` Laplacian eigenvalues.
    pub evals: Vec<f64>,
    /// `n × k` eigenvectors, row-major.
    pub evecs: Vec<f64>,
    /// `kq` connection-Laplacian eigenvalues.
    pub cevals: Vec<f64>,
    /// `n × kq` eigenvectors, row-major.
    pub cevecs: Vec<Complex64>,
}

impl Shape {
    /// The operators of `mesh` and `k` Laplacian and `kq` connection-Laplacian eigenpairs
    /// (each capped at the vertex count), as `duofm spectrum --k k --kq kq` computes them:
    /// one LDLᴴ analysis for both Laplacians, the Laplacian's solver on two threads (the
    /// same bits as one).
    pub fn compute(mesh: &Mesh, k: usize, kq: usize, normalize: bool) -> Result<Shape> {
        let own;
        let l: &Loaded = if normalize {
            &mesh.loaded
        } else {
            own = mesh.prepared(false)?;
            &own
        };
        let name = mesh.name.as_str();
        let at = |e| Error::kernel(e, name);
        let n = l.mesh.n_vertices();
        let ops = ShapeOperators::compute(&l.mesh).map_err(at)?;
        let analysis = if k > 0 || kq > 0 {
            Some(LdltSymbolic::new(&ops.laplacian).map_err(at)?)
        } else {
            None
        };
        let (evals, evecs) = if k > 0 {
            let p = SpectrumParams {
                threads: 2,
                ..SpectrumParams::diffusionnet(k.min(n))
            };
            let e = generalized_smallest_with(&ops.laplacian, &ops.mass, &p, analysis.as_ref())
                .map_err(|e| Error::kernel(e, &format!("{name}: Laplacian spectrum")))?;
            (e.values, e.vectors)
        } else {
            (Vec::new(), Vec::new())
        };
        let (cevals, cevecs) = if kq > 0 {
            let e = generalized_smallest_with(
                &ops.connection_laplacian,
                &ops.mass_voronoi,
                &SpectrumParams::connection(kq.min(n)),
                analysis.as_ref(),
            )
            .map_err(|e| Error::kernel(e, &format!("{name}: connection Laplacian spectrum")))?;
            (e.values, e.vectors)
        } else {
            (Vec::new(), Vec::new())
        };
        Ok(Shape {
            name: name.to_string(),
            vertices: l.mesh.vertices().to_vec(),
            faces: l.mesh.faces().to_vec(),
            vertex_map: l.report.vertex_map.clone(),
            normalization: l.normalization,
            ops,
            evals,
            evecs,
            cevals,
            cevecs,
        })
    }

    /// The vertex count `n`.
    pub fn n(&self) -> usize {
        self.vertices.len()
    }

    /// A dense array, flattened row-major.
    pub fn array(&self, a: Array) -> Vec<f64> {
        let flat3 = |v: &[[f64; 3]]| v.iter().flatten().copied().collect();
        match a {
            Array::Vertices => flat3(&self.vertices),
            Array::Mass => self.ops.mass.clone(),
            Array::MassVoronoi => self.ops.mass_voronoi.clone(),
            Array::Frames => self
                .ops
                .frames
                .iter()
                .flatten()
                .flatten()
                .copied()
                .collect(),
            Array::NormalizationCentroid => self
                .normalization
                .map_or(Vec::new(), |t| t.centroid.to_vec()),
            Array::NormalizationScale => self.normalization.map_or(Vec::new(), |t| vec![t.scale]),
            Array::Evals => self.evals.clone(),
            Array::Evecs => self.evecs.clone(),
            Array::Cevals => self.cevals.clone(),
            Array::Cevecs => self.cevecs.iter().flat_map(|z| [z.re, z.im]).collect(),
        }
    }

    fn matrix(&self, m: Matrix) -> CsrRef<'_> {
        match m {
            Matrix::L => CsrRef::Real(&self.ops.laplacian),
            Matrix::GradX => CsrRef::Real(&self.ops.grad_x),
            Matrix::GradY => CsrRef::Real(&self.ops.grad_y),
            Matrix::Lconn => CsrRef::Complex(&self.ops.connection_laplacian),
            Matrix::GradC => CsrRef::Complex(&self.ops.grad_complex),
        }
    }
}

/// The operators of a mesh (no eigenpairs): `duofm operators`.
///
/// # Safety
/// `mesh` is NULL or a live handle; `out` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn duofm_operators(
    mesh: *const Mesh,
    normalize: c_int,
    out: *mut *mut Shape,
) -> c_int {
    // SAFETY: the caller's contract.
    unsafe { duofm_spectrum(mesh, 0, 0, normalize, out) }
}

/// The operators and `k` + `kq` eigenpairs of a mesh: `duofm spectrum --k k --kq kq`.
///
/// # Safety
/// `mesh` is NULL or a live handle; `out` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn duofm_spectrum(
    mesh: *const Mesh,
    k: usize,
    kq: usize,
    normalize: c_int,
    out: *mut *mut Shape,
) -> c_int {
    guard(|| {
        // SAFETY: the caller's contract.
        let m = unsafe { handle(mesh, "mesh") }?;
        // SAFETY: the caller's contract.
        unsafe { put_handle(out, "out", || Shape::compute(m, k, kq, normalize != 0)) }
    })
}

/// Frees a shape (NULL is accepted).
///
/// # Safety
/// `shape` is NULL or a live handle, not used afterwards.
#[no_mangle]
pub unsafe extern "C" fn duofm_shape_free(shape: *mut Shape) {
    // SAFETY: the caller's contract.
    guard_free(|| unsafe { free_handle(shape) })
}

/// The sizes of a shape: vertices `n`, triangles, eigenpairs `k` and `kq` (each output may
/// be NULL).
///
/// # Safety
/// `shape` is NULL or a live handle; each output is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn duofm_shape_counts(
    shape: *const Shape,
    n_vertices: *mut usize,
    n_faces: *mut usize,
    k: *mut usize,
    kq: *mut usize,
) -> c_int {
    guard(|| {
        // SAFETY: the caller's contract.
        let s = unsafe { handle(shape, "shape") }?;
        // SAFETY: the caller's contract.
        unsafe {
            put(n_vertices, s.n());
            put(n_faces, s.faces.len());
            put(k, s.evals.len());
            put(kq, s.cevals.len());
        }
        Ok(())
    })
}

/// Copies a dense array (`which`: a `duofm_array`) under the size-query convention.
///
/// # Safety
/// `shape` is NULL or a live handle; `out` is NULL or holds `len` doubles; `needed` is
/// NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn duofm_shape_array(
    shape: *const Shape,
    which: c_int,
    out: *mut f64,
    len: usize,
    needed: *mut usize,
) -> c_int {
    guard(|| {
        // SAFETY: the caller's contract.
        let s = unsafe { handle(shape, "shape") }?;
        let a = Array::from_code(which)?;
        // SAFETY: the caller's contract.
        unsafe { copy_out_query(&s.array(a), out, len, needed, "shape array") }
    })
}

/// Copies the cleaned mesh's triangles (`3·n_faces` indices).
///
/// # Safety
/// `shape` is NULL or a live handle; `out` is NULL or holds `len` indices.
#[no_mangle]
pub unsafe extern "C" fn duofm_shape_faces(
    shape: *const Shape,
    out: *mut u32,
    len: usize,
) -> c_int {
    guard(|| {
        // SAFETY: the caller's contract.
        let s = unsafe { handle(shape, "shape") }?;
        let flat: Vec<u32> = s.faces.iter().flatten().copied().collect();
        // SAFETY: the caller's contract.
        unsafe { copy_out(&flat, out, len, "faces") }
    })
}

/// Copies `vertex_map` (`n` indices into the mesh as read).
///
/// # Safety
/// `shape` is NULL or a live handle; `out` is NULL or holds `len` indices.
#[no_mangle]
pub unsafe extern "C" fn duofm_shape_vertex_map(
    shape: *const Shape,
    out: *mut u32,
    len: usize,
) -> c_int {
    guard(|| {
        // SAFETY: the caller's contract.
        let s = unsafe { handle(shape, "shape") }?;
        // SAFETY: the caller's contract.
        unsafe { copy_out(&s.vertex_map, out, len, "vertex_map") }
    })
}

/// The size of a sparse matrix (`which`: a `duofm_matrix`): rows, columns, stored entries
/// and whether its values are complex (each output may be NULL).
///
/// # Safety
/// `shape` is NULL or a live handle; each output is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn duofm_shape_csr_size(
    shape: *const Shape,
    which: c_int,
    nrows: *mut usize,
    ncols: *mut usize,
    nnz: *mut usize,
    is_complex: *mut c_int,
) -> c_int {
    guard(|| {
        // SAFETY: the caller's contract.
        let s = unsafe { handle(shape, "shape") }?;
        let (r, c, z, cplx) = s.matrix(Matrix::from_code(which)?).dims();
        // SAFETY: the caller's contract.
        unsafe {
            put(nrows, r);
            put(ncols, c);
            put(nnz, z);
            put(is_complex, cplx as c_int);
        }
        Ok(())
    })
}

/// Copies a sparse matrix as CSR: `indptr` (`nrows + 1`), `indices` (`nnz`, sorted in each
/// row) and `data` (`nnz` doubles, or `2·nnz` (re, im) for a complex matrix). Every buffer
/// is checked before anything is written.
///
/// # Safety
/// `shape` is NULL or a live handle; each buffer is NULL or holds its length.
#[no_mangle]
pub unsafe extern "C" fn duofm_shape_csr(
    shape: *const Shape,
    which: c_int,
    indptr: *mut i64,
    indptr_len: usize,
    indices: *mut i64,
    indices_len: usize,
    data: *mut f64,
    data_len: usize,
) -> c_int {
    guard(|| {
        // SAFETY: the caller's contract.
        let s = unsafe { handle(shape, "shape") }?;
        let m = s.matrix(Matrix::from_code(which)?);
        let (r, _, z, cplx) = m.dims();
        let nd = elements::<f64>(z, if cplx { 2 } else { 1 }, "data")?;
        let sizes = [
            ("indptr", indptr_len, r + 1, indptr.is_null()),
            ("indices", indices_len, z, indices.is_null()),
            ("data", data_len, nd, data.is_null()),
        ];
        for (what, len, need, null) in sizes {
            if len < need {
                return Err(too_small(what, len, need));
            }
            if null && need > 0 {
                return Err(Error::null(what));
            }
        }
        let ints = |v: &[usize]| v.iter().map(|&x| x as i64).collect::<Vec<i64>>();
        // SAFETY: the caller's contract; the lengths are checked above.
        unsafe {
            copy_out(&ints(m.indptr()), indptr, indptr_len, "indptr")?;
            copy_out(&ints(m.indices()), indices, indices_len, "indices")?;
            copy_out(&m.data(), data, data_len, "data")
        }
    })
}
