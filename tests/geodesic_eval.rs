//! The evaluation protocol (digest §5) on FAUST_r test shapes tr_reg_080 → tr_reg_081:
//! the ground-truth map scores ~0, the mirror-symmetric ground truth scores a large error
//! and a mirror fraction near 1, and a map extracted from the least-squares ground-truth
//! functional map through the k-d tree (digest §4e) scores a small error. Also times a
//! full 5k × 5k geodesic matrix and the k-d tree against brute force in 50 dimensions.
//!
//! `cargo test --test geodesic_eval -- --nocapture` prints the numbers.

mod common;

use common::*;
use duofm_kernel::correspondence::{
    geodesic_errors, geodesic_matrix, mirror_fraction, parse_vts, squared_distance, DijkstraOracle,
    DistanceMatrix, EdgeGraph, KdTree,
};
use duofm_kernel::eigen::{generalized_smallest, SpectrumParams};
use duofm_kernel::geometry::ShapeOperators;
use duofm_kernel::mesh::TriMesh;
use std::path::Path;
use std::time::Instant;

fn load_vts(path: &Path, n_vertices: usize) -> Vec<usize> {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    parse_vts(&bytes, n_vertices).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The sparse ground-truth map: `T12[vts1[k]] = vts2[k]` (the last `k` wins where `vts1`
/// repeats a vertex), vertex 0 elsewhere (never evaluated).
fn map_from_template(n1: usize, vts1: &[usize], vts2: &[usize]) -> Vec<usize> {
    let mut t12 = vec![0; n1];
    for (&a, &b) in vts1.iter().zip(vts2) {
        t12[a] = b;
    }
    t12
}

struct Shape {
    mesh: TriMesh,
    vts: Vec<usize>,
    sym: Vec<usize>,
}

fn shape(data: &Path, name: &str) -> Shape {
    let mesh = read(&data.join(format!("FAUST_r/shapes_test/{name}.off"))).mesh;
    let corres = data.join("FAUST_r/corres");
    let vts = load_vts(&corres.join(format!("{name}.vts")), mesh.n_vertices());
    let sym = load_vts(&corres.join(format!("{name}.sym.vts")), mesh.n_vertices());
    assert_eq!((vts.len(), sym.len()), (5000, 5000));
    Shape { mesh, vts, sym }
}

#[test]
fn faust_ground_truth_and_mirror_maps() {
    let Some(data) = data_dir() else { return };
    let s1 = shape(&data, "tr_reg_080");
    let s2 = shape(&data, "tr_reg_081");
    let (n1, n2) = (s1.mesh.n_vertices(), s2.mesh.n_vertices());
    // The shapes are in the original FAUST frame (not unit area): divide by sqrt(area₂).
    let sqrt_area2 = s2.mesh.area().sqrt();

    let graph = EdgeGraph::from_mesh(&s2.mesh).unwrap();
    let sources: Vec<usize> = (0..n2).collect();
    let mut g2 = vec![0.0f32; n2 * n2];
    let t = Instant::now();
    geodesic_matrix(&mut g2, &graph, &sources).unwrap();
    let secs = t.elapsed().as_secs_f64();
    println!(
        "geodesic matrix tr_reg_081: {n2} × {n2} ({} edges) in {secs:.2} s ({:.2} ms per source)",
        graph.n_edges(),
        1e3 * secs / n2 as f64
    );
    let mut oracle = DistanceMatrix::new(&g2, n2).unwrap();
    let max_finite = g2.iter().copied().fold(0.0f32, f32::max);
    assert!(max_finite.is_finite(), "tr_reg_081 is connected");
    println!(
        "sqrt(area₂) = {sqrt_area2:.4}, geodesic diameter / sqrt(area₂) = {:.3}",
        max_finite as f64 / sqrt_area2
    );

    let mut err = vec![0.0; s1.vts.len()];
    // Ground truth: error ~0 (exactly 0 except where vts1 repeats a vertex with different
    // targets in vts2).
    let gt = map_from_template(n1, &s1.vts, &s2.vts);
    let mean_gt =
        geodesic_errors(&mut err, &gt, &s1.vts, &s2.vts, &mut oracle, sqrt_area2).unwrap();
    let nonzero = err.iter().filter(|&&e| e > 0.0).count();
    let mirror_gt = mirror_fraction(&gt, &s1.vts, &s2.vts, &s2.sym, &mut oracle).unwrap();
    println!(
        "ground truth:     mean error ×100 = {:.4} ({nonzero} of {} points > 0), mirror fraction = {:.4} ({} mirrored, {} ties)",
        100.0 * mean_gt,
        err.len(),
        mirror_gt.fraction(),
        mirror_gt.mirrored,
        mirror_gt.ties
    );
    // Where vts1 names a vertex only once, the ground truth is exact.
    let mut uses = vec![0usize; n1];
    s1.vts.iter().for_each(|&v| uses[v] += 1);
    let unique: Vec<usize> = (0..err.len()).filter(|&k| uses[s1.vts[k]] == 1).collect();
    assert!(unique.iter().all(|&k| err[k] == 0.0));
    println!(
        "  {} of {} template points share their tr_reg_080 vertex with another template point",
        err.len() - unique.len(),
        err.len()
    );
    assert!(unique.len() > 2000);
    assert!(100.0 * mean_gt < 1.0, "ground-truth error {mean_gt}");
    assert!(mirror_gt.fraction() < 0.01);

    // The mirror-symmetric ground truth: vts1[k] ↦ sym2[k].
    let flip = map_from_template(n1, &s1.vts, &s2.sym);
    let mean_flip =
        geodesic_errors(&mut err, &flip, &s1.vts, &s2.vts, &mut oracle, sqrt_area2).unwrap();
    let mirror_flip = mirror_fraction(&flip, &s1.vts, &s2.vts, &s2.sym, &mut oracle).unwrap();
    let self_sym = s2.vts.iter().zip(&s2.sym).filter(|(a, b)| a == b).count();
    println!(
        "symmetric map:    mean error ×100 = {:.2}, mirror fraction = {:.4} ({} mirrored, {} ties; {self_sym} template points are their own mirror image), among decided points {:.4}",
        100.0 * mean_flip,
        mirror_flip.fraction(),
        mirror_flip.mirrored,
        mirror_flip.ties,
        mirror_flip.fraction_decided()
    );
    assert!(100.0 * mean_flip > 10.0, "symmetric-map error {mean_flip}");
    assert!(mirror_flip.fraction() > 0.9);

    // The on-demand Dijkstra oracle agrees with the f32 matrix on a few hundred points.
    let mut dj = DijkstraOracle::new(&graph).unwrap();
    let few: Vec<usize> = (0..s1.vts.len()).step_by(25).collect();
    let (v1, v2): (Vec<usize>, Vec<usize>) = few.iter().map(|&k| (s1.vts[k], s2.vts[k])).unzip();
    let mut e_dj = vec![0.0; few.len()];
    let mut e_m = vec![0.0; few.len()];
    geodesic_errors(&mut e_dj, &flip, &v1, &v2, &mut dj, sqrt_area2).unwrap();
    geodesic_errors(&mut e_m, &flip, &v1, &v2, &mut oracle, sqrt_area2).unwrap();
    assert!(rel_err(&e_dj, &e_m) < 1e-6);
}

/// Builds `Φ1[:, :k]` and `Φ2[:, :k]·C` with `C` the least-squares functional map of the
/// ground truth, `C = argmin ‖Φ2[vts2] C − Φ1[vts1]‖`, and extracts `T12` by the k-d tree.
#[test]
fn faust_functional_map_through_the_kd_tree() {
    let Some(data) = data_dir() else { return };
    let s1 = shape(&data, "tr_reg_080");
    let s2 = shape(&data, "tr_reg_081");
    let k = 50;
    let t = Instant::now();
    let phi = |m: &TriMesh| {
        let ops = ShapeOperators::compute(m).unwrap();
        generalized_smallest(&ops.laplacian, &ops.mass, &SpectrumParams::diffusionnet(k)).unwrap()
    };
    let (e1, e2) = (phi(&s1.mesh), phi(&s2.mesh));
    println!("two spectra (k = {k}): {:.2} s", t.elapsed().as_secs_f64());
    let (n1, n2) = (e1.n, e2.n);
    let rows = |e: &[f64], idx: &[usize]| {
        nalgebra::DMatrix::from_fn(idx.len(), k, |r, c| e[idx[r] * k + c])
    };
    let a = rows(&e2.vectors, &s2.vts);
    let b = rows(&e1.vectors, &s1.vts);
    let c = a.clone().svd(true, true).solve(&b, 1e-12).unwrap(); // k × k
    let phi2 = nalgebra::DMatrix::from_row_slice(n2, k, &e2.vectors);
    let emb2 = &phi2 * &c; // n2 × k
    let emb2: Vec<f64> = (0..n2)
        .flat_map(|r| (0..k).map(move |j| (r, j)))
        .map(|(r, j)| emb2[(r, j)])
        .collect();
    let emb1 = &e1.vectors; // n1 × k, row-major

    let t = Instant::now();
    let tree = KdTree::new(&emb2, k).unwrap();
    let t_build = t.elapsed().as_secs_f64();
    let mut t12 = vec![0usize; n1];
    let t = Instant::now();
    tree.nearest_all(emb1, &mut t12).unwrap();
    let t_query = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let brute: Vec<usize> = emb1
        .chunks_exact(k)
        .map(|q| brute_force(&emb2, k, q))
        .collect();
    let t_brute = t.elapsed().as_secs_f64();
    assert_eq!(t12, brute, "k-d tree and brute force disagree");
    println!(
        "k-d tree on Φ2·C ({n2} × {k}, f64): build {:.1} ms, {n1} queries {:.1} ms; brute force {:.1} ms",
        1e3 * t_build,
        1e3 * t_query,
        1e3 * t_brute
    );

    let graph = EdgeGraph::from_mesh(&s2.mesh).unwrap();
    let mut oracle = DijkstraOracle::new(&graph).unwrap();
    let sqrt_area2 = s2.mesh.area().sqrt();
    let mut err = vec![0.0; s1.vts.len()];
    let t = Instant::now();
    let mean = geodesic_errors(&mut err, &t12, &s1.vts, &s2.vts, &mut oracle, sqrt_area2).unwrap();
    let mirror = mirror_fraction(&t12, &s1.vts, &s2.vts, &s2.sym, &mut oracle).unwrap();
    println!(
        "ground-truth C (k = {k}) → T12 by k-d tree: mean error ×100 = {:.2}, mirror fraction = {:.4} (evaluated by on-demand Dijkstra in {:.1} s)",
        100.0 * mean,
        mirror.fraction(),
        t.elapsed().as_secs_f64()
    );
    assert!(100.0 * mean < 10.0, "fmap-extracted error {mean}");
    assert!(mirror.fraction() < 0.1);
}

fn brute_force<T: duofm_kernel::scalar::Real>(points: &[T], dim: usize, q: &[T]) -> usize {
    let mut best = (0, T::from_f64(f64::INFINITY));
    for (i, p) in points.chunks_exact(dim).enumerate() {
        let d2 = squared_distance(q, p);
        if d2 < best.1 {
            best = (i, d2);
        }
    }
    best.0
}

/// Random points in 50 dimensions (the hard case for a k-d tree), f32 and f64: the tree
/// is exact and its time is printed next to brute force.
#[test]
fn kd_tree_in_fifty_dimensions_matches_brute_force() {
    let (n, dim) = (5000, 50);
    let mut state = 0x9E3779B97F4A7C15u64;
    let mut next = move || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let pts: Vec<f64> = (0..n * dim).map(|_| next()).collect();
    let qs: Vec<f64> = (0..n * dim).map(|_| next()).collect();
    for (label, p, q) in [
        ("f64", pts.clone(), qs.clone()),
        (
            "f64, scales 1/(1+a)",
            pts.iter()
                .enumerate()
                .map(|(i, x)| x / (1.0 + (i % dim) as f64))
                .collect(),
            qs.iter()
                .enumerate()
                .map(|(i, x)| x / (1.0 + (i % dim) as f64))
                .collect(),
        ),
    ] {
        run_random(label, &p, &q, dim);
    }
    let p32: Vec<f32> = pts.iter().map(|&x| x as f32).collect();
    let q32: Vec<f32> = qs.iter().map(|&x| x as f32).collect();
    run_random("f32", &p32, &q32, dim);
}

fn run_random<T: duofm_kernel::scalar::Real>(label: &str, pts: &[T], qs: &[T], dim: usize) {
    let m = qs.len() / dim;
    let t = Instant::now();
    let tree = KdTree::new(pts, dim).unwrap();
    let t_build = t.elapsed().as_secs_f64();
    let mut out = vec![0usize; m];
    let t = Instant::now();
    tree.nearest_all(qs, &mut out).unwrap();
    let t_query = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let brute: Vec<usize> = qs
        .chunks_exact(dim)
        .map(|q| brute_force(pts, dim, q))
        .collect();
    let t_brute = t.elapsed().as_secs_f64();
    assert_eq!(out, brute, "{label}");
    println!(
        "k-d tree, uniform random {} × {dim} ({label}): build {:.1} ms, {m} queries {:.1} ms; brute force {:.1} ms",
        pts.len() / dim,
        1e3 * t_build,
        1e3 * t_query,
        1e3 * t_brute
    );
}
