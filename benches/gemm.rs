//! GEMM throughput (GFLOP/s) of every micro-kernel this CPU runs, on the shapes
//! DiffusionNet uses for a 5 000-vertex shape, single-threaded.
//!
//! The `f64` rows are the eigensolver's products (Ritz vectors `V S`, the refinement's
//! Gram blocks `Yᵀ X`) for 128 eigenpairs of the same shape.
//!
//! `cargo bench --bench gemm`

use duofm_kernel::dense::gemm::{gemm_req, gemm_with, GemmScalar, MatMut, MatRef};
use std::time::Instant;

fn main() {
    let shapes: [(&str, usize, usize, usize, bool); 5] = [
        ("linear  n×128·128×128ᵀ", 5000, 128, 128, true),
        ("mlp0    n×384·384×128ᵀ", 5000, 384, 128, true),
        ("gradfeat 2n×128·128×256ᵀ", 10000, 128, 256, true),
        ("spectral 128×n·n×128 (Φᵀ)", 128, 5000, 128, false),
        ("dW      128×n·n×384 (dYᵀX)", 128, 5000, 384, false),
    ];
    let mut work = vec![0.0f32; gemm_req()];
    for kern in f32::available_kernels() {
        println!("kernel {} ({}×{})", kern.isa, kern.mr, kern.nr);
        for &(name, m, k, n, bt) in &shapes {
            let a: Vec<f32> = (0..m * k)
                .map(|i| ((i * 7919) % 1000) as f32 * 1e-3)
                .collect();
            let b: Vec<f32> = (0..k * n)
                .map(|i| ((i * 104729) % 1000) as f32 * 1e-3)
                .collect();
            let mut c = vec![0.0f32; m * n];
            let am = if bt {
                MatRef::row_major(&a, m, k).unwrap()
            } else {
                MatRef::row_major(&a, k, m).unwrap().t()
            };
            let bm = if bt {
                MatRef::row_major(&b, n, k).unwrap().t()
            } else {
                MatRef::row_major(&b, k, n).unwrap()
            };
            let reps = 20;
            let mut best = f64::INFINITY;
            for _ in 0..reps {
                let t = Instant::now();
                gemm_with(
                    kern,
                    1.0,
                    am,
                    bm,
                    0.0,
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
    let mut work = vec![0.0f64; gemm_req()];
    // (name, m, k, n, A row-major?, B row-major?)
    let shapes64: [(&str, usize, usize, usize, bool, bool); 3] = [
        ("ritz    128×260·260×n (S V)", 128, 260, 5000, true, true),
        ("gram16  128×n·n×16 (Yᵀ X)", 128, 5000, 16, true, false),
        ("gram128 128×n·n×128 (Yᵀ X)", 128, 5000, 128, true, false),
    ];
    for kern in f64::available_kernels() {
        println!("kernel {} ({}×{})", kern.isa, kern.mr, kern.nr);
        for &(name, m, k, n, ar, br) in &shapes64 {
            let a: Vec<f64> = (0..m * k)
                .map(|i| ((i * 7919) % 1000) as f64 * 1e-3)
                .collect();
            let b: Vec<f64> = (0..k * n)
                .map(|i| ((i * 104729) % 1000) as f64 * 1e-3)
                .collect();
            let mut c = vec![0.0f64; m * n];
            let am = if ar {
                MatRef::row_major(&a, m, k).unwrap()
            } else {
                MatRef::row_major(&a, k, m).unwrap().t()
            };
            let bm = if br {
                MatRef::row_major(&b, k, n).unwrap()
            } else {
                MatRef::row_major(&b, n, k).unwrap().t()
            };
            let mut best = f64::INFINITY;
            for _ in 0..20 {
                let t = Instant::now();
                gemm_with(
                    kern,
                    1.0,
                    am,
                    bm,
                    0.0,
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
