//! ZoomOut against pyFM's `zoomout_refine` (fixture from
//! `scripts/reference/make_zoomout_fixture.py`): the same spoiled map of the generated
//! shape pair of `tests/fixtures/nn/`, refined from 10 to 40 eigenvectors in steps of 3.

mod common;

use duofm_kernel::correspondence::zoomout;
use duofm_kernel::io::shape_npz::ShapeData;

fn shape(name: &str) -> ShapeData {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/nn")
        .join(name);
    ShapeData::from_npz(&std::fs::read(p).unwrap()).unwrap()
}

#[test]
fn zoomout_matches_pyfm() {
    let (a, b) = (shape("shape_a.npz"), shape("shape_b.npz"));
    let f = common::fixture("zoomout/reference.npz");
    let ints =
        |k: &str| -> Vec<usize> { f[k].to_i64().unwrap().iter().map(|&v| v as usize).collect() };
    let (mut t, t_ref, k) = (ints("t_init"), ints("t_ref"), ints("k"));
    let (ka, kb) = (a.evals.len(), b.evals.len());
    let init_agree = t.iter().zip(&t_ref).filter(|(x, y)| x == y).count();
    zoomout(
        &a.evecs,
        a.n(),
        ka,
        &a.mass,
        &b.evecs,
        b.n(),
        kb,
        &mut t,
        k[0],
        k[1],
        k[2],
    )
    .unwrap();
    let agree = t.iter().zip(&t_ref).filter(|(x, y)| x == y).count();
    let share = agree as f64 / t.len() as f64;
    println!(
        "ZoomOut vs pyFM: {agree} of {} vertices agree (the unrefined map: {init_agree})",
        t.len()
    );
    // Nearest neighbours in f32 against pyFM's f64 k-d tree: a few near-ties may differ.
    assert!(
        share >= 0.99,
        "only {share:.3} of the vertices agree with pyFM"
    );
}
