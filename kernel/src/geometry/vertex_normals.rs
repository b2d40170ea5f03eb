//! Vertex normals as DiffusionNet computes them.
//!
//! Face normal `n_f = c_f / (‖c_f‖ + 1e-6)` with `c_f = (p1 − p0) × (p2 − p0)`
//! (DiffusionNet's `normalize` with `divide_eps = 1e-6`); vertex normal
//! `n_i = Σ_{f ∋ i} n_f / ‖Σ_{f ∋ i} n_f‖`.
//!
//! Where that sum vanishes (an isolated vertex, or faces that cancel), DiffusionNet
//! jitters the vertices by `1e-4 · ‖bbox diagonal‖` and recomputes, then falls back to a
//! random normal. We do the same with our own deterministic generator (seed 777), so the
//! result is reproducible but not bit-identical to NumPy's in that degenerate case.

use crate::mesh::tri_mesh_ops::{cross, norm, sub};
use crate::mesh::TriMesh;
use alloc::vec::Vec;

const FACE_EPS: f64 = 1e-6;

fn accumulate(v: &[[f64; 3]], faces: &[[u32; 3]]) -> Vec<[f64; 3]> {
    let mut acc = alloc::vec![[0.0f64; 3]; v.len()];
    for f in faces {
        let [a, b, c] = f.map(|i| v[i as usize]);
        let cr = cross(sub(b, a), sub(c, a));
        let s = 1.0 / (norm(cr) + FACE_EPS);
        for &i in f {
            for k in 0..3 {
                acc[i as usize][k] += cr[k] * s;
            }
        }
    }
    acc.iter_mut().for_each(|n| {
        let l = norm(*n);
        *n = n.map(|x| x / l);
    });
    acc
}

fn bad(n: &[f64; 3]) -> bool {
    !n.iter().all(|x| x.is_finite())
}

/// A small deterministic generator (splitmix64) for the degenerate-vertex fallback.
pub(crate) struct SplitMix(pub(crate) u64);
impl SplitMix {
    pub(crate) fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Unit vertex normals, `#V × 3` (see the module docs for the degenerate fallback).
pub fn vertex_normals(mesh: &TriMesh) -> Vec<[f64; 3]> {
    let v = mesh.vertices();
    let mut n = accumulate(v, mesh.faces());
    if !n.iter().any(bad) {
        return n;
    }
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in v {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let scale = norm(sub(hi, lo)) * 1e-4;
    let mut rng = SplitMix(777);
    let mut w: Vec<[f64; 3]> = v.to_vec();
    for (i, p) in w.iter_mut().enumerate() {
        if bad(&n[i]) {
            for x in p.iter_mut() {
                *x += (rng.next_f64() - 0.5) * scale;
            }
        }
    }
    let m = accumulate(&w, mesh.faces());
    for i in 0..n.len() {
        if bad(&n[i]) {
            n[i] = m[i];
        }
        if bad(&n[i]) {
            let r = [
                rng.next_f64() - 0.5,
                rng.next_f64() - 0.5,
                rng.next_f64() - 0.5,
            ];
            let l = norm(r);
            n[i] = if l > 0.0 {
                r.map(|x| x / l)
            } else {
                [0.0, 0.0, 1.0]
            };
        }
    }
    n
}
