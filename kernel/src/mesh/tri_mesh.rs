//! The triangle mesh container.
//!
//! `vertices` is `#V × 3` (f64), `faces` is `#F × 3` (0-based `u32` vertex indices, the
//! order of each triple giving the face orientation, counter-clockwise seen from outside).

use crate::error::{Error, Result};
use alloc::vec::Vec;

/// A triangle mesh with validated indices and finite coordinates.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct TriMesh {
    vertices: Vec<[f64; 3]>,
    faces: Vec<[u32; 3]>,
}

impl TriMesh {
    /// Builds a mesh, checking that every coordinate is finite and every index is in range.
    ///
    /// Errors: [`Error::NonFinite`] naming the first bad vertex,
    /// [`Error::IndexOutOfRange`] naming the first bad face, and
    /// [`Error::LimitExceeded`] when there are more than `u32::MAX` vertices.
    pub fn new(vertices: Vec<[f64; 3]>, faces: Vec<[u32; 3]>) -> Result<Self> {
        if vertices.len() > u32::MAX as usize {
            return Err(Error::LimitExceeded {
                what: "vertices",
                limit: u32::MAX as usize,
                requested: vertices.len(),
            });
        }
        if let Some(v) = vertices
            .iter()
            .position(|p| !(p[0].is_finite() && p[1].is_finite() && p[2].is_finite()))
        {
            return Err(Error::NonFinite { vertex: v });
        }
        let n = vertices.len();
        for (fi, f) in faces.iter().enumerate() {
            for &i in f {
                if i as usize >= n {
                    return Err(Error::IndexOutOfRange {
                        face: fi,
                        index: i as i64,
                        n_vertices: n,
                    });
                }
            }
        }
        Ok(TriMesh { vertices, faces })
    }

    /// Vertex positions, `#V × 3`.
    pub fn vertices(&self) -> &[[f64; 3]] {
        &self.vertices
    }
    /// Mutable vertex positions (the caller keeps them finite).
    pub fn vertices_mut(&mut self) -> &mut [[f64; 3]] {
        &mut self.vertices
    }
    /// Triangles, `#F × 3`.
    pub fn faces(&self) -> &[[u32; 3]] {
        &self.faces
    }
    /// Number of vertices.
    pub fn n_vertices(&self) -> usize {
        self.vertices.len()
    }
    /// Number of triangles.
    pub fn n_faces(&self) -> usize {
        self.faces.len()
    }
    /// Splits the mesh into its arrays.
    pub fn into_parts(self) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
        (self.vertices, self.faces)
    }

    /// The three corner positions of face `f`.
    pub fn face_points(&self, f: usize) -> [[f64; 3]; 3] {
        let [a, b, c] = self.faces[f];
        [
            self.vertices[a as usize],
            self.vertices[b as usize],
            self.vertices[c as usize],
        ]
    }

    /// Area of face `f` (half the norm of the edge cross product).
    pub fn face_area(&self, f: usize) -> f64 {
        let [p, q, r] = self.face_points(f);
        0.5 * norm(cross(sub(q, p), sub(r, p)))
    }

    /// Total surface area.
    pub fn area(&self) -> f64 {
        (0..self.faces.len()).map(|f| self.face_area(f)).sum()
    }
}

#[inline]
pub(crate) fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
#[inline]
pub(crate) fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
#[inline]
pub(crate) fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
#[inline]
pub(crate) fn norm(a: [f64; 3]) -> f64 {
    libm::sqrt(dot(a, a))
}
