//! Local polar coordinates of the outgoing edges at every vertex (the tangent-space
//! convention of the Vector Heat Method, Sharp, Soliman & Crane 2019, as in
//! geometry-central and DUO-FM's `Tools/mesh.py`).
//!
//! The faces around vertex `i` are walked counter-clockwise (face `(i, a, b)` turns from
//! edge `i→a` to edge `i→b`). Each maximal walk is a *fan*: closed when it returns to its
//! first edge (an interior vertex), open otherwise (a boundary vertex; the walk then starts
//! at the edge after the boundary gap). Within a fan the corner angles `α` are rescaled to
//! sum to 2π (closed) or π (open), and edge `i→j` gets the angle
//! `θ_ij = offset_i + Σ (scaled corner angles swept from the fan's first edge)`.
//! The first edge of the first fan is vertex `i`'s reference direction.
//!
//! Non-manifold vertices (several fans, or an edge shared by more than two faces) are
//! handled by a documented rule: fans are taken in order of their lowest face index,
//! each starts at angle `offset_i`, and an edge seen in several fans keeps the angle from
//! the first. The result is a consistent (if arbitrary) connection, so the operators
//! built on it stay finite and Hermitian.
//!
//! `offset_i` is zero unless the caller passes per-vertex rotations (used to test that the
//! operators change together under a change of frames).

use crate::mesh::TriMesh;
use alloc::vec::Vec;
use core::f64::consts::PI;

/// Per-vertex sorted neighbour lists with the angle of each outgoing edge.
#[derive(Clone, Debug, PartialEq)]
pub struct PolarCoordinates {
    /// Row pointer: the neighbours of `i` are `neighbors[indptr[i]..indptr[i+1]]`.
    pub indptr: Vec<usize>,
    /// Neighbour vertex indices, increasing within each row.
    pub neighbors: Vec<usize>,
    /// `θ_ij` for each neighbour, in radians.
    pub angles: Vec<f64>,
    /// Sum of the (unscaled) corner angles at each vertex.
    pub angle_sums: Vec<f64>,
    /// Number of fans at each vertex (1 on a manifold mesh).
    pub fans: Vec<u32>,
    /// Whether the first fan of each vertex is open (a boundary vertex).
    pub boundary: Vec<bool>,
}

impl PolarCoordinates {
    /// `θ_ij`, when `j` is a neighbour of `i`.
    pub fn angle(&self, i: usize, j: usize) -> Option<f64> {
        let (a, b) = (self.indptr[i], self.indptr[i + 1]);
        self.neighbors[a..b]
            .binary_search(&j)
            .ok()
            .map(|k| self.angles[a + k])
    }
}

/// Interior angle at `p` of the triangle `(p, q, r)`, as geometry-central computes it.
pub(crate) fn corner_angle(p: [f64; 3], q: [f64; 3], r: [f64; 3]) -> f64 {
    use crate::mesh::tri_mesh_ops::{dot, norm, sub};
    let (u, v) = (sub(q, p), sub(r, p));
    let (nu, nv) = (norm(u), norm(v));
    if !(nu > 0.0 && nv > 0.0) {
        return 0.0;
    }
    libm::acos((dot(u, v) / (nu * nv)).clamp(-1.0, 1.0))
}

#[derive(Copy, Clone)]
struct Corner {
    a: usize,
    b: usize,
    alpha: f64,
    face: usize,
}

/// Computes the polar coordinates of every outgoing edge (see the module docs).
/// `offsets`, when given, adds `offsets[i]` to every angle at vertex `i`.
pub fn polar_coordinates(mesh: &TriMesh, offsets: Option<&[f64]>) -> PolarCoordinates {
    let n = mesh.n_vertices();
    let v = mesh.vertices();
    // Corners grouped by vertex.
    let mut cptr = alloc::vec![0usize; n + 1];
    for f in mesh.faces() {
        for &i in f {
            cptr[i as usize + 1] += 1;
        }
    }
    for i in 0..n {
        cptr[i + 1] += cptr[i];
    }
    let mut next = cptr.clone();
    let mut corners = alloc::vec![Corner { a: 0, b: 0, alpha: 0.0, face: 0 }; cptr[n]];
    for (fi, f) in mesh.faces().iter().enumerate() {
        for c in 0..3 {
            let (i, a, b) = (
                f[c] as usize,
                f[(c + 1) % 3] as usize,
                f[(c + 2) % 3] as usize,
            );
            corners[next[i]] = Corner {
                a,
                b,
                alpha: corner_angle(v[i], v[a], v[b]),
                face: fi,
            };
            next[i] += 1;
        }
    }
    let mut indptr = Vec::with_capacity(n + 1);
    let mut neighbors = Vec::with_capacity(cptr[n] + n);
    let mut angles = Vec::with_capacity(cptr[n] + n);
    let mut angle_sums = Vec::with_capacity(n);
    let mut fans_out = Vec::with_capacity(n);
    let mut boundary = Vec::with_capacity(n);
    indptr.push(0);
    let mut used: Vec<bool> = Vec::new();
    let mut row: Vec<(usize, f64)> = Vec::new();
    let mut fan: Vec<usize> = Vec::new();
    for i in 0..n {
        let cs = &corners[cptr[i]..cptr[i + 1]];
        used.clear();
        used.resize(cs.len(), false);
        row.clear();
        let off = offsets.map(|o| o[i]).unwrap_or(0.0);
        let mut nfans = 0u32;
        let mut first_open = false;
        angle_sums.push(cs.iter().map(|c| c.alpha).sum());
        while used.iter().any(|u| !u) {
            // Start at an unused corner whose first edge ends no unused corner (open fan),
            // else at the unused corner of lowest face index (closed fan).
            let mut start = None;
            for (k, c) in cs.iter().enumerate() {
                if used[k] {
                    continue;
                }
                let preceded = cs
                    .iter()
                    .enumerate()
                    .any(|(m, d)| !used[m] && m != k && d.b == c.a);
                let better = |s: usize| cs[k].face < cs[s].face;
                if !preceded && start.is_none_or(better) {
                    start = Some(k);
                }
            }
            let start = match start {
                Some(s) => s,
                None => (0..cs.len())
                    .filter(|&k| !used[k])
                    .min_by_key(|&k| cs[k].face)
                    .unwrap_or(0),
            };
            fan.clear();
            let mut cur = start;
            loop {
                used[cur] = true;
                fan.push(cur);
                let b = cs[cur].b;
                let nxt = (0..cs.len())
                    .filter(|&m| !used[m] && cs[m].a == b)
                    .min_by_key(|&m| cs[m].face);
                match nxt {
                    Some(m) => cur = m,
                    None => break,
                }
            }
            let closed = cs[*fan.last().unwrap_or(&start)].b == cs[start].a;
            if nfans == 0 {
                first_open = !closed;
            }
            nfans += 1;
            let total: f64 = fan.iter().map(|&k| cs[k].alpha).sum();
            let scale = if total > 0.0 {
                (if closed { 2.0 * PI } else { PI }) / total
            } else {
                0.0
            };
            let mut theta = off;
            let put = |j: usize, t: f64, row: &mut Vec<(usize, f64)>| {
                if !row.iter().any(|e| e.0 == j) {
                    row.push((j, t));
                }
            };
            put(cs[start].a, theta, &mut row);
            for &k in fan.iter() {
                theta += scale * cs[k].alpha;
                put(cs[k].b, theta, &mut row);
            }
        }
        row.sort_unstable_by_key(|e| e.0);
        for &(j, t) in row.iter() {
            neighbors.push(j);
            angles.push(t);
        }
        indptr.push(neighbors.len());
        fans_out.push(nfans);
        boundary.push(first_open);
    }
    PolarCoordinates {
        indptr,
        neighbors,
        angles,
        angle_sums,
        fans: fans_out,
        boundary,
    }
}
