//! DiffusionNet's vertex gradient operators `gradX`, `gradY` (`build_grad`).
//!
//! For vertex `i` with outgoing edges `i→j` (the off-diagonal pattern of the cotan
//! Laplacian), `e_ij = ((p_j − p_i)·X_i, (p_j − p_i)·Y_i)` (a projection; lengths are not
//! restored). The gradient is the regularised least-squares fit
//! `g_i = (EᵀE + 1e-5·I₂)⁻¹ Eᵀ (f_N − f_i)`, with unit weights. Written as a complex
//! matrix `G = gradX + i·gradY`, row `i` has the coefficients of `f_j` and, on the
//! diagonal, minus their sum. The `1e-5` is absolute (it shrinks gradients by 1–2 % on
//! unit-area 5k-vertex meshes) and is kept for parity.

use crate::sparse::Csr;
use alloc::vec::Vec;
use nalgebra::{Matrix2, Vector2};

/// The absolute Tikhonov term of DiffusionNet's gradient fit.
pub const GRAD_EPS_REG: f64 = 1e-5;

/// Returns `(gradX, gradY)` (each `#V × #V`, the pattern of `laplacian`) from the vertex
/// positions, the frames `(X, Y, N)` and the Laplacian whose pattern gives the edges.
pub fn diffusionnet_gradients(
    vertices: &[[f64; 3]],
    frames: &[[[f64; 3]; 3]],
    laplacian: &Csr<f64>,
) -> (Csr<f64>, Csr<f64>) {
    let n = laplacian.nrows();
    let mut gx = alloc::vec![0.0; laplacian.nnz()];
    let mut gy = alloc::vec![0.0; laplacian.nnz()];
    let mut e: Vec<[f64; 2]> = Vec::new();
    for i in 0..n {
        let (cols, _) = laplacian.row(i);
        let base = laplacian.indptr()[i];
        e.clear();
        let [x, y, _] = frames[i];
        for &j in cols {
            if j != i {
                let d = [
                    vertices[j][0] - vertices[i][0],
                    vertices[j][1] - vertices[i][1],
                    vertices[j][2] - vertices[i][2],
                ];
                e.push([
                    d[0] * x[0] + d[1] * x[1] + d[2] * x[2],
                    d[0] * y[0] + d[1] * y[1] + d[2] * y[2],
                ]);
            }
        }
        // (EᵀE + εI)⁻¹: symmetric positive definite 2×2 (ε > 0), so the inverse exists.
        let mut g = Matrix2::new(GRAD_EPS_REG, 0.0, 0.0, GRAD_EPS_REG);
        for v in &e {
            let ev = Vector2::new(v[0], v[1]);
            g += ev * ev.transpose();
        }
        let inv = g.try_inverse().unwrap_or_else(Matrix2::zeros);
        let (ia, ib, id) = (inv[(0, 0)], inv[(0, 1)], inv[(1, 1)]);
        let mut k = 0;
        let mut sx = 0.0;
        let mut sy = 0.0;
        let mut diag = None;
        for (p, &j) in cols.iter().enumerate() {
            if j == i {
                diag = Some(base + p);
                continue;
            }
            let v = e[k];
            k += 1;
            let cx = ia * v[0] + ib * v[1];
            let cy = ib * v[0] + id * v[1];
            gx[base + p] = cx;
            gy[base + p] = cy;
            sx += cx;
            sy += cy;
        }
        if let Some(q) = diag {
            gx[q] = -sx;
            gy[q] = -sy;
        }
    }
    let mut x = laplacian.clone();
    x.data_mut().copy_from_slice(&gx);
    let mut y = laplacian.clone();
    y.data_mut().copy_from_slice(&gy);
    (x, y)
}
