//! GEMM throughput (GFLOP/s) of every micro-kernel this CPU runs, on the shapes
//! DiffusionNet uses for a 5 000-vertex shape, single-threaded.
//!
//! The `f64` rows are the eigensolver's products (Ritz vectors `V S`, the refinement's
//! Gram blocks `Yᵀ X`) for 128 eigenpairs of the same shape.
//!
//! `cargo bench --bench gemm`

use duofm_kernel::dense::gemm::{gemm_req, gemm_with, GemmScalar, MatMut, MatRef};
use std::time::Instant;

/// A product to time: `(name, m, k, n, A stored row-major m×k?, B stored row-major k×n?)`
/// (otherwise the transpose of a row-major array).
type Shape = (&'static str, usize, usize, usize, bool, bool);

/// Best of 20 for every kernel of `T` this CPU runs, on each shape.
fn time_kernels<T: GemmScalar>(shapes: &[Shape]) {
    let mut work = vec![T::from_f64(0.0); gemm_req()];
    for kern in T::available_kernels() {
        println!("kernel {} ({}×{})", kern.isa, kern.mr, kern.nr);
        for &(name, m, k, n, a_rows, b_rows) in shapes {
            let a: Vec<T> = (0..m * k)
                .map(|i| T::from_f64(((i * 7919) % 1000) as f64 * 1e-3))
                .collect();
            let b: Vec<T> = (0..k * n)
                .map(|i| T::from_f64(((i * 104729) % 1000) as f64 * 1e-3))
                .collect();
            let mut c = vec![T::from_f64(0.0); m * n];
            let am = if a_rows {
                MatRef::row_major(&a, m, k).unwrap()
            } else {
                MatRef::row_major(&a, k, m).unwrap().t()
            };
            let bm = if b_rows {
                MatRef::row_major(&b, k, n).unwrap()
            } else {
                MatRef::row_major(&b, n, k).unwrap().t()
            };
            let mut best = f64::INFINITY;
            for _ in 0..20 {
                let t = Instant::now();
                gemm_with(
                    kern,
                    T::from_f64(1.0),
                    am,
                    bm,
                    T::from_f64(0.0),
                    MatMut::row_major(&mut c, m, n).unwrap(),
                    &mut work,
                )
                .unwrap();
                best = best.min(t.elapsed().as_secs_f64());
            }
            let gf = 2.0 * (m * k * n) as f64 / best / 1e9;
            println!("  {name:<30} {:7.3} ms  {gf:6.1} GFLOP/s", best * 1e3);
        }
    }
}

fn main() {
    time_kernels::<f32>(&[
        ("linear  n×128·128×128ᵀ", 5000, 128, 128, true, false),
        ("mlp0    n×384·384×128ᵀ", 5000, 384, 128, true, false),
        ("gradfeat 2n×128·128×256ᵀ", 10000, 128, 256, true, false),
        ("spectral 128×n·n×128 (Φᵀ)", 128, 5000, 128, false, true),
        ("dW      128×n·n×384 (dYᵀX)", 128, 5000, 384, false, true),
        (
            "Z       n×128·128×256ᵀ (x_d W_catᵀ)",
            5000,
            128,
            256,
            true,
            false,
        ),
        ("dWcat   256×n·n×128 (∂Zᵀ x_d)", 256, 5000, 128, false, true),
        (
            "dZW     n×256·256×128 (∂Z W_cat)",
            5000,
            256,
            128,
            true,
            true,
        ),
    ]);
    time_kernels::<f64>(&[
        ("ritz    128×260·260×n (S V)", 128, 260, 5000, true, true),
        ("gram16  128×n·n×16 (Yᵀ X)", 128, 5000, 16, true, false),
        ("gram128 128×n·n×128 (Yᵀ X)", 128, 5000, 128, true, false),
    ]);
}
