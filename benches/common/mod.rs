//! Helpers shared by the benchmarks: their positional arguments and the `.npz` shapes of
//! `duofm spectrum` they read.
#![allow(dead_code)]

use duofm_kernel::io::shape_npz::ShapeData;

/// The command line's positional arguments (cargo's own `--bench` flags dropped); prints
/// `usage` and exits with status 2 when there are fewer than `min`.
pub fn positional(min: usize, usage: &str) -> Vec<String> {
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with("--"))
        .collect();
    if args.len() < min {
        eprintln!("usage: {usage}");
        std::process::exit(2);
    }
    args
}

/// The positional argument `i` parsed, or `default` when it is absent or does not parse.
pub fn arg_or<T: std::str::FromStr>(args: &[String], i: usize, default: T) -> T {
    args.get(i).and_then(|s| s.parse().ok()).unwrap_or(default)
}

/// A shape's precomputation from a `duofm spectrum` `.npz`; panics naming the file.
pub fn shape(path: &str) -> ShapeData {
    let b = std::fs::read(path).unwrap_or_else(|e| panic!("{path}: {e}"));
    ShapeData::from_npz(&b).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// The first `k` eigenvectors of a shape as `n × k` rows (one point per vertex).
pub fn leading(d: &ShapeData, k: usize) -> Vec<f64> {
    let (n, ld) = (d.n(), d.evals.len());
    (0..n)
        .flat_map(|i| d.evecs[i * ld..i * ld + k].iter().copied())
        .collect()
}
