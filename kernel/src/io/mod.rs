//! Mesh readers and writers over byte slices, and NumPy containers.
//!
//! Readers take `&[u8]` (so the browser uses the same code as the CLI) and a
//! [`ReadLimits`]; every reader fan-triangulates polygons (`v0 v1 … vk` becomes
//! `(v0, v_i, v_{i+1})`) and returns a [`ReadMesh`]. No allocation is driven by a count
//! from a header alone: capacities are bounded by what the remaining input can hold, and a
//! header announcing more elements than the input can contain is an error.
//!
//! | format | read | write |
//! |---|---|---|
//! | OFF | comments, CRLF, `nv nf ne` header (edge count ignored), polygons, colour columns | yes |
//! | OBJ | `v` (extra colour columns), `f` with `v/vt/vn`, negative indices, polygons | yes, optionally with vertex colours |
//! | PLY | ascii, binary little/big endian, any property order and type, `vertex_indices`/`vertex_index` | binary little endian with vertex colours |
//! | STL | ascii and binary (vertices welded by exact position) | — |
//!
//! Containers: [`npy`]/[`npz`] (NumPy; [`crc32`] is the ZIP checksum) and [`safetensors`]
//! (network weights).

pub mod crc32;
mod lex;
pub mod npy;
pub mod npz;
mod obj;
mod off;
mod ply;
pub mod safetensors;
pub mod shape_npz;
mod stl;

pub use obj::{read_obj, write_obj};
pub use off::{read_off, write_off};
pub use ply::{read_ply, write_ply};
pub use stl::read_stl;

use crate::error::{Error, Result};
use crate::mesh::TriMesh;
use alloc::vec::Vec;

/// Bounds on what a reader may build; inputs that need more fail with
/// [`Error::LimitExceeded`].
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub struct ReadLimits {
    /// Maximum number of vertices.
    pub max_vertices: usize,
    /// Maximum number of triangles (after fan triangulation).
    pub max_faces: usize,
    /// Maximum number of corners of a single polygon.
    pub max_polygon: usize,
}

impl Default for ReadLimits {
    /// 20 million vertices, 40 million triangles, polygons of up to 1024 corners.
    fn default() -> Self {
        ReadLimits {
            max_vertices: 20_000_000,
            max_faces: 40_000_000,
            max_polygon: 1024,
        }
    }
}

/// The mesh formats the kernel reads.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum MeshFormat {
    /// OFF.
    Off,
    /// Wavefront OBJ.
    Obj,
    /// Stanford PLY.
    Ply,
    /// STL.
    Stl,
}

impl MeshFormat {
    /// Guesses the format from a file name's extension (case-insensitive).
    pub fn from_extension(name: &str) -> Option<Self> {
        let ext = name.rsplit('.').next()?;
        let lower = |s: &str| s.eq_ignore_ascii_case(ext);
        if lower("off") {
            Some(MeshFormat::Off)
        } else if lower("obj") {
            Some(MeshFormat::Obj)
        } else if lower("ply") {
            Some(MeshFormat::Ply)
        } else if lower("stl") {
            Some(MeshFormat::Stl)
        } else {
            None
        }
    }

    /// Guesses the format from the first bytes of the content.
    pub fn sniff(bytes: &[u8]) -> Option<Self> {
        let head = &bytes[..bytes.len().min(512)];
        let trimmed = lex::trim_start(head);
        if trimmed.starts_with(b"ply") {
            return Some(MeshFormat::Ply);
        }
        if trimmed.starts_with(b"solid") || stl::looks_binary(bytes) {
            return Some(MeshFormat::Stl);
        }
        // OFF header variants: OFF, COFF, NOFF, CNOFF, STOFF, 4OFF ...
        let first = trimmed
            .split(|c| c.is_ascii_whitespace())
            .next()
            .unwrap_or(b"");
        if first.ends_with(b"OFF") && first.len() <= 6 {
            return Some(MeshFormat::Off);
        }
        for line in head.split(|&c| c == b'\n') {
            let l = lex::trim_start(line);
            if l.starts_with(b"v ") || l.starts_with(b"f ") || l.starts_with(b"vn ") {
                return Some(MeshFormat::Obj);
            }
        }
        None
    }
}

/// A mesh as read from a file: triangulated, indices and coordinates validated, not yet
/// cleaned.
#[derive(Clone, Debug, PartialEq)]
pub struct ReadMesh {
    /// The triangulated mesh.
    pub mesh: TriMesh,
    /// Number of faces in the file (polygons counted once).
    pub source_faces: usize,
    /// Number of those faces that had more than three corners.
    pub polygons: usize,
    /// Per-vertex colours, when the file had them.
    pub colors: Option<Vec<[u8; 3]>>,
}

/// Reads a mesh in the given format, or sniffs the format when `format` is `None`.
pub fn read_mesh(
    bytes: &[u8],
    format: Option<MeshFormat>,
    limits: &ReadLimits,
) -> Result<ReadMesh> {
    let fmt = match format {
        Some(f) => f,
        None => MeshFormat::sniff(bytes).ok_or(Error::UnknownFormat)?,
    };
    match fmt {
        MeshFormat::Off => read_off(bytes, limits),
        MeshFormat::Obj => read_obj(bytes, limits),
        MeshFormat::Ply => read_ply(bytes, limits),
        MeshFormat::Stl => read_stl(bytes, limits),
    }
}

/// Accumulates vertices and fan-triangulated faces under a [`ReadLimits`].
pub(crate) struct MeshBuilder<'l> {
    pub(crate) vertices: Vec<[f64; 3]>,
    pub(crate) faces: Vec<[u32; 3]>,
    pub(crate) source_faces: usize,
    pub(crate) polygons: usize,
    limits: &'l ReadLimits,
}

impl<'l> MeshBuilder<'l> {
    pub(crate) fn new(limits: &'l ReadLimits) -> Self {
        MeshBuilder {
            vertices: Vec::new(),
            faces: Vec::new(),
            source_faces: 0,
            polygons: 0,
            limits,
        }
    }

    /// Reserves room for `nv` vertices and `nf` faces, capped by what `remaining_bytes`
    /// could hold at `min_v`/`min_f` bytes per element.
    pub(crate) fn reserve(
        &mut self,
        nv: usize,
        nf: usize,
        remaining_bytes: usize,
        min_v: usize,
        min_f: usize,
    ) -> Result<()> {
        self.check_counts(nv, nf)?;
        self.vertices
            .try_reserve_exact(nv.min(remaining_bytes / min_v.max(1) + 1))?;
        self.faces
            .try_reserve_exact(nf.min(remaining_bytes / min_f.max(1) + 1))?;
        Ok(())
    }

    pub(crate) fn check_counts(&self, nv: usize, nf: usize) -> Result<()> {
        if nv > self.limits.max_vertices {
            return Err(Error::LimitExceeded {
                what: "vertices",
                limit: self.limits.max_vertices,
                requested: nv,
            });
        }
        if nf > self.limits.max_faces {
            return Err(Error::LimitExceeded {
                what: "faces",
                limit: self.limits.max_faces,
                requested: nf,
            });
        }
        Ok(())
    }

    pub(crate) fn push_vertex(&mut self, p: [f64; 3]) -> Result<()> {
        if self.vertices.len() >= self.limits.max_vertices {
            return Err(Error::LimitExceeded {
                what: "vertices",
                limit: self.limits.max_vertices,
                requested: self.vertices.len() + 1,
            });
        }
        self.vertices.try_reserve(1)?;
        self.vertices.push(p);
        Ok(())
    }

    /// Adds a polygon given as 0-based indices (range-checked later by [`TriMesh::new`],
    /// except that indices must fit in `u32`).
    pub(crate) fn push_polygon(&mut self, idx: &[i64], face_index: usize) -> Result<()> {
        let n = self.vertices.len();
        if idx.len() > self.limits.max_polygon {
            return Err(Error::LimitExceeded {
                what: "polygon corners",
                limit: self.limits.max_polygon,
                requested: idx.len(),
            });
        }
        for &i in idx {
            if i < 0 || i >= n as i64 {
                return Err(Error::IndexOutOfRange {
                    face: face_index,
                    index: i,
                    n_vertices: n,
                });
            }
        }
        self.source_faces += 1;
        if idx.len() > 3 {
            self.polygons += 1;
        }
        let tris = idx.len() - 2;
        if self.faces.len() + tris > self.limits.max_faces {
            return Err(Error::LimitExceeded {
                what: "faces",
                limit: self.limits.max_faces,
                requested: self.faces.len() + tris,
            });
        }
        self.faces.try_reserve(tris)?;
        for k in 1..idx.len() - 1 {
            self.faces
                .push([idx[0] as u32, idx[k] as u32, idx[k + 1] as u32]);
        }
        Ok(())
    }

    pub(crate) fn finish(self, colors: Option<Vec<[u8; 3]>>) -> Result<ReadMesh> {
        Ok(ReadMesh {
            mesh: TriMesh::new(self.vertices, self.faces)?,
            source_faces: self.source_faces,
            polygons: self.polygons,
            colors,
        })
    }
}

#[cfg(test)]
mod tests;
