//! Timing breakdown of a shape's precomputation (operators, LDLᵀ, Lanczos).
//! `cargo bench --bench spectrum -- MESH [K] [BLOCK] [NCV]`
use duofm_kernel::eigen::{
    generalized_smallest, lanczos_largest, lanczos_req, LanczosParams, LinOp, ShiftInvert,
    SpectrumParams,
};
use duofm_kernel::geometry::ShapeOperators;
use duofm_kernel::io::{read_mesh, MeshFormat, ReadLimits};
use duofm_kernel::mesh::clean;
use duofm_kernel::sparse::LdltSymbolic;
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().filter(|a| a != "--bench").collect();
    let path = args
        .get(1)
        .cloned()
        .unwrap_or_else(|| "../shared/data/FAUST_r/shapes_train/tr_reg_000.off".into());
    let k: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(128);
    let block: usize = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(4);
    let ncv: usize = args.get(4).and_then(|s| s.parse().ok()).unwrap_or(0);
    let bytes = std::fs::read(&path).unwrap();
    let t = Instant::now();
    let m = read_mesh(
        &bytes,
        MeshFormat::from_extension(&path),
        &ReadLimits::default(),
    )
    .unwrap()
    .mesh;
    let (m, _) = clean(&m).unwrap();
    println!("read+clean {:.4}", t.elapsed().as_secs_f64());
    let t = Instant::now();
    let ops = ShapeOperators::compute(&m).unwrap();
    println!("operators {:.4}", t.elapsed().as_secs_f64());
    let l = &ops.laplacian;
    let n = l.nrows();
    let t = Instant::now();
    let sym = LdltSymbolic::new(l).unwrap();
    println!(
        "symbolic {:.4} (nnz L = {}, {:.1} per row)",
        t.elapsed().as_secs_f64(),
        sym.nnz_l(),
        sym.nnz_l() as f64 / n as f64
    );
    let t = Instant::now();
    let tr_a: f64 = (0..n).map(|i| l.get(i, i).unwrap()).sum();
    let sigma = -0.3 * (k as f64 / n as f64) * tr_a / ops.mass.iter().sum::<f64>();
    let op = ShiftInvert::new(sym, l, &ops.mass, sigma, 1e-8).unwrap();
    println!("numeric {:.4}", t.elapsed().as_secs_f64());
    let mut x = vec![1.0; n * block];
    let mut y = vec![0.0; n * block];
    let mut w = vec![0.0; op.work_len(block)];
    let t = Instant::now();
    for _ in 0..10 {
        op.apply(&x, &mut y, block, &mut w).unwrap();
        x.copy_from_slice(&y);
    }
    println!(
        "apply (block {block}) {:.6} per vector",
        t.elapsed().as_secs_f64() / (10 * block) as f64
    );
    let p = LanczosParams {
        block,
        ncv,
        ..LanczosParams::default()
    };
    let (ns, nr) = lanczos_req::<f64>(n, k, &p, op.work_len(block)).unwrap();
    let mut work = vec![0.0; ns];
    let mut rwork = vec![0.0; nr];
    let mut th = vec![0.0; k];
    let mut ve = vec![0.0; n * k];
    let t = Instant::now();
    let info = lanczos_largest(
        &op,
        &ops.mass,
        k,
        &p,
        &mut th,
        &mut ve,
        &mut work,
        &mut rwork,
        &[],
    )
    .unwrap();
    println!("lanczos {:.4} {:?}", t.elapsed().as_secs_f64(), info);
    let list: Vec<usize> = std::env::var("SLICES")
        .unwrap_or("1,2,4,6,8".into())
        .split(',')
        .map(|x| x.parse().unwrap())
        .collect();
    for slices in list {
        let mut sp = SpectrumParams::diffusionnet(k);
        sp.slices = slices;
        sp.lanczos.block = block;
        sp.lanczos.ncv = ncv;
        let t = Instant::now();
        let e = generalized_smallest(l, &ops.mass, &sp).unwrap();
        let dt = t.elapsed().as_secs_f64();
        let (res, orth) = duofm_kernel::eigen::accuracy(l, 1e-8, &ops.mass, &e);
        println!("spectrum slices={slices} {dt:.4} s restarts {} res {res:.1e} orth {orth:.1e} lam_k {:.3}", e.restarts, e.values[k - 1]);
    }
    let t = Instant::now();
    let _ = generalized_smallest(
        &ops.connection_laplacian,
        &ops.mass_voronoi,
        &SpectrumParams::connection(20),
    )
    .unwrap();
    println!("complex spectrum {:.4}", t.elapsed().as_secs_f64());
}
