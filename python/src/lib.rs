//! `duofm._duofm`: the extension module behind the `duofm` Python package.
//!
//! Arrays cross the boundary as raw little-endian bytes (`float64` vertices, `int64`
//! faces, `float32`/`uint32` results) that the package's Python layer
//! (`python/duofm/__init__.py`) turns into NumPy and SciPy objects, so the module needs no
//! NumPy C API and one abi3 wheel serves every CPython ≥ 3.9. Every function releases the
//! GIL while it works and turns the library's messages into `duofm.DuofmError`
//! (a `ValueError`).
//!
//! The work is the command line's own code: `duofm::load` (clean-up, normalisation),
//! `duofm::archive` (the `.npz` of `duofm operators` / `duofm spectrum`), and
//! `duofm::matcher` (the pair of `duofm match`).

use duofm::adapt::{adapt_pair, AdaptOptions};
use duofm::load::{from_arrays, Loaded};
use duofm::matcher::{file_to_clean, match_sides_with, prepare_pair, Side};
use duofm::multires::WORKING_VERTICES;
use duofm_kernel::io::{read_mesh as kernel_read_mesh, MeshFormat, ReadLimits};
use duofm_kernel::matching::Refinement;
use duofm_kernel::nn::DiffusionNet;
use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyBytes;
use std::time::Instant;

create_exception!(
    _duofm,
    DuofmError,
    PyValueError,
    "A mesh, model or parameter duofm cannot work with; the message says which and why."
);

/// The library's message as a `DuofmError`.
fn err(msg: String) -> PyErr {
    DuofmError::new_err(msg)
}

/// `float64` vertices (`n × 3`, C order) and `int64` triangles (`m × 3`) as a mesh,
/// cleaned and (optionally) normalised to unit area.
fn mesh_from_bytes(
    vertices: &[u8],
    faces: &[u8],
    name: &str,
    normalize: bool,
) -> Result<Loaded, String> {
    if !vertices.len().is_multiple_of(24) || !faces.len().is_multiple_of(24) {
        return Err(format!(
            "{name}: vertices must be n × 3 float64 and faces m × 3 integers"
        ));
    }
    let v: Vec<[f64; 3]> = vertices
        .chunks_exact(24)
        .map(|c| {
            let x = |i: usize| f64::from_le_bytes(c[8 * i..8 * i + 8].try_into().unwrap());
            [x(0), x(1), x(2)]
        })
        .collect();
    let n = v.len();
    let mut f = Vec::with_capacity(faces.len() / 24);
    for (fi, c) in faces.chunks_exact(24).enumerate() {
        let mut t = [0u32; 3];
        for (i, slot) in t.iter_mut().enumerate() {
            let x = i64::from_le_bytes(c[8 * i..8 * i + 8].try_into().unwrap());
            if x < 0 || x as u64 >= n as u64 {
                return Err(format!(
                    "{name}: face {fi} refers to vertex {x}, but there are {n} vertices"
                ));
            }
            *slot = x as u32;
        }
        f.push(t);
    }
    from_arrays(v, f, name, normalize)
}

/// Reads a mesh file (OFF, OBJ, PLY, STL; the format from the name, else sniffed) as it is
/// (triangulated, not cleaned): `(vertices bytes, faces bytes)` as `float64` and `int64`.
#[pyfunction]
fn read_mesh<'py>(
    py: Python<'py>,
    path: &str,
) -> PyResult<(Bound<'py, PyBytes>, Bound<'py, PyBytes>)> {
    let (v, f) = py
        .detach(|| {
            let bytes = std::fs::read(path).map_err(|e| format!("cannot read {path}: {e}"))?;
            let fmt = MeshFormat::from_extension(path).or_else(|| MeshFormat::sniff(&bytes));
            let m = kernel_read_mesh(&bytes, fmt, &ReadLimits::default())
                .map_err(|e| format!("{path}: {e}"))?
                .mesh;
            let (v, f) = mesh_bytes(&m);
            Ok::<_, String>((v, f))
        })
        .map_err(err)?;
    Ok((PyBytes::new(py, &v), PyBytes::new(py, &f)))
}

/// A mesh's `float64` vertices and `int64` faces as bytes.
fn mesh_bytes(m: &duofm_kernel::mesh::TriMesh) -> (Vec<u8>, Vec<u8>) {
    let v = m
        .vertices()
        .iter()
        .flatten()
        .flat_map(|x| x.to_le_bytes())
        .collect();
    let f = m
        .faces()
        .iter()
        .flatten()
        .flat_map(|&i| (i as i64).to_le_bytes())
        .collect();
    (v, f)
}

/// The bundled default pair of `duofm demo` at an icosphere `level` (`10·4^level + 2`
/// vertices): a five-limbed asymmetric figure and the same figure in another pose, with the
/// same connectivity (so the ground truth is the identity), each as `(vertices, faces)` bytes.
#[pyfunction]
#[pyo3(signature = (level = 4))]
#[allow(clippy::type_complexity)]
fn demo_pair<'py>(
    py: Python<'py>,
    level: u32,
) -> PyResult<(
    (Bound<'py, PyBytes>, Bound<'py, PyBytes>),
    (Bound<'py, PyBytes>, Bound<'py, PyBytes>),
)> {
    if level > 7 {
        return Err(err(format!(
            "demo_pair: level {level} is above 7 (655 362 vertices)"
        )));
    }
    let (a, b) = duofm_kernel::mesh::shapes::demo_pair(level);
    let ((va, fa), (vb, fb)) = (mesh_bytes(&a), mesh_bytes(&b));
    let by = |x: &[u8]| PyBytes::new(py, x);
    Ok(((by(&va), by(&fa)), (by(&vb), by(&fb))))
}

/// The bytes of the `.npz` that `duofm spectrum --k K --kq KQ` writes for the mesh
/// (`normalize`: centred and scaled to unit area, as the command line does by default).
#[pyfunction]
#[pyo3(signature = (vertices, faces, k, kq, normalize, name = "mesh"))]
fn precompute<'py>(
    py: Python<'py>,
    vertices: &[u8],
    faces: &[u8],
    k: usize,
    kq: usize,
    normalize: bool,
    name: &str,
) -> PyResult<Bound<'py, PyBytes>> {
    let bytes = py
        .detach(|| {
            let t0 = Instant::now();
            let l = mesh_from_bytes(vertices, faces, name, normalize)?;
            duofm::archive::precompute_npz(&l, name, k, kq, t0, false).map(|(b, _)| b)
        })
        .map_err(err)?;
    Ok(PyBytes::new(py, &bytes))
}

/// A DiffusionNet feature extractor (the shipped FAUST model or a `.safetensors` file).
#[pyclass(frozen, module = "duofm._duofm")]
struct Model {
    net: DiffusionNet<f32>,
}

#[pymethods]
impl Model {
    /// Loads a `.safetensors` model written by `duofm train`, or the shipped model when
    /// `path` is `None`.
    #[staticmethod]
    #[pyo3(signature = (path = None))]
    fn load(py: Python<'_>, path: Option<std::path::PathBuf>) -> PyResult<Model> {
        py.detach(|| duofm::pipeline::load_model(path.as_deref()))
            .map(|net| Model { net })
            .map_err(err)
    }

    /// Input and output widths `(c_in, c_out)`.
    #[getter]
    fn channels(&self) -> (usize, usize) {
        (self.net.config.c_in, self.net.config.c_out)
    }

    /// Features of a mesh (cleaned, unit area, its spectrum computed), one `float32` row of
    /// `c_out` per vertex of the given arrays: `(bytes, c_out)`.
    #[pyo3(signature = (vertices, faces, name = "mesh"))]
    fn features<'py>(
        &self,
        py: Python<'py>,
        vertices: &[u8],
        faces: &[u8],
        name: &str,
    ) -> PyResult<(Bound<'py, PyBytes>, usize)> {
        let d = self.net.config.c_out;
        let out = py
            .detach(|| {
                let l = mesh_from_bytes(vertices, faces, name, true)?;
                let side = Side::new(l, 0, &self.net, name, 2)?;
                let f = &side.prepared.features;
                let mut out = Vec::with_capacity(4 * d * side.loaded.read.mesh.n_vertices());
                for c in file_to_clean(&side.loaded) {
                    for &x in &f[c * d..(c + 1) * d] {
                        out.extend_from_slice(&(x as f32).to_le_bytes());
                    }
                }
                Ok::<_, String>(out)
            })
            .map_err(err)?;
        Ok((PyBytes::new(py, &out), d))
    }
}

/// Matches mesh A to mesh B as `duofm match` does: one `uint32` vertex of B per vertex of
/// A (as given), the health report as JSON, and the working resolutions.
#[pyfunction]
#[pyo3(signature = (model, a_vertices, a_faces, b_vertices, b_faces, zoomout = true,
                    working_vertices = WORKING_VERTICES, names = ("A".to_string(), "B".to_string()),
                    repair = true, adapt = (0, duofm::adapt::ADAPT_LR, duofm::adapt::ADAPT_SEED)))]
#[allow(clippy::too_many_arguments)]
fn match_pair<'py>(
    py: Python<'py>,
    model: &Model,
    a_vertices: &[u8],
    a_faces: &[u8],
    b_vertices: &[u8],
    b_faces: &[u8],
    zoomout: bool,
    working_vertices: usize,
    names: (String, String),
    repair: bool,
    adapt: (usize, f64, u64),
) -> PyResult<(Bound<'py, PyBytes>, String, (usize, usize))> {
    let net = &model.net;
    let (map, health, working) = py
        .detach(|| {
            let ((mut sa, _), (mut sb, _)) = prepare_pair(
                || mesh_from_bytes(a_vertices, a_faces, &names.0, true),
                || mesh_from_bytes(b_vertices, b_faces, &names.1, true),
                working_vertices,
                net,
                (&names.0, &names.1),
            )?;
            if adapt.0 > 0 {
                let o = AdaptOptions {
                    steps: adapt.0,
                    lr: adapt.1,
                    seed: adapt.2,
                    use_q: true,
                };
                adapt_pair(net, &mut sa.prepared, &mut sb.prepared, &o, &mut |_, _| {})?;
            }
            let r = Refinement { zoomout, repair };
            let m = match_sides_with(&sa, &sb, net.config.c_out, r)?;
            let map: Vec<u8> = m
                .file_map(&sa, &sb)
                .iter()
                .flat_map(|j| j.to_le_bytes())
                .collect();
            let working = (sa.prepared.data.n(), sb.prepared.data.n());
            Ok::<_, String>((map, m.report.to_json(), working))
        })
        .map_err(err)?;
    Ok((PyBytes::new(py, &map), health, working))
}

/// The extension module.
#[pymodule]
fn _duofm(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("DuofmError", m.py().get_type::<DuofmError>())?;
    m.add("WORKING_VERTICES", WORKING_VERTICES)?;
    m.add_function(wrap_pyfunction!(read_mesh, m)?)?;
    m.add_function(wrap_pyfunction!(demo_pair, m)?)?;
    m.add_function(wrap_pyfunction!(precompute, m)?)?;
    m.add_function(wrap_pyfunction!(match_pair, m)?)?;
    m.add_class::<Model>()?;
    Ok(())
}
