//! The intrinsic self-symmetry (`correspondence::self_symmetry`, what the orientation repair
//! relies on) against TOSCA_r's ground truth: for every template point `p`, the symmetry of
//! its vertex `vts[p]` should land on its mirror vertex `sym[p]` (`NAME.sym.vts`). Scored as
//! the evaluation scores maps: mean geodesic distance on the unit-area shape, ×100.
//!
//! `cargo test --release --test symmetry_accuracy -- --nocapture` prints every shape.

mod common;

use common::*;
use duofm::load::load;
use duofm_kernel::correspondence::{
    geodesic_matrix, parse_vts, self_symmetry, Described, EdgeGraph, SymmetryParams,
};
use duofm_kernel::descriptors::shape_wks;
use duofm_kernel::fmap::PairShape;
use duofm_kernel::matching::match_params;
use duofm_kernel::precompute::precompute;

/// Two shapes of every TOSCA_r class, in poses far apart.
const SHAPES: [&str; 16] = [
    "cat0",
    "cat6",
    "centaur0",
    "centaur4",
    "david0",
    "david6",
    "dog0",
    "dog5",
    "horse0",
    "horse15",
    "michael0",
    "michael9",
    "victoria0",
    "victoria23",
    "wolf0",
    "wolf2",
];

#[test]
fn tosca_symmetries_land_near_the_mirror_points() {
    let Some(data) = data_dir() else { return };
    let fm = match_params();
    let mut errors = Vec::new();
    for name in SHAPES {
        let off = data.join(format!("TOSCA_r/off/{name}.off"));
        let l = load(&off, true).unwrap();
        let n = l.mesh.n_vertices();
        // The clean-up keeps TOSCA_r's vertices as they are, so file indices are mesh ones.
        assert_eq!(
            n,
            l.read.mesh.n_vertices(),
            "{name}: the clean-up changed it"
        );
        let corres = data.join("TOSCA_r/corres");
        let vts_of = |suffix: &str| {
            let p = corres.join(format!("{name}{suffix}"));
            parse_vts(&std::fs::read(&p).unwrap(), n).unwrap()
        };
        let (vts, sym) = (vts_of(".vts"), vts_of(".sym.vts"));
        let d = precompute(&l.mesh, 128, 0).unwrap();
        let pair = PairShape::new(&d.evecs, &d.evals, &d.mass, Vec::new(), &[], &fm).unwrap();
        let f = shape_wks(&d).unwrap();
        let shape = Described {
            data: &d,
            pair: &pair,
            wks: &f,
        };
        let s = self_symmetry(shape, &fm, &SymmetryParams::default()).unwrap();
        let g = EdgeGraph::new(&d.vertices, &d.faces).unwrap();
        let sources: Vec<usize> = sym.clone();
        let mut m = vec![0.0f32; sources.len() * n];
        geodesic_matrix(&mut m, &g, &sources).unwrap();
        let err = |f: &dyn Fn(usize) -> usize| {
            100.0
                * (0..vts.len())
                    .map(|p| m[p * n + f(vts[p])] as f64)
                    .sum::<f64>()
                / vts.len() as f64
        };
        let (e, identity) = (err(&|v| s[v]), err(&|v| v));
        println!("{name}: symmetry error ×100 {e:.2} (the identity map: {identity:.2})");
        assert!(
            identity > 15.0,
            "{name}: the mirror points are not far apart"
        );
        errors.push(e);
    }
    let mean = errors.iter().sum::<f64>() / errors.len() as f64;
    let good = errors.iter().filter(|&&e| e < 8.0).count();
    println!(
        "mean {mean:.2}, {good} of {} below 8, worst {:.2}",
        errors.len(),
        errors.iter().copied().fold(0.0, f64::max)
    );
    assert!(mean < 5.0, "mean symmetry error {mean}");
    assert!(good >= 13, "{good} of {} below 8", errors.len());
}
