//! The map extraction's nearest-neighbour search side by side: the exact k-d tree against
//! the blocked products with an `f64` re-check (`correspondence::nearest_exact`), on the
//! spectral embeddings of two real shapes (the rows of `Φ₁[:, :k]` queried against those of
//! `Φ₂[:, :k]`), and a check that both give the same map.
//!
//! `cargo bench --bench extract -- A.npz B.npz [K] [ROUNDS]` (the `.npz` of `duofm spectrum`;
//! defaults K = 50, ROUNDS = 3; the medians are printed).

mod common;

use common::{arg_or, leading, positional, shape};
use duofm_kernel::correspondence::{nearest_exact, KdTree};
use std::time::Instant;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let args = positional(2, "cargo bench --bench extract -- A.npz B.npz [K] [ROUNDS]");
    let (a, b) = (shape(&args[0]), shape(&args[1]));
    let k: usize = arg_or(&args, 2, 50);
    let rounds: usize = arg_or(&args, 3, 3);
    let (q, p) = (leading(&a, k), leading(&b, k));
    println!("{} queries, {} points, {k} dimensions", a.n(), b.n());
    let (mut t_tree, mut t_blocked) = (Vec::new(), Vec::new());
    for _ in 0..rounds {
        let t = Instant::now();
        let mut m_tree = vec![0; a.n()];
        KdTree::new(&p, k)
            .unwrap()
            .nearest_all(&q, &mut m_tree)
            .unwrap();
        t_tree.push(t.elapsed().as_secs_f64());
        let t = Instant::now();
        let mut m_blocked = vec![0; a.n()];
        nearest_exact(&q, &p, k, &mut m_blocked).unwrap();
        t_blocked.push(t.elapsed().as_secs_f64());
        assert_eq!(m_tree, m_blocked, "the two searches disagree");
    }
    let (tt, tb) = (median(t_tree), median(t_blocked));
    println!("k-d tree          {tt:.3} s");
    println!("blocked products  {tb:.3} s");
    println!("ratio             {:.1}x (same map)", tt / tb);
}
