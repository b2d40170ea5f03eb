//! A vertex map's health, without ground truth: does it keep orientation, is it onto, is
//! it continuous?
//!
//! For a map `T: V₁ → V₂` between two triangle meshes (both scaled to unit area, as the
//! pipeline leaves them), every source triangle `(a, b, c)` with area `A_t` is sent to the
//! target triangle `(T(a), T(b), T(c))`:
//!
//! - it is **collapsed** when two of its images coincide, or when its image's normal
//!   `n' = (q_b − q_a) × (q_c − q_a)` is orthogonal to the target's surface there;
//! - otherwise it **keeps orientation** when `n' · (N_{T(a)} + N_{T(b)} + N_{T(c)}) > 0`,
//!   `N` being the target's area-weighted vertex normals (the sum of its incident faces'
//!   `(p_j − p_i) × (p_k − p_i)`), and is **reversed** when that product is negative.
//!
//! A map that sends part of the surface to its mirror image (left ↔ right) reverses the
//! triangles of that part, so `mirrored = A_reversed / (A_reversed + A_kept)` estimates the
//! mirrored share of the surface; for an orientation-preserving map it is small (only the
//! noise of a nearest-neighbour map, whose neighbouring vertices may land out of order).
//! The test reads both meshes' windings, as DUO-FM itself does (its features and its
//! complex map follow the normals): it assumes each mesh is consistently oriented. A target
//! file whose faces are all inverted makes the method match the mirror side everywhere,
//! and the report, reading the same windings, cannot tell.
//!
//! Coverage is the target area (lumped vertex areas, a third of each incident triangle)
//! whose vertex is hit by the map; the distortion figures look at the images of the source
//! edges: the median ratio `|q_{T(i)} − q_{T(j)}| / |p_i − p_j|` (≈ 1 for a near-isometry),
//! and the fraction of edges whose image is longer than [`JUMP`] times the target's mean
//! edge length (discontinuities: seams between well-matched and mirrored or misplaced
//! parts).
//!
//! These are the checks a user can run on any pair; how well they separate good maps from
//! flipped ones is measured in BENCHMARKS.md against ground truth.

use crate::error::{Error, Result};
use crate::mesh::tri_mesh_ops::{cross, dot, sub};
use alloc::vec;
use alloc::vec::Vec;

/// An edge whose image is longer than `JUMP · sqrt(area₂)` is a jump (about 7 mean edge
/// lengths of a 5 000-vertex mesh), unless it is shorter than [`EDGES`] edge lengths.
pub const JUMP: f64 = 0.1;

/// An edge's image is never a jump within this many edge lengths (its own, or the target's
/// mean).
pub const EDGES: f64 = 4.0;

/// A map whose reversed triangles cover more than this share of the surface looks
/// mirrored.
pub const MIRRORED_MAX: f64 = 0.25;
/// A map that reaches less than this share of the target's area, times the most it can
/// reach (`min(1, n₁/n₂)`: a source with fewer vertices cannot hit them all), looks
/// collapsed.
pub const COVERAGE_MIN: f64 = 0.35;
/// A map with more than this share of source edges torn apart ([`JUMP`]) looks torn.
pub const JUMPS_MAX: f64 = 0.006;

/// The figures of [`map_health`]; every fraction is in `[0, 1]`.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct MapHealth {
    /// Area share of the source triangles whose image keeps orientation (of all triangles).
    pub orientation_kept: f64,
    /// Area share of the non-collapsed source triangles whose image is reversed: the
    /// estimated mirrored share of the surface.
    pub mirrored: f64,
    /// Area share of the source triangles whose image is collapsed.
    pub collapsed: f64,
    /// Share of the target's area whose vertices the map hits.
    pub coverage: f64,
    /// Median over source edges of the image's length over the edge's length.
    pub stretch_median: f64,
    /// Share of source edges whose image is a jump (see the module docs).
    pub jumps: f64,
}

impl MapHealth {
    /// Whether the map looks mirrored ([`MIRRORED_MAX`]).
    pub fn looks_mirrored(&self) -> bool {
        self.mirrored > MIRRORED_MAX
    }

    /// Whether the map looks collapsed ([`COVERAGE_MIN`]) for a source of `n1` and a target
    /// of `n2` vertices.
    pub fn looks_collapsed(&self, n1: usize, n2: usize) -> bool {
        let reachable = (n1 as f64 / n2.max(1) as f64).min(1.0);
        self.coverage < COVERAGE_MIN * reachable
    }

    /// Whether the map looks torn ([`JUMPS_MAX`]).
    pub fn looks_torn(&self) -> bool {
        self.jumps > JUMPS_MAX
    }

    /// Whether any figure is out of bounds.
    pub fn looks_broken(&self, n1: usize, n2: usize) -> bool {
        self.looks_mirrored() || self.looks_collapsed(n1, n2) || self.looks_torn()
    }
}

/// Area-weighted vertex normals of a mesh: at each vertex the sum of its incident faces'
/// `(p_j − p_i) × (p_k − p_i)` (face indices must be in range).
pub(crate) fn vertex_normals(v: &[[f64; 3]], f: &[[usize; 3]]) -> Vec<[f64; 3]> {
    let mut normal = vec![[0.0f64; 3]; v.len()];
    for face in f {
        let p = face.map(|i| v[i]);
        let nf = cross(sub(p[1], p[0]), sub(p[2], p[0]));
        for &i in face {
            for (x, y) in normal[i].iter_mut().zip(nf) {
                *x += y;
            }
        }
    }
    normal
}

/// The orientation of a source triangle's image `t` (three target vertices at `q`) against
/// the target's vertex normals: `1` kept, `−1` reversed, `0` collapsed (two images coincide,
/// or the image is degenerate or orthogonal to the surface).
pub(crate) fn image_orientation(t: [usize; 3], q: [[f64; 3]; 3], normal: &[[f64; 3]]) -> f64 {
    let n = cross(sub(q[1], q[0]), sub(q[2], q[0]));
    let s = dot(
        n,
        [0, 1, 2].map(|c| normal[t[0]][c] + normal[t[1]][c] + normal[t[2]][c]),
    );
    if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] || s == 0.0 || !s.is_finite() {
        0.0
    } else if s > 0.0 {
        1.0
    } else {
        -1.0
    }
}

fn norm(a: [f64; 3]) -> f64 {
    libm::sqrt(dot(a, a))
}

/// Checks that every face index is below `n`.
fn check_faces(faces: &[[usize; 3]], n: usize, what: &'static str) -> Result<()> {
    if faces.iter().flatten().any(|&i| i >= n) {
        return Err(Error::InvalidParameter { what });
    }
    Ok(())
}

/// The health of the vertex map `t12` (one target vertex per source vertex) from the mesh
/// `(v1, f1)` to the mesh `(v2, f2)`. See the module docs for the definitions.
///
/// Errors: a map of the wrong length, a face or map index out of range, or a mesh without
/// area.
pub fn map_health(
    v1: &[[f64; 3]],
    f1: &[[usize; 3]],
    v2: &[[f64; 3]],
    f2: &[[usize; 3]],
    t12: &[usize],
) -> Result<MapHealth> {
    let (n1, n2) = (v1.len(), v2.len());
    if t12.len() != n1 {
        return Err(Error::ShapeMismatch {
            what: "map length (one target vertex per source vertex)",
            expected: n1,
            got: t12.len(),
        });
    }
    check_faces(f1, n1, "source face index out of range")?;
    check_faces(f2, n2, "target face index out of range")?;
    if t12.iter().any(|&j| j >= n2) {
        return Err(Error::InvalidParameter {
            what: "map index out of range",
        });
    }
    // Target normals and vertex areas.
    let normal = vertex_normals(v2, f2);
    let mut area2 = vec![0.0f64; n2];
    let mut elen2 = 0.0f64;
    for f in f2 {
        let p = f.map(|i| v2[i]);
        let nf = cross(sub(p[1], p[0]), sub(p[2], p[0]));
        let a = 0.5 * norm(nf);
        for (c, &i) in f.iter().enumerate() {
            area2[i] += a / 3.0;
            elen2 += norm(sub(p[(c + 1) % 3], p[c]));
        }
    }
    let total2: f64 = area2.iter().sum();
    if total2.is_nan() || total2 <= 0.0 {
        return Err(Error::Degenerate {
            what: "target mesh has no area",
            index: 0,
        });
    }
    let jump = (JUMP * libm::sqrt(total2)).max(EDGES * elen2 / (3 * f2.len()) as f64);
    let area1: f64 = f1
        .iter()
        .map(|f| {
            let p = f.map(|i| v1[i]);
            0.5 * norm(cross(sub(p[1], p[0]), sub(p[2], p[0])))
        })
        .sum();
    // Source lengths in the target's units.
    let scale = if area1 > 0.0 {
        libm::sqrt(total2 / area1)
    } else {
        1.0
    };
    // Source triangles.
    let (mut kept, mut reversed, mut collapsed) = (0.0f64, 0.0f64, 0.0f64);
    let mut ratios = Vec::with_capacity(3 * f1.len());
    let mut jumps = 0usize;
    for f in f1 {
        let p = f.map(|i| v1[i]);
        let a = 0.5 * norm(cross(sub(p[1], p[0]), sub(p[2], p[0])));
        let t = f.map(|i| t12[i]);
        let q = t.map(|j| v2[j]);
        match image_orientation(t, q, &normal) {
            s if s > 0.0 => kept += a,
            s if s < 0.0 => reversed += a,
            _ => collapsed += a,
        }
        // Each interior edge is seen from both sides: the median and the share are
        // unaffected by counting every edge twice (boundary edges once).
        for c in 0..3 {
            let (i, j) = (c, (c + 1) % 3);
            let l = norm(sub(p[j], p[i]));
            let m = norm(sub(q[j], q[i]));
            if l > 0.0 {
                ratios.push(m / l);
            }
            if m > jump.max(EDGES * scale * l) {
                jumps += 1;
            }
        }
    }
    let total1 = kept + reversed + collapsed;
    if total1.is_nan() || total1 <= 0.0 {
        return Err(Error::Degenerate {
            what: "source mesh has no area",
            index: 0,
        });
    }
    let mut hit = vec![false; n2];
    for &j in t12 {
        hit[j] = true;
    }
    let covered: f64 = area2
        .iter()
        .zip(&hit)
        .filter(|(_, &h)| h)
        .map(|(a, _)| a)
        .sum();
    let stretch_median = if ratios.is_empty() {
        0.0
    } else {
        let mid = ratios.len() / 2;
        *ratios.select_nth_unstable_by(mid, f64::total_cmp).1
    };
    Ok(MapHealth {
        orientation_kept: kept / total1,
        mirrored: if kept + reversed > 0.0 {
            reversed / (kept + reversed)
        } else {
            0.0
        },
        collapsed: collapsed / total1,
        coverage: covered / total2,
        stretch_median,
        jumps: jumps as f64 / (3 * f1.len()) as f64,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit icosphere (162 vertices).
    fn sphere() -> (Vec<[f64; 3]>, Vec<[usize; 3]>) {
        let m = crate::mesh::shapes::icosphere(2);
        (
            m.vertices().to_vec(),
            m.faces().iter().map(|f| f.map(|i| i as usize)).collect(),
        )
    }

    #[test]
    fn identity_keeps_everything_and_a_mirror_reverses_everything() {
        let (v, f) = sphere();
        let id: Vec<usize> = (0..v.len()).collect();
        let h = map_health(&v, &f, &v, &f, &id).unwrap();
        assert_eq!(h.orientation_kept, 1.0);
        assert_eq!((h.mirrored, h.collapsed, h.jumps), (0.0, 0.0, 0.0));
        assert!((h.coverage - 1.0).abs() < 1e-12);
        assert!((h.stretch_median - 1.0).abs() < 1e-12);
        // The mirror x → −x as a map: each vertex goes to its mirror vertex.
        let mir: Vec<usize> = v
            .iter()
            .map(|p| {
                let m = [-p[0], p[1], p[2]];
                (0..v.len())
                    .min_by(|&a, &b| norm(sub(v[a], m)).total_cmp(&norm(sub(v[b], m))))
                    .unwrap()
            })
            .collect();
        let h = map_health(&v, &f, &v, &f, &mir).unwrap();
        assert_eq!(h.mirrored, 1.0, "{h:?}");
        assert_eq!(h.orientation_kept, 0.0);
        assert!((h.coverage - 1.0).abs() < 1e-12);
    }

    #[test]
    fn half_mirrored_and_collapsed_maps() {
        let (v, f) = sphere();
        let n = v.len();
        let mirror_of = |i: usize| {
            let m = [-v[i][0], v[i][1], v[i][2]];
            (0..n)
                .min_by(|&a, &b| norm(sub(v[a], m)).total_cmp(&norm(sub(v[b], m))))
                .unwrap()
        };
        // The half z > 0 mirrored in x (which keeps it in z > 0), the rest kept.
        let half: Vec<usize> = (0..n)
            .map(|i| if v[i][2] > 0.0 { mirror_of(i) } else { i })
            .collect();
        let h = map_health(&v, &f, &v, &f, &half).unwrap();
        assert!((0.3..0.6).contains(&h.mirrored), "{h:?}");
        // Everything to one vertex: all collapsed, one vertex covered.
        let h = map_health(&v, &f, &v, &f, &vec![3; n]).unwrap();
        assert_eq!((h.collapsed, h.orientation_kept), (1.0, 0.0));
        assert!(h.coverage < 0.05, "{h:?}");
        assert_eq!(h.stretch_median, 0.0);
    }

    #[test]
    fn bad_inputs_are_errors() {
        let (v, f) = sphere();
        let id: Vec<usize> = (0..v.len()).collect();
        assert!(map_health(&v, &f, &v, &f, &id[1..]).is_err());
        let mut bad = id.clone();
        bad[0] = v.len();
        assert!(map_health(&v, &f, &v, &f, &bad).is_err());
        let mut ff = f.clone();
        ff[0][1] = v.len();
        assert!(map_health(&v, &ff, &v, &f, &id).is_err());
        assert!(map_health(&v, &f, &v, &[], &id).is_err());
    }
}
