//! The clean-up pass run before any operator is built.
//!
//! Rules, applied in this order:
//! 1. a face is **degenerate** when two of its indices are equal, or when its area is zero
//!    up to rounding: `‖(q−p)×(r−p)‖ ≤ 4·ε·ℓ²_max` with ε the f64 machine epsilon and
//!    `ℓ_max` its longest edge. Degenerate faces are removed;
//! 2. a face is a **duplicate** when an earlier face has the same three vertices, in any
//!    order or orientation; duplicates are removed (the first one is kept);
//! 3. vertices used by no remaining face are dropped and the others renumbered in their
//!    original order. [`CleanReport::vertex_map`] maps new indices to original ones.
//!
//! NaN/infinite coordinates and out-of-range indices never reach this pass:
//! [`TriMesh::new`] rejects them.

use super::tri_mesh::{cross, norm, sub};
use super::TriMesh;
use crate::error::{Error, Result};
use alloc::vec::Vec;

/// What [`clean`] changed.
#[derive(Clone, Debug, PartialEq)]
pub struct CleanReport {
    /// Faces removed because they were degenerate (zero area or repeated index).
    pub removed_degenerate_faces: usize,
    /// Faces removed because they repeated an earlier face.
    pub removed_duplicate_faces: usize,
    /// Vertices removed because no face used them.
    pub removed_unreferenced_vertices: usize,
    /// For each vertex of the cleaned mesh, its index in the input mesh.
    pub vertex_map: Vec<u32>,
}

impl CleanReport {
    /// Whether the pass changed nothing.
    pub fn is_noop(&self) -> bool {
        self.removed_degenerate_faces == 0
            && self.removed_duplicate_faces == 0
            && self.removed_unreferenced_vertices == 0
    }

    /// For each vertex of the input mesh, its index in the cleaned mesh (`None` if dropped).
    pub fn inverse_map(&self, n_input_vertices: usize) -> Vec<Option<u32>> {
        let mut inv = alloc::vec![None; n_input_vertices];
        for (new, &old) in self.vertex_map.iter().enumerate() {
            inv[old as usize] = Some(new as u32);
        }
        inv
    }
}

/// Whether a triangle is degenerate under rule 1 above.
pub(crate) fn is_degenerate(p: [f64; 3], q: [f64; 3], r: [f64; 3]) -> bool {
    let (a, b, c) = (sub(q, p), sub(r, q), sub(p, r));
    let l2 = [a, b, c]
        .iter()
        .map(|e| e[0] * e[0] + e[1] * e[1] + e[2] * e[2])
        .fold(0.0f64, f64::max);
    let cr = norm(cross(a, sub(r, p)));
    cr.is_nan() || cr <= 4.0 * f64::EPSILON * l2
}

/// Runs the clean-up pass. Fails with [`Error::EmptyMesh`] when no face survives.
pub fn clean(mesh: &TriMesh) -> Result<(TriMesh, CleanReport)> {
    let v = mesh.vertices();
    let mut keep: Vec<[u32; 3]> = Vec::new();
    keep.try_reserve_exact(mesh.n_faces())?;
    let mut degenerate = 0;
    for f in mesh.faces() {
        let [a, b, c] = *f;
        if a == b || b == c || a == c || is_degenerate(v[a as usize], v[b as usize], v[c as usize])
        {
            degenerate += 1;
        } else {
            keep.push(*f);
        }
    }
    // Duplicates: sort (key, position) and keep the first position of each key.
    let mut keyed: Vec<([u32; 3], usize)> = keep
        .iter()
        .enumerate()
        .map(|(i, f)| {
            let mut k = *f;
            k.sort_unstable();
            (k, i)
        })
        .collect();
    keyed.sort_unstable();
    let mut dup = alloc::vec![false; keep.len()];
    for w in 1..keyed.len() {
        if keyed[w].0 == keyed[w - 1].0 {
            dup[keyed[w].1] = true;
        }
    }
    let duplicates = dup.iter().filter(|&&d| d).count();
    let faces: Vec<[u32; 3]> = keep
        .into_iter()
        .zip(dup)
        .filter(|(_, d)| !d)
        .map(|(f, _)| f)
        .collect();
    if faces.is_empty() {
        return Err(Error::EmptyMesh);
    }
    let mut new_index = alloc::vec![u32::MAX; mesh.n_vertices()];
    for f in &faces {
        for &i in f {
            new_index[i as usize] = 0;
        }
    }
    let mut vertex_map = Vec::new();
    let mut vertices = Vec::new();
    for (old, slot) in new_index.iter_mut().enumerate() {
        if *slot == 0 {
            *slot = vertex_map.len() as u32;
            vertex_map.push(old as u32);
            vertices.push(v[old]);
        }
    }
    let faces: Vec<[u32; 3]> = faces
        .iter()
        .map(|f| f.map(|i| new_index[i as usize]))
        .collect();
    let report = CleanReport {
        removed_degenerate_faces: degenerate,
        removed_duplicate_faces: duplicates,
        removed_unreferenced_vertices: mesh.n_vertices() - vertex_map.len(),
        vertex_map,
    };
    Ok((TriMesh::new(vertices, faces)?, report))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn removes_what_it_says() {
        let v = alloc::vec![
            [0.0, 0.0, 0.0],
            [9.0, 9.0, 9.0], // unreferenced
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [2.0, 0.0, 0.0], // collinear with 0 and 2
        ];
        let f = alloc::vec![[0, 2, 3], [3, 2, 0], [0, 2, 4], [0, 0, 3], [2, 3, 0]];
        let (m, r) = clean(&TriMesh::new(v, f).unwrap()).unwrap();
        assert_eq!(m.n_faces(), 1);
        assert_eq!(r.removed_degenerate_faces, 2);
        assert_eq!(r.removed_duplicate_faces, 2);
        assert_eq!(r.removed_unreferenced_vertices, 2);
        assert_eq!(r.vertex_map, alloc::vec![0, 2, 3]);
        assert_eq!(m.faces()[0], [0, 1, 2]);
        let inv = r.inverse_map(5);
        assert_eq!(inv[3], Some(2));
        assert_eq!(inv[1], None);
    }

    #[test]
    fn all_degenerate_is_an_error() {
        let v = alloc::vec![[0.0; 3], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]];
        let m = TriMesh::new(v, alloc::vec![[0, 1, 2]]).unwrap();
        assert_eq!(clean(&m), Err(Error::EmptyMesh));
    }
}
