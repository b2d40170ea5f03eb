//! Per-vertex tangent frames `(X, Y, N)` as DiffusionNet's `build_tangent_frames`.
//!
//! Candidate `X₀ = e_x` if `|N·e_x| < 0.9`, else `e_y`; `X = P(X₀) / (‖P(X₀)‖ + 1e-6)` with
//! `P(x) = x − (x·N) N`; `Y = N × X`. The frame is right-handed, so `Y` is `X` turned by
//! +90° about `N`.

use crate::mesh::tri_mesh_ops::{cross, dot, norm};
use alloc::vec::Vec;

/// Frames `#V × 3 × 3`, rows `X`, `Y`, `N`, from unit vertex normals.
pub fn tangent_frames(normals: &[[f64; 3]]) -> Vec<[[f64; 3]; 3]> {
    normals
        .iter()
        .map(|&n| {
            let cand = if libm::fabs(n[0]) < 0.9 {
                [1.0, 0.0, 0.0]
            } else {
                [0.0, 1.0, 0.0]
            };
            let d = dot(cand, n);
            let p = [cand[0] - n[0] * d, cand[1] - n[1] * d, cand[2] - n[2] * d];
            let s = 1.0 / (norm(p) + 1e-6);
            let x = p.map(|c| c * s);
            [x, cross(n, x), n]
        })
        .collect()
}
