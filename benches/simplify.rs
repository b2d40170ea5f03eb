//! Time and error of the quadric-error simplification (`mesh::simplify`) on one mesh: the
//! vertex count reached, the topology kept, and the distance of every input vertex to its
//! place on the coarse surface (mean and max, relative to the bounding-box diagonal).
//! Prints one JSON line, so `scripts/bench/simplify_vs_meshoptimizer.py` can compare.
//!
//! `cargo bench --bench simplify -- MESH [TARGET] [OUT.off]` (default target 5 000; OUT gets the
//! coarse mesh).

use duofm_kernel::io::{read_mesh, MeshFormat, ReadLimits};
use duofm_kernel::mesh::{clean, simplify, topology};
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with("--"))
        .collect();
    let Some(path) = args.first() else {
        eprintln!("usage: cargo bench --bench simplify -- MESH [TARGET]");
        std::process::exit(2);
    };
    let target: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(5000);
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let t = Instant::now();
    let m = read_mesh(
        &bytes,
        MeshFormat::from_extension(path),
        &ReadLimits::default(),
    )
    .unwrap()
    .mesh;
    let (m, _) = clean(&m).unwrap();
    let t_read = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let s = simplify(&m, target).unwrap();
    let t_simplify = t.elapsed().as_secs_f64();
    let (lo, hi) = m.vertices().iter().fold(
        ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]),
        |(lo, hi), p| {
            (
                [lo[0].min(p[0]), lo[1].min(p[1]), lo[2].min(p[2])],
                [hi[0].max(p[0]), hi[1].max(p[1]), hi[2].max(p[2])],
            )
        },
    );
    let diag = ((0..3).map(|i| (hi[i] - lo[i]).powi(2)).sum::<f64>()).sqrt();
    let cv = s.mesh.vertices();
    let cf = s.mesh.faces();
    let (mut sum, mut max) = (0.0f64, 0.0f64);
    for (x, l) in s.location.iter().enumerate() {
        let t = cf[l.face as usize];
        let mut q = [0.0; 3];
        for c in 0..3 {
            for i in 0..3 {
                q[i] += l.bary[c] * cv[t[c] as usize][i];
            }
        }
        let p = m.vertices()[x];
        let d = ((0..3).map(|i| (q[i] - p[i]).powi(2)).sum::<f64>()).sqrt() / diag;
        sum += d;
        max = max.max(d);
    }
    if let Some(out) = args.get(2) {
        let b = duofm_kernel::io::write_off(&s.mesh);
        std::fs::write(out, b).unwrap_or_else(|e| panic!("{out}: {e}"));
    }
    let (tf, tc) = (topology(&m), topology(&s.mesh));
    println!(
        "{{\"mesh\":{path:?},\"vertices\":{},\"target\":{target},\"coarse_vertices\":{},\"read_s\":{t_read},\"simplify_s\":{t_simplify},\"mean_dist_rel\":{},\"max_dist_rel\":{},\"euler_kept\":{},\"boundary_loops_kept\":{},\"nonmanifold_edges\":{}}}",
        m.n_vertices(),
        s.mesh.n_vertices(),
        sum / m.n_vertices() as f64,
        max,
        tf.euler == tc.euler,
        tf.boundary_loops == tc.boundary_loops,
        tc.nonmanifold_edges
    );
}
