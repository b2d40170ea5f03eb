//! ZoomOut's wall time on two real shapes: `correspondence::zoomout` with the default
//! match's settings (`matching::ZOOMOUT`, 30 → 128 eigenvectors in steps of 4), from the
//! map of the identity functional map on 30 eigenvectors (what it starts from does not
//! change the work: every step searches all target vertices for every source vertex).
//!
//! `cargo bench --bench zoomout -- A.npz B.npz [ROUNDS]` (the `.npz` of `duofm spectrum`;
//! default ROUNDS = 3; the median is printed).

mod common;

use common::{arg_or, leading, positional, shape};
use duofm_kernel::correspondence::{nearest_exact, zoomout};
use duofm_kernel::matching::ZOOMOUT;
use std::time::Instant;

fn main() {
    let args = positional(2, "cargo bench --bench zoomout -- A.npz B.npz [ROUNDS]");
    let (a, b) = (shape(&args[0]), shape(&args[1]));
    let rounds: usize = arg_or(&args, 2, 3);
    let (k0, k1, step) = ZOOMOUT;
    let (ka, kb) = (a.evals.len(), b.evals.len());
    let k1 = k1.min(ka).min(kb);
    let mut start = vec![0; a.n()];
    nearest_exact(&leading(&a, k0), &leading(&b, k0), k0, &mut start).expect("initial map");
    println!(
        "{} → {} vertices, ZoomOut {k0} → {k1} step {step}",
        a.n(),
        b.n()
    );
    let mut times = Vec::new();
    for _ in 0..rounds {
        let mut t = start.clone();
        let s = Instant::now();
        zoomout(
            &a.evecs,
            a.n(),
            ka,
            &a.mass,
            &b.evecs,
            b.n(),
            kb,
            &mut t,
            k0,
            k1,
            step,
        )
        .expect("ZoomOut");
        times.push(s.elapsed().as_secs_f64());
    }
    times.sort_by(f64::total_cmp);
    println!(
        "ZoomOut  {:.2} s (median of {rounds}; {:.2}–{:.2} s)",
        times[times.len() / 2],
        times[0],
        times[times.len() - 1]
    );
}
