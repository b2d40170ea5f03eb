//! Native timings of the page's stages, through the same API the page calls in its
//! workers (`Shape::parse`, `precompute`, `compute_features`, `match_shapes`,
//! `add_reverse`), one after the other on one thread; best of `REPS` runs:
//!
//! ```text
//! cargo run --release -p duofm-wasm-demo --example stage_times -- A B [REPS] [--zoomout]
//! ```

use duofm_wasm_demo::{match_shapes, Model, Shape, DEFAULT_MAX_VERTICES};
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let zoomout = args.iter().any(|a| a == "--zoomout");
    let pos: Vec<&String> = args.iter().filter(|a| !a.starts_with("--")).collect();
    if pos.len() < 2 {
        eprintln!("usage: stage_times A B [REPS] [--zoomout]");
        std::process::exit(2);
    }
    let reps: usize = pos.get(2).and_then(|s| s.parse().ok()).unwrap_or(3);
    let read = |p: &str| std::fs::read(p).unwrap_or_else(|e| panic!("{p}: {e}"));
    let (ba, bb) = (read(pos[0]), read(pos[1]));
    let model = Model::new(include_bytes!("../../models/duofm-faust.safetensors")).unwrap();
    let name = |p: &str| p.rsplit('/').next().unwrap_or(p).to_string();
    let mut best: Vec<(&str, f64)> = Vec::new();
    for _ in 0..reps {
        let mut t: Vec<(&str, f64)> = Vec::new();
        let all = Instant::now();
        let lap = |label: &'static str, t0: Instant, t: &mut Vec<(&str, f64)>| {
            t.push((label, t0.elapsed().as_secs_f64() * 1e3));
        };
        let t0 = Instant::now();
        let mut a = Shape::parse(&ba, &name(pos[0]), DEFAULT_MAX_VERTICES).unwrap();
        lap("read_source", t0, &mut t);
        let t0 = Instant::now();
        let mut b = Shape::parse(&bb, &name(pos[1]), DEFAULT_MAX_VERTICES).unwrap();
        lap("read_target", t0, &mut t);
        let t0 = Instant::now();
        a.precompute().unwrap();
        lap("precompute_source", t0, &mut t);
        let t0 = Instant::now();
        b.precompute().unwrap();
        lap("precompute_target", t0, &mut t);
        let t0 = Instant::now();
        a.compute_features(&model).unwrap();
        lap("features_source", t0, &mut t);
        let t0 = Instant::now();
        b.compute_features(&model).unwrap();
        lap("features_target", t0, &mut t);
        let t0 = Instant::now();
        let mut r = match_shapes(&a, &b, &model, zoomout).unwrap();
        lap("map", t0, &mut t);
        let t0 = Instant::now();
        r.add_reverse(&a, &b, &model).unwrap();
        lap("reverse_map", t0, &mut t);
        lap("total", all, &mut t);
        if best.is_empty() {
            best = t;
        } else {
            for (b, x) in best.iter_mut().zip(&t) {
                b.1 = b.1.min(x.1);
            }
        }
    }
    println!(
        "native stages, best of {reps} (ms){}:",
        if zoomout { ", ZoomOut" } else { "" }
    );
    for (k, v) in &best {
        println!("  {k:<18} {v:9.1}");
    }
}
