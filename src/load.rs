//! Reading a mesh file and running the kernel's clean-up and normalisation, with errors
//! turned into one-line messages that name the file.

use duofm_kernel::io::{read_mesh, MeshFormat, ReadLimits, ReadMesh};
use duofm_kernel::mesh::{
    clean, normalize_unit_area, topology, CleanReport, Normalization, Topology, TriMesh,
};
use std::path::Path;

/// A mesh as read, then cleaned (and optionally normalised).
pub struct Loaded {
    /// What the file held (triangulated).
    pub read: ReadMesh,
    /// Topology of the mesh as read.
    pub raw_topology: Topology,
    /// The cleaned mesh.
    pub mesh: TriMesh,
    /// What the clean-up changed.
    pub report: CleanReport,
    /// Topology after clean-up.
    pub topology: Topology,
    /// The normalisation applied, if any.
    pub normalization: Option<Normalization>,
}

/// Reads `path` and prepares it ([`prepare`]).
pub fn load(path: &Path, normalize: bool) -> Result<Loaded, String> {
    let name = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read {name}: {e}"))?;
    let fmt = path
        .to_str()
        .and_then(MeshFormat::from_extension)
        .or_else(|| MeshFormat::sniff(&bytes));
    let read =
        read_mesh(&bytes, fmt, &ReadLimits::default()).map_err(|e| format!("{name}: {e}"))?;
    prepare(read, &name, normalize)
}

/// A mesh given as arrays (a host's vertices and triangles, 0-based), prepared as a file
/// would be ([`prepare`]); `name` is used in messages.
pub fn from_arrays(
    vertices: Vec<[f64; 3]>,
    faces: Vec<[u32; 3]>,
    name: &str,
    normalize: bool,
) -> Result<Loaded, String> {
    let source_faces = faces.len();
    let mesh = TriMesh::new(vertices, faces).map_err(|e| format!("{name}: {e}"))?;
    let read = ReadMesh {
        mesh,
        source_faces,
        polygons: 0,
        colors: None,
    };
    prepare(read, name, normalize)
}

/// Topology, clean-up, topology again and (optionally) the unit-area normalisation of a
/// mesh as read; `name` is used in messages.
pub fn prepare(read: ReadMesh, name: &str, normalize: bool) -> Result<Loaded, String> {
    let raw_topology = topology(&read.mesh);
    let (mut mesh, report) = clean(&read.mesh).map_err(|e| format!("{name}: {e}"))?;
    // When clean-up changed nothing, the input's topology serves (a millisecond or more
    // on a 5k-vertex mesh).
    let topo = if mesh == read.mesh {
        raw_topology.clone()
    } else {
        topology(&mesh)
    };
    let normalization = if normalize {
        Some(normalize_unit_area(&mut mesh).map_err(|e| format!("{name}: {e}"))?)
    } else {
        None
    };
    Ok(Loaded {
        read,
        raw_topology,
        mesh,
        report,
        topology: topo,
        normalization,
    })
}
