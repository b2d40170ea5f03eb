//! Timing breakdown of one shape's precomputation: read, operators, LDLᵀ analysis and
//! factorisation, one shift-invert application, the 128 Laplacian eigenpairs and the 20
//! connection-Laplacian eigenpairs, with their accuracy.
//!
//! `cargo bench --bench spectrum -- [MESH] [K] [BLOCK]` (defaults: FAUST_r tr_reg_000,
//! 128, 4). The side-by-side comparison with SciPy is `scripts/bench/spectrum_vs_scipy.py`.

use duofm_kernel::eigen::{accuracy, generalized_smallest, LinOp, ShiftInvert, SpectrumParams};
use duofm_kernel::geometry::ShapeOperators;
use duofm_kernel::io::{read_mesh, MeshFormat, ReadLimits};
use duofm_kernel::mesh::clean;
use duofm_kernel::sparse::LdltSymbolic;
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with("--"))
        .collect();
    let default = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../shared/data/FAUST_r/shapes_train/tr_reg_000.off"
    );
    let path = args.first().cloned().unwrap_or_else(|| default.into());
    let k: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(128);
    let block: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(4);
    let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let t = Instant::now();
    let m = read_mesh(
        &bytes,
        MeshFormat::from_extension(&path),
        &ReadLimits::default(),
    )
    .unwrap()
    .mesh;
    let (m, _) = clean(&m).unwrap();
    println!("read+clean        {:.4} s", t.elapsed().as_secs_f64());
    let t = Instant::now();
    let ops = ShapeOperators::compute(&m).unwrap();
    println!("operators         {:.4} s", t.elapsed().as_secs_f64());
    let l = &ops.laplacian;
    let n = l.nrows();
    let t = Instant::now();
    let sym = LdltSymbolic::new(l).unwrap();
    println!(
        "LDLT symbolic     {:.4} s (nnz(L) = {}, {:.1} per row)",
        t.elapsed().as_secs_f64(),
        sym.nnz_l(),
        sym.nnz_l() as f64 / n as f64
    );
    let t = Instant::now();
    let op = ShiftInvert::new(sym, l, &ops.mass, -1.0, 1e-8).unwrap();
    println!("LDLT numeric      {:.4} s", t.elapsed().as_secs_f64());
    // Refactorisations with the same analysis, real and complex (best of 10: the machine's
    // speed drifts).
    let sym = op.factor().symbolic();
    let best_of = |f: &dyn Fn()| {
        (0..10)
            .map(|_| {
                let t = Instant::now();
                f();
                t.elapsed().as_secs_f64()
            })
            .fold(f64::INFINITY, f64::min)
    };
    let real = best_of(&|| drop(ShiftInvert::new(sym.clone(), l, &ops.mass, -1.0, 1e-8)));
    let cl = &ops.connection_laplacian;
    let complex = best_of(&|| {
        drop(ShiftInvert::new(
            sym.clone(),
            cl,
            &ops.mass_voronoi,
            -1.0,
            1e-8,
        ))
    });
    println!("LDLT refactor     {real:.4} s real, {complex:.4} s complex (best of 10)");
    let mut x = vec![1.0; n * block];
    let mut y = vec![0.0; n * block];
    let mut w = vec![0.0; op.work_len(block)];
    // Best of 7 batches of 20 (the machine's speed drifts).
    let mut best = f64::INFINITY;
    for _ in 0..7 {
        let t = Instant::now();
        for _ in 0..20 {
            op.apply(&x, &mut y, block, &mut w).unwrap();
            x.copy_from_slice(&y);
        }
        best = best.min(t.elapsed().as_secs_f64() / (20 * block) as f64);
    }
    println!("OP apply          {best:.6} s per vector (block {block}, best of 7 × 20)");
    let mut sp = SpectrumParams::diffusionnet(k);
    sp.lanczos.block = block;
    // Best of three, one and two threads interleaved (the machine's speed drifts).
    let mut best = [f64::INFINITY; 2];
    let mut last = None;
    for _ in 0..3 {
        for (slot, threads) in [1usize, 2].into_iter().enumerate() {
            let p = SpectrumParams { threads, ..sp };
            let t = Instant::now();
            let e = generalized_smallest(l, &ops.mass, &p).unwrap();
            best[slot] = best[slot].min(t.elapsed().as_secs_f64());
            last = Some(e);
        }
    }
    let e = last.unwrap();
    let (res, orth) = accuracy(l, 1e-8, &ops.mass, &e);
    println!(
        "{k} real pairs     {:.4} s on 1 thread, {:.4} s on 2 (best of 3; restarts {}, residual {res:.1e}, orthonormality {orth:.1e})",
        best[0], best[1], e.restarts
    );
    let t = Instant::now();
    let c = generalized_smallest(
        &ops.connection_laplacian,
        &ops.mass_voronoi,
        &SpectrumParams::connection(20),
    )
    .unwrap();
    let dt = t.elapsed().as_secs_f64();
    let (res, orth) = accuracy(&ops.connection_laplacian, 0.0, &ops.mass_voronoi, &c);
    println!(
        "20 complex pairs  {dt:.4} s (restarts {}, residual {res:.1e}, orthonormality {orth:.1e})",
        c.restarts
    );
}
