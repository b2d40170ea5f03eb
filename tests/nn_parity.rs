//! Parity of WKS and DiffusionNet (forward and backward, f32) with the PyTorch reference
//! in `tests/fixtures/nn/` (made by `scripts/reference/make_nn_fixtures.py`).

mod common;

use duofm_kernel::descriptors::{wks, WksParams};
use duofm_kernel::io::npy::NpyArray;
use duofm_kernel::io::shape_npz::ShapeData;
use duofm_kernel::nn::{DiffusionNet, Mode, ShapeInput, Tape};
use std::collections::HashMap;

fn fixture_dir() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/nn")
}

fn shape(name: &str) -> ShapeData {
    let bytes = std::fs::read(fixture_dir().join(name)).unwrap();
    ShapeData::from_npz(&bytes).unwrap()
}

fn reference() -> HashMap<String, NpyArray> {
    common::fixture("nn/reference.npz")
}

fn rel(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    let num: f64 = a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum();
    let den: f64 = b.iter().map(|y| y * y).sum();
    (num / den.max(1e-300)).sqrt()
}

fn input_of(s: &ShapeData) -> ShapeInput<f32> {
    ShapeInput::from_f64(&s.evecs, &s.evals, &s.mass, &s.grad_x, &s.grad_y).unwrap()
}

#[test]
fn wks_matches_numpy() {
    let r = reference();
    for (sh, key) in [("shape_a.npz", "wks_a"), ("shape_b.npz", "wks_b")] {
        let s = shape(sh);
        let w = wks(&s.evals, &s.evecs, s.n(), &WksParams::default()).unwrap();
        let e = rel(&w, &r[key].to_f64().unwrap());
        println!("{key}: relative error {e:.2e}");
        assert!(e < 1e-6, "{key}: {e}");
    }
}

#[test]
fn diffusionnet_forward_and_backward_match_torch() {
    let r = reference();
    let bytes = std::fs::read(fixture_dir().join("model.safetensors")).unwrap();
    let (net, _) = DiffusionNet::from_safetensors(&bytes, 0.5).unwrap();
    assert_eq!(net.layout.total, 493_824);
    let mut tape = Tape::new();
    for (sh, wk, fk) in [
        ("shape_a.npz", "wks_a", "features_a"),
        ("shape_b.npz", "wks_b", "features_b"),
    ] {
        let s = shape(sh);
        let inp = input_of(&s);
        let x: Vec<f32> = r[wk].to_f64().unwrap().iter().map(|&v| v as f32).collect();
        let mut out = vec![0.0f32; s.n() * 128];
        net.forward(&inp, &x, Mode::Eval, &mut tape, &mut out)
            .unwrap();
        let got: Vec<f64> = out.iter().map(|&v| v as f64).collect();
        let e = rel(&got, &r[fk].to_f64().unwrap());
        println!("{fk}: relative error {e:.2e}");
        assert!(e < 1e-4, "{fk}: {e}");
        // Inference mode (one shared block tape) gives the same features bit for bit, on a
        // fresh tape and on one a training-mode pass has grown, and allows no backward.
        let mut tape_i = Tape::new();
        let mut out_i = vec![1.0f32; s.n() * 128];
        net.forward(&inp, &x, Mode::Infer, &mut tape_i, &mut out_i)
            .unwrap();
        assert_eq!(out_i, out);
        // The tapes hold exactly what they say up front (no gradient buffers in inference).
        assert_eq!(
            tape_i.elements(),
            Tape::<f32>::elements_needed_infer(&net.config, s.n(), inp.k)
        );
        let mut tape_e = Tape::new();
        net.forward(&inp, &x, Mode::Eval, &mut tape_e, &mut out_i)
            .unwrap();
        assert_eq!(
            tape_e.elements(),
            Tape::<f32>::elements_needed(&net.config, s.n(), inp.k)
        );
        net.forward(&inp, &x, Mode::Train { seed: 3 }, &mut tape_i, &mut out_i)
            .unwrap();
        assert_ne!(out_i, out);
        net.forward(&inp, &x, Mode::Infer, &mut tape_i, &mut out_i)
            .unwrap();
        assert_eq!(out_i, out);
        let mut g = vec![0.0f32; net.layout.total];
        assert!(net
            .backward(&inp, &x, &mut tape_i, &out, &mut g, None)
            .is_err());
    }
    let (n, k) = (5000, 128);
    let (full, infer) = (
        Tape::<f32>::elements_needed(&net.config, n, k),
        Tape::<f32>::elements_needed_infer(&net.config, n, k),
    );
    println!("tape elements for 5 000 vertices: {full} (evaluation), {infer} (inference)");
    assert!(infer * 3 < full);
    // Backward of Σ features_a ⊙ probe_a.
    let s = shape("shape_a.npz");
    let inp = input_of(&s);
    let x: Vec<f32> = r["wks_a"]
        .to_f64()
        .unwrap()
        .iter()
        .map(|&v| v as f32)
        .collect();
    let mut out = vec![0.0f32; s.n() * 128];
    net.forward(&inp, &x, Mode::Eval, &mut tape, &mut out)
        .unwrap();
    let probe: Vec<f32> = r["probe_a"]
        .to_f64()
        .unwrap()
        .iter()
        .map(|&v| v as f32)
        .collect();
    let mut grads = vec![0.0f32; net.layout.total];
    let mut dinput = vec![0.0f32; x.len()];
    net.backward(&inp, &x, &mut tape, &probe, &mut grads, Some(&mut dinput))
        .unwrap();
    let mut worst = 0.0f64;
    for t in &net.layout.tensors {
        let want = r[&format!("grad_probe.{}", t.name)].to_f64().unwrap();
        let got: Vec<f64> = grads[t.offset..t.offset + t.len()]
            .iter()
            .map(|&v| v as f64)
            .collect();
        let e = rel(&got, &want);
        worst = worst.max(e);
        assert!(e < 1e-3, "grad of {}: relative error {e:.2e}", t.name);
    }
    let e = rel(
        &dinput.iter().map(|&v| v as f64).collect::<Vec<_>>(),
        &r["grad_probe.input"].to_f64().unwrap(),
    );
    println!("parameter gradients: worst relative error {worst:.2e}; input gradient {e:.2e}");
    assert!(e < 1e-3);
}

#[test]
fn weights_round_trip_through_safetensors() {
    let bytes = std::fs::read(fixture_dir().join("model.safetensors")).unwrap();
    let (net, _) = DiffusionNet::from_safetensors(&bytes, 0.5).unwrap();
    let again = net.to_safetensors(&[("format", "pt")]).unwrap();
    let (net2, meta) = DiffusionNet::from_safetensors(&again, 0.5).unwrap();
    assert_eq!(net.params, net2.params);
    assert_eq!(meta, vec![("format".to_string(), "pt".to_string())]);
}

fn pair_shape(s: &ShapeData, p: &duofm_kernel::fmap::FmapParams) -> duofm_kernel::fmap::PairShape {
    let sg = duofm_kernel::fmap::spectral_gradient(
        &s.cevecs,
        s.cevals.len(),
        s.grad_c.as_ref().unwrap(),
    )
    .unwrap();
    duofm_kernel::fmap::PairShape::new(&s.evecs, &s.evals, &s.mass, sg, &s.cevals, p).unwrap()
}

fn crel(a: &[duofm_kernel::Complex64], b: &[duofm_kernel::Complex64]) -> f64 {
    let num: f64 = a.iter().zip(b).map(|(x, y)| (x - y).norm_sqr()).sum();
    let den: f64 = b.iter().map(|y| y.norm_sqr()).sum();
    (num / den).sqrt()
}

#[test]
fn fmap_layers_and_loss_match_torch() {
    use duofm_kernel::fmap::{pair_loss, FmapParams};
    let r = reference();
    let bytes = std::fs::read(fixture_dir().join("model.safetensors")).unwrap();
    let (net, _) = DiffusionNet::from_safetensors(&bytes, 0.5).unwrap();
    let p = FmapParams::default();
    let (sa, sb) = (shape("shape_a.npz"), shape("shape_b.npz"));
    // S = pinv(Ψ) G_c.
    let pa = pair_shape(&sa, &p);
    let pb = pair_shape(&sb, &p);
    let e = crel(&pa.s(), &r["S_a"].to_c128().unwrap());
    println!("S_a: {e:.2e}");
    assert!(e < 1e-10);
    let mut tapes = [Tape::new(), Tape::new()];
    let mut feats = Vec::new();
    let mut inputs = Vec::new();
    for (i, (s, wk)) in [(&sa, "wks_a"), (&sb, "wks_b")].into_iter().enumerate() {
        let inp = input_of(s);
        let x: Vec<f32> = r[wk].to_f64().unwrap().iter().map(|&v| v as f32).collect();
        let mut out = vec![0.0f32; s.n() * 128];
        net.forward(&inp, &x, Mode::Eval, &mut tapes[i], &mut out)
            .unwrap();
        feats.push(out.iter().map(|&v| v as f64).collect::<Vec<f64>>());
        inputs.push((inp, x));
    }
    let mut g1 = vec![0.0; feats[0].len()];
    let mut g2 = vec![0.0; feats[1].len()];
    let o = pair_loss(
        &pa,
        &pb,
        &feats[0],
        &feats[1],
        128,
        &p,
        Some((&mut g1, &mut g2)),
    )
    .unwrap();
    let ec = rel(&o.c, &r["C"].to_f64().unwrap());
    let eq = crel(&o.q, &r["Q"].to_c128().unwrap());
    let want_loss = r["loss"].to_f64().unwrap()[0];
    let el = (o.loss - want_loss).abs() / want_loss;
    println!(
        "C {ec:.2e}  Q {eq:.2e}  loss {} vs {want_loss} ({el:.2e})",
        o.loss
    );
    assert!(ec < 1e-4 && eq < 1e-4 && el < 1e-4);
    // Gradient through both networks.
    let mut grads = vec![0.0f32; net.layout.total];
    for (i, g) in [&g1, &g2].into_iter().enumerate() {
        let gf: Vec<f32> = g.iter().map(|&v| v as f32).collect();
        let (inp, x) = &inputs[i];
        net.backward(inp, x, &mut tapes[i], &gf, &mut grads, None)
            .unwrap();
    }
    let mut worst = 0.0f64;
    for t in &net.layout.tensors {
        let want = r[&format!("grad_loss.{}", t.name)].to_f64().unwrap();
        let got: Vec<f64> = grads[t.offset..t.offset + t.len()]
            .iter()
            .map(|&v| v as f64)
            .collect();
        let e = rel(&got, &want);
        worst = worst.max(e);
        assert!(e < 1e-3, "grad of {}: {e:.2e}", t.name);
    }
    println!("loss gradients: worst relative error {worst:.2e}");
}
