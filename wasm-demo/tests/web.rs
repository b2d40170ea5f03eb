//! The wasm API in a real browser (headless Chromium through wasm-bindgen-test-runner
//! and chromedriver; `scripts/ci/web.sh` runs them):
//!
//! ```text
//! CARGO_TARGET_WASM32_UNKNOWN_UNKNOWN_RUNNER=wasm-bindgen-test-runner CHROMEDRIVER=/usr/bin/chromedriver \
//! CARGO_TARGET_WASM32_UNKNOWN_UNKNOWN_RUSTFLAGS="-C target-feature=+simd128" \
//!   cargo test -p duofm-wasm-demo --target wasm32-unknown-unknown
//! ```
#![cfg(target_arch = "wasm32")]

use duofm_wasm_demo::{default_pair, default_pair_off, match_shapes, FineTuner, Model, Shape};
use wasm_bindgen::JsValue;
use wasm_bindgen_test::*;

wasm_bindgen_test_configure!(run_in_browser);

const MODEL: &[u8] = include_bytes!("../../models/duofm-faust.safetensors");

fn message<T>(r: Result<T, wasm_bindgen::JsError>) -> String {
    match r {
        Ok(_) => panic!("expected an error"),
        Err(e) => js_sys::Error::from(JsValue::from(e)).message().into(),
    }
}

/// The default pair at a small level (162 vertices), prepared for matching.
fn small_pair(model: &Model) -> (Shape, Shape) {
    let (a, b) = default_pair::pair(2);
    let mut sa = Shape::parse(&duofm_kernel::io::write_off(&a), "a.off", 1000).unwrap();
    let mut sb = Shape::parse(&duofm_kernel::io::write_off(&b), "b.off", 1000).unwrap();
    for s in [&mut sa, &mut sb] {
        s.precompute().unwrap();
        s.compute_features(model).unwrap();
    }
    (sa, sb)
}

#[cfg(target_feature = "simd128")]
#[wasm_bindgen_test]
fn gemm_uses_simd128() {
    assert_eq!(duofm_wasm_demo::gemm_isa(), "wasm-simd128");
}

/// The `f64` GEMM (Lanczos restarts) with the browser's best kernel against a naive product.
#[wasm_bindgen_test]
fn gemm_f64_matches_naive() {
    use duofm_kernel::dense::gemm::{gemm, gemm_req, GemmScalar, MatMut, MatRef};
    #[cfg(target_feature = "simd128")]
    assert_eq!(f64::best_kernel().isa, "wasm-simd128");
    let (m, k, n) = (37usize, 300usize, 45usize);
    let a: Vec<f64> = (0..m * k)
        .map(|i| ((i * 7) % 13) as f64 / 7.0 - 0.9)
        .collect();
    let b: Vec<f64> = (0..k * n)
        .map(|i| ((i * 5) % 11) as f64 / 5.0 - 1.1)
        .collect();
    let mut c = vec![f64::NAN; m * n];
    let mut work = vec![0.0; gemm_req()];
    gemm(
        1.0,
        MatRef::row_major(&a, m, k).unwrap(),
        MatRef::row_major(&b, n, k).unwrap().t(),
        0.0,
        MatMut::row_major(&mut c, m, n).unwrap(),
        &mut work,
    )
    .unwrap();
    for i in 0..m {
        for j in 0..n {
            let want: f64 = (0..k).map(|p| a[i * k + p] * b[j * k + p]).sum();
            assert!((c[i * n + j] - want).abs() < 1e-11, "({i},{j})");
        }
    }
}

#[wasm_bindgen_test]
fn parses_the_default_pair_with_stats() {
    for which in [0, 1] {
        let s = Shape::parse(&default_pair_off(which), "default.off", 100_000).unwrap();
        assert_eq!(s.n_file_vertices(), 2562);
        assert_eq!(s.n_vertices(), 2562);
        assert!(s.is_closed_manifold());
        let info = s.info_json();
        assert!(info.contains("\"vertices\":2562"), "{info}");
        assert!(info.contains("\"euler\":2"), "{info}");
        assert_eq!(s.positions().len(), 3 * 2562);
        assert_eq!(s.triangles().len(), 3 * 5120);
    }
}

#[wasm_bindgen_test]
fn reports_clean_up() {
    // A duplicate triangle and an unreferenced vertex.
    let off = b"OFF\n5 3 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n9 9 9\n3 0 1 2\n3 0 2 1\n3 0 1 3\n";
    let s = Shape::parse(off, "dirty.off", 100).unwrap();
    let info = s.info_json();
    assert!(
        info.contains("\"removed_unreferenced_vertices\":1"),
        "{info}"
    );
    assert!(info.contains("\"removed_duplicate_faces\":1"), "{info}");
    assert_eq!(s.n_file_vertices(), 5);
    assert_eq!(s.n_vertices(), 4);
}

#[wasm_bindgen_test]
fn broken_files_give_one_line_errors() {
    let m = message(Shape::parse(b"OFF\n3 1 0\n0 0 0\n1 0", "broken.off", 100));
    assert!(m.starts_with("broken.off: OFF parse error"), "{m}");
    let m = message(Shape::parse(b"this is not a mesh", "notes.txt", 100));
    assert!(m.contains("unknown mesh format"), "{m}");
    let m = message(Shape::parse(b"", "empty.ply", 100));
    assert!(m.contains("empty"), "{m}");
}

#[wasm_bindgen_test]
fn too_large_meshes_are_refused_with_the_count() {
    let m = message(Shape::parse(&default_pair_off(0), "big.off", 1000));
    assert!(
        m.contains("mesh too large: 2562 vertices (limit 1000"),
        "{m}"
    );
    // OBJ is read as a stream: the count comes from a scan.
    let (a, _) = default_pair::pair(4);
    let mut obj = String::new();
    for p in a.vertices() {
        obj.push_str(&format!("v {} {} {}\n", p[0], p[1], p[2]));
    }
    for f in a.faces() {
        obj.push_str(&format!("f {} {} {}\n", f[0] + 1, f[1] + 1, f[2] + 1));
    }
    let m = message(Shape::parse(obj.as_bytes(), "big.obj", 1000));
    assert!(
        m.contains("mesh too large: 2562 vertices (limit 1000"),
        "{m}"
    );
}

#[wasm_bindgen_test]
fn matches_a_small_pair() {
    let model = Model::new(MODEL).unwrap();
    let (a, b) = small_pair(&model);
    let mut r = match_shapes(&a, &b, &model, false).unwrap();
    let map = r.map();
    assert_eq!(map.len(), 162);
    assert!(map.iter().all(|&j| j < 162));
    // Identity ground truth: mean distance on the unit-area target, far below a random
    // map's (about 0.5).
    let nb = b.normalized_positions();
    let err: f64 = (0..162)
        .map(|i| {
            let j = map[i] as usize;
            (0..3)
                .map(|c| (nb[3 * j + c] - nb[3 * i + c]).powi(2) as f64)
                .sum::<f64>()
                .sqrt()
        })
        .sum::<f64>()
        / 162.0;
    assert!(err < 0.2, "mean error {err}");
    r.add_reverse(&a, &b, &model).unwrap();
    assert_eq!(r.reverse_map(&a, &b).unwrap().len(), 162);
    assert_eq!(r.target_colors(&a, &b).unwrap().len(), 3 * 162);
    assert_eq!(r.target_reference(&a, &b).unwrap().len(), 3 * 162);
    let ply = r.colored_target_ply(&a, &b).unwrap();
    assert!(ply.starts_with(b"ply\n"));
    // ZoomOut runs too.
    let z = match_shapes(&a, &b, &model, true).unwrap();
    assert_eq!(z.map().len(), 162);
}

#[wasm_bindgen_test]
fn handing_over_the_precomputation_keeps_the_map() {
    let model = Model::new(MODEL).unwrap();
    let (a, b) = small_pair(&model);
    let direct = match_shapes(&a, &b, &model, false).unwrap().map();
    let (_, bm) = default_pair::pair(2);
    let mut b2 = Shape::parse(&duofm_kernel::io::write_off(&bm), "b.off", 1000).unwrap();
    b2.import_prepared(&b.export_prepared().unwrap()).unwrap();
    assert_eq!(match_shapes(&a, &b2, &model, false).unwrap().map(), direct);
    // Bytes of another mesh are refused.
    let mut a2 = Shape::parse(
        &duofm_kernel::io::write_off(&default_pair::pair(2).0),
        "a.off",
        1000,
    )
    .unwrap();
    let m = message(a2.import_prepared(&b.export_prepared().unwrap()));
    assert!(m.contains("another mesh"), "{m}");
    let m = message(a2.import_prepared(b"DUOFMPS1\x05"));
    assert!(m.contains("corrupt"), "{m}");
}

#[wasm_bindgen_test]
fn fine_tunes_with_the_duofm_loss() {
    let model = Model::new(MODEL).unwrap();
    let (mut a, mut b) = small_pair(&model);
    let mut t = FineTuner::new(&model, &mut a, &mut b, 1e-4, true).unwrap();
    assert!(t.with_q());
    for _ in 0..2 {
        let l = t.step().unwrap();
        assert_eq!(l.len(), 3);
        assert!(l.iter().all(|x| x.is_finite()), "{l:?}");
        assert!(l[2] > 0.0, "the Q term is on: {l:?}");
    }
    let tuned = t.model();
    a.compute_features(&tuned).unwrap();
    b.compute_features(&tuned).unwrap();
    assert_eq!(
        match_shapes(&a, &b, &tuned, false).unwrap().map().len(),
        162
    );
    assert!(tuned.to_safetensors().unwrap().len() > 1000);
}
