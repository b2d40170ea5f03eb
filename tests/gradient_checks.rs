//! Finite-difference checks (central differences, `f64`) of every hand-written backward
//! pass, on a real FAUST_r shape: each layer, one block (training mode, fixed dropout
//! masks), the whole network, and the complete DUO-FM loss (both networks and both map
//! layers). For a random direction `u`, `(L(θ + h u) − L(θ − h u)) / 2h` must agree with
//! `⟨∇L, u⟩` to a relative `1e-6`. The training step, which reorders the same computation
//! (the output layer applied after the projections), must give the gradient of that
//! checked composition.

mod common;

use duofm_kernel::descriptors::{wks, WksParams};
use duofm_kernel::fmap::{pair_loss, spectral_gradient, FmapParams, PairShape};
use duofm_kernel::io::shape_npz::ShapeData;
use duofm_kernel::mesh::{clean, normalize_unit_area};
use duofm_kernel::nn::block::{self, BlockTape, Scratch};
use duofm_kernel::nn::rng::Rng;
use duofm_kernel::nn::{diffusion, gradient_features, linear};
use duofm_kernel::nn::{DiffusionNet, Mode, NetConfig, ShapeInput, Tape};
use duofm_kernel::precompute::precompute;
use duofm_kernel::train::{dropout_seeds, TrainShape, Trainer};

/// Step for the layers with bounded third derivatives (linear, diffusion): central
/// differences err by `O(h²)` there, so a larger step keeps rounding error small.
const H_SMOOTH: f64 = 1e-4;
/// Step for the gradient features (large curvature: the gradient operators scale like one
/// over the edge length).
const H_SMALL: f64 = 1e-6;
/// Step for the map layers alone (smooth in features of unit scale; the loss carries
/// rounding noise near 1e-13 relative, so smaller steps lose digits).
const H_MAP: f64 = 1e-2;
/// Steps for anything with ReLUs (see [`check`]).
const H_KINKED: [f64; 3] = [1e-6, 5e-7, 2e-6];
const TOL: f64 = 1e-6;

fn faust(name: &str) -> Option<ShapeData> {
    let dir = common::data_dir()?;
    let r = common::read(&dir.join(format!("FAUST_r/shapes_test/{name}.off")));
    let (mut m, _) = clean(&r.mesh).unwrap();
    normalize_unit_area(&mut m).unwrap();
    Some(precompute(&m, 128, 20).unwrap())
}

/// The FAUST_r test pair tr_reg_080 → tr_reg_081 (`None` when the data is missing).
fn faust_pair() -> Option<(ShapeData, ShapeData)> {
    Some((faust("tr_reg_080")?, faust("tr_reg_081")?))
}

fn randv(rng: &mut Rng, n: usize, scale: f64) -> Vec<f64> {
    (0..n).map(|_| rng.uniform_in(-scale, scale)).collect()
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Checks `grad` of `f` at `x0` along two random unit directions with central differences
/// at each step in `steps`, taking the best step.
///
/// A function with ReLUs is only piecewise smooth: a difference whose step straddles a kink
/// is wrong by up to the kink's jump, however right the gradient is, and the full network
/// has ~10⁶ kinks. Rounding in the `f64` loss (about 1e-13 relative) rules out steps much
/// below 1e-6. So kinked functions are differenced at three nearby steps (a step that
/// crosses a kink disagrees with the others) and the best agreement must be within 1e-6;
/// a wrong gradient fails at every step. Smooth layers use one step.
fn check(
    what: &str,
    f: &mut dyn FnMut(&[f64]) -> f64,
    x0: &[f64],
    grad: &[f64],
    steps: &[f64],
    rng: &mut Rng,
) {
    for t in 0..2 {
        // A unit-length direction: the step in parameter space is then `h`.
        let mut u = randv(rng, x0.len(), 1.0);
        let norm = dot(&u, &u).sqrt();
        u.iter_mut().for_each(|v| *v /= norm);
        let an = dot(grad, &u);
        let mut best = f64::INFINITY;
        for &h in steps {
            let plus: Vec<f64> = x0.iter().zip(&u).map(|(x, d)| x + h * d).collect();
            let minus: Vec<f64> = x0.iter().zip(&u).map(|(x, d)| x - h * d).collect();
            let fd = (f(&plus) - f(&minus)) / (2.0 * h);
            let e = (fd - an).abs() / an.abs().max(1e-300);
            println!("{what} (direction {t}, h = {h:.0e}): analytic {an:.10e}, finite difference {fd:.10e}, relative error {e:.1e}");
            best = best.min(e);
        }
        assert!(best < TOL, "{what}: relative error {best:.2e}");
    }
}

fn input_of(s: &ShapeData) -> ShapeInput<f64> {
    ShapeInput::from_f64(&s.evecs, &s.evals, &s.mass, &s.grad_x, &s.grad_y).unwrap()
}

#[test]
fn layers_blocks_network_and_loss_match_finite_differences() {
    let Some((sa, sb)) = faust_pair() else {
        return;
    };
    let mut rng = Rng::new(42);
    let s = input_of(&sa);
    let n = s.n;
    let c = 16; // channels for the layer checks (the network check uses the full width)
    let mut work = vec![0.0f64; duofm_kernel::dense::gemm_req()];

    // Linear layer: L = Σ R ⊙ (X Wᵀ + b), with respect to [W, b, X].
    {
        let (inp, out) = (24, c);
        let x = randv(&mut rng, n * inp, 1.0);
        let w = randv(&mut rng, out * inp, 0.3);
        let b = randv(&mut rng, out, 0.3);
        let r = randv(&mut rng, n * out, 1.0);
        let mut y = vec![0.0; n * out];
        let mut wk = work.clone();
        let mut eval = |th: &[f64]| {
            let (w, rest) = th.split_at(out * inp);
            let (b, x) = rest.split_at(out);
            linear::forward(&[(x, inp)], n, w, Some(b), out, inp, &mut y, &mut wk).unwrap();
            dot(&y, &r)
        };
        let mut th = w.clone();
        th.extend(&b);
        th.extend(&x);
        let (mut dw, mut db, mut dx) = (vec![0.0; out * inp], vec![0.0; out], vec![0.0; n * inp]);
        linear::backward(
            &[(&x, inp)],
            None,
            n,
            &w,
            out,
            inp,
            &r,
            &mut dw,
            &mut db,
            &mut [Some(&mut dx)],
            false,
            &mut work,
        )
        .unwrap();
        let mut g = dw;
        g.extend(db);
        g.extend(dx);
        check("linear", &mut eval, &th, &g, &[H_SMOOTH], &mut rng);
    }

    // Learned spectral diffusion: with respect to [t, x].
    {
        let x = randv(&mut rng, n * c, 1.0);
        let t: Vec<f64> = (0..c).map(|_| rng.uniform_in(1e-4, 5e-2)).collect();
        let r = randv(&mut rng, n * c, 1.0);
        let s = &s;
        let run = move |th: &[f64], xs: &mut Vec<f64>| {
            let (mut xd, mut mx, mut ks) = (vec![0.0; n * c], vec![0.0; n * c], vec![0.0; s.k * c]);
            let mut wk = vec![0.0f64; duofm_kernel::dense::gemm_req()];
            let (t, x) = th.split_at(c);
            diffusion::forward(s, t, x, c, c, xs, &mut xd, c, &mut mx, &mut ks, &mut wk).unwrap();
            xd
        };
        let rr = r.clone();
        let mut eval = |th: &[f64]| dot(&run(th, &mut vec![0.0; s.k * c]), &rr);
        let mut th = t.clone();
        th.extend(&x);
        let mut xs0 = vec![0.0; s.k * c];
        run(&th, &mut xs0);
        let mut ks = vec![0.0; s.k * c];
        let (mut dt, mut dx, mut nc) = (vec![0.0; c], vec![0.0; n * c], vec![0.0; n * c]);
        diffusion::backward(
            s, &t, &xs0, c, &r, c, &mut dt, &mut dx, c, &mut ks, &mut nc, &mut work,
        )
        .unwrap();
        let mut g = dt;
        g.extend(dx);
        check("diffusion", &mut eval, &th, &g, &[H_SMOOTH], &mut rng);
    }

    // Gradient features: with respect to [A_re; A_im, x_d].
    {
        let xd = randv(&mut rng, n * c, 1.0);
        let wcat = randv(&mut rng, 2 * c * c, 0.5);
        let r = randv(&mut rng, n * c, 1.0);
        let s = &s;
        let run = move |th: &[f64]| {
            let (mut gxy, mut b, mut g) =
                (vec![0.0; 2 * n * c], vec![0.0; 2 * n * c], vec![0.0; n * c]);
            let mut wk = vec![0.0f64; duofm_kernel::dense::gemm_req()];
            let (w, x) = th.split_at(2 * c * c);
            let mut z = vec![0.0; 2 * n * c];
            gradient_features::forward(s, w, x, c, c, &mut gxy, &mut b, &mut g, c, &mut z, &mut wk)
                .unwrap();
            (gxy, b, g)
        };
        let rr = r.clone();
        let mut eval = |th: &[f64]| dot(&run(th).2, &rr);
        let mut th = wcat.clone();
        th.extend(&xd);
        let (gxy0, b0, g0) = run(&th);
        let (mut dw, mut dxd, mut dy, mut dz) = (
            vec![0.0; 2 * c * c],
            vec![0.0; n * c],
            vec![0.0; 4 * n * c],
            vec![0.0; 3 * n * c],
        );
        gradient_features::backward(
            s, &wcat, &xd, c, &gxy0, &b0, &g0, c, &r, c, c, &mut dw, &mut dxd, c, true, &mut dy,
            &mut dz, &mut work,
        )
        .unwrap();
        let mut gr = dw;
        gr.extend(dxd);
        check(
            "gradient features",
            &mut eval,
            &th,
            &gr,
            &[H_SMALL],
            &mut rng,
        );
    }

    // One block in training mode (dropout masks fixed by the seed): [block params, x].
    {
        let cfg = NetConfig {
            c_in: c,
            c_out: c,
            width: c,
            n_blocks: 1,
            mlp_hidden: vec![c, c],
            dropout: 0.5,
        };
        let mut net = DiffusionNet::<f64>::new(cfg.clone(), 3).unwrap();
        let lay = net.layout.blocks[0].clone();
        for tt in &mut net.params[lay.time..lay.time + c] {
            *tt = rng.uniform_in(1e-4, 5e-2);
        }
        let total = net.layout.total;
        let x = randv(&mut rng, n * c, 1.0);
        let r = randv(&mut rng, n * c, 1.0);
        let hidden = cfg.mlp_hidden.clone();
        let run = |th: &[f64]| {
            let mut bt = BlockTape::default();
            bt.prepare(n, s.k, c, &hidden);
            let mut sc = Scratch::default();
            sc.prepare(n, s.k, c, c, 1, true);
            let mut out = vec![0.0; n * c];
            let (p, x) = th.split_at(total);
            bt.x[..n * c].copy_from_slice(x);
            let mut rng = Rng::new(77);
            block::forward(
                &s,
                p,
                &lay,
                c,
                &mut bt,
                &mut sc,
                Some((0.5, &mut rng)),
                &mut out,
            )
            .unwrap();
            (dot(&out, &r), bt)
        };
        let mut eval = |th: &[f64]| run(th).0;
        let mut th = net.params.clone();
        th.extend(&x);
        let (_, bt) = run(&th);
        let mut grads = vec![0.0; total];
        let mut dx = vec![0.0; n * c];
        let mut sc2 = Scratch::default();
        sc2.prepare(n, s.k, c, c, 1, true);
        block::backward(
            &s,
            &net.params,
            &lay,
            c,
            &bt,
            Some(0.5),
            &mut sc2,
            &r,
            &mut grads,
            &mut dx,
        )
        .unwrap();
        grads.extend(dx);
        check(
            "block (train mode)",
            &mut eval,
            &th,
            &grads,
            &H_KINKED,
            &mut rng,
        );
    }

    // The whole DUO-FM network (full size, training mode) on WKS input: [params, input].
    let wk_a = wks(&sa.evals, &sa.evecs, n, &WksParams::default()).unwrap();
    let mut net = DiffusionNet::<f64>::new(NetConfig::default(), 5).unwrap();
    for b in net.layout.blocks.clone() {
        for tt in &mut net.params[b.time..b.time + 128] {
            *tt = rng.uniform_in(1e-4, 5e-2);
        }
    }
    let total = net.layout.total;
    {
        let r = randv(&mut rng, n * 128, 1.0);
        let mut tape = Tape::new();
        let mut out = vec![0.0; n * 128];
        let cfg = net.config.clone();
        let mut eval = |th: &[f64]| {
            let (p, x) = th.split_at(total);
            let nt = DiffusionNet::from_params(cfg.clone(), p.to_vec()).unwrap();
            nt.forward(&s, x, Mode::Train { seed: 9 }, &mut tape, &mut out)
                .unwrap();
            dot(&out, &r)
        };
        let mut th = net.params.clone();
        th.extend(&wk_a);
        let mut tape0 = Tape::new();
        let mut out0 = vec![0.0; n * 128];
        net.forward(&s, &wk_a, Mode::Train { seed: 9 }, &mut tape0, &mut out0)
            .unwrap();
        let mut grads = vec![0.0; total];
        let mut dinp = vec![0.0; n * 128];
        net.backward(&s, &wk_a, &mut tape0, &r, &mut grads, Some(&mut dinp))
            .unwrap();
        grads.extend(dinp);
        check(
            "whole network (train mode)",
            &mut eval,
            &th,
            &grads,
            &H_KINKED,
            &mut rng,
        );
    }

    // The complete loss: both networks, C and Q layers, ‖CCᵀ−I‖² + ‖QQᴴ−I‖².
    {
        let p = FmapParams::default();
        let sb_in = input_of(&sb);
        let wk_b = wks(&sb.evals, &sb.evecs, sb.n(), &WksParams::default()).unwrap();
        let ps = |d: &ShapeData| {
            let sg =
                spectral_gradient(&d.cevecs, d.cevals.len(), d.grad_c.as_ref().unwrap()).unwrap();
            PairShape::new(&d.evecs, &d.evals, &d.mass, sg, &d.cevals, &p).unwrap()
        };
        let (pa, pb) = (ps(&sa), ps(&sb));
        // The map layers and loss alone, with respect to the features (smooth); then the
        // same with the optional bijectivity term ‖C₁₂C₂₁ − I‖² (both solves) and with the
        // optional Laplacian-commutativity term ‖CΛ̂₁ − Λ̂₂C‖².
        for (pm, what) in [
            (p, "map layers C, Q and loss"),
            (
                FmapParams { w_bij: 0.7, ..p },
                "map layers C, Q and loss with the bijectivity term",
            ),
            (
                FmapParams { w_lap: 3.0, ..p },
                "map layers C, Q and loss with the commutativity term",
            ),
        ] {
            map_layers_check(&pa, &pb, pm, what, &mut rng);
        }
        let cfg = net.config.clone();
        let run = |th: &[f64]| {
            let (mut ta, mut tb) = (Tape::new(), Tape::new());
            let (mut fa, mut fb) = (vec![0.0; n * 128], vec![0.0; sb.n() * 128]);
            let nt = DiffusionNet::from_params(cfg.clone(), th.to_vec()).unwrap();
            nt.forward(&s, &wk_a, Mode::Train { seed: 1 }, &mut ta, &mut fa)
                .unwrap();
            nt.forward(&sb_in, &wk_b, Mode::Train { seed: 2 }, &mut tb, &mut fb)
                .unwrap();
            let l = pair_loss(&pa, &pb, &fa, &fb, 128, &p, None).unwrap().loss;
            (l, ta, tb, fa, fb)
        };
        let mut eval = |th: &[f64]| run(th).0;
        let (loss0, mut ta, mut tb, fa, fb) = run(&net.params);
        let (mut ga, mut gb) = (vec![0.0; n * 128], vec![0.0; sb.n() * 128]);
        let o = pair_loss(&pa, &pb, &fa, &fb, 128, &p, Some((&mut ga, &mut gb))).unwrap();
        assert_eq!(o.loss, loss0);
        println!("loss {:.6} (C {:.6}, Q {:.6})", o.loss, o.loss_c, o.loss_q);
        let mut grads = vec![0.0; total];
        net.backward(&s, &wk_a, &mut ta, &ga, &mut grads, None)
            .unwrap();
        net.backward(&sb_in, &wk_b, &mut tb, &gb, &mut grads, None)
            .unwrap();
        check(
            "complete DUO-FM loss",
            &mut eval,
            &net.params,
            &grads,
            &H_KINKED,
            &mut rng,
        );
        // The optional coupling term (after the checks above, so that it draws none of
        // their random directions).
        let pm = FmapParams {
            w_couple: 2.0,
            tau: 0.5,
            ..p
        };
        map_layers_check(
            &pa,
            &pb,
            pm,
            "map layers C, Q and loss with the coupling term",
            &mut rng,
        );
    }
}

/// The map layers and loss alone with respect to the features `[F₁, F₂]` (random, smooth)
/// against central differences.
fn map_layers_check(pa: &PairShape, pb: &PairShape, pm: FmapParams, what: &str, rng: &mut Rng) {
    let fa0 = randv(rng, pa.n * 128, 1.0);
    let fb0 = randv(rng, pb.n * 128, 1.0);
    let mut eval = |th: &[f64]| {
        let (a, b) = th.split_at(pa.n * 128);
        pair_loss(pa, pb, a, b, 128, &pm, None).unwrap().loss
    };
    let (mut ga, mut gb) = (vec![0.0; pa.n * 128], vec![0.0; pb.n * 128]);
    let o = pair_loss(pa, pb, &fa0, &fb0, 128, &pm, Some((&mut ga, &mut gb))).unwrap();
    assert_eq!(o.loss_bij > 0.0, pm.w_bij != 0.0);
    assert_eq!(o.loss_couple > 0.0, pm.w_couple != 0.0);
    assert!(o.loss_lap > 0.0);
    let total = o.loss_c
        + o.loss_q
        + pm.w_bij * o.loss_bij
        + pm.w_lap * o.loss_lap
        + pm.w_couple * o.loss_couple;
    assert!((o.loss - total).abs() <= 1e-12 * o.loss);
    let mut th = fa0.clone();
    th.extend(&fb0);
    ga.extend(gb);
    check(what, &mut eval, &th, &ga, &[H_MAP], rng);
}

/// The training step's gradient (f32 network, the output layer folded into the map layers'
/// projections, two threads) against the plain composition checked above: network
/// forward to the features, `pair_loss` with its feature gradient, network backward.
#[test]
fn training_step_gradient_is_the_composed_gradient() {
    let Some((sa, sb)) = faust_pair() else {
        return;
    };
    // DUO-FM's loss, and with the coupling term (the soft map in f32 on the features the
    // step forms, against `pair_loss`'s f64 soft map).
    for p in [
        FmapParams::default(),
        FmapParams {
            w_couple: 1.0,
            ..FmapParams::default()
        },
    ] {
        training_step_matches(&sa, &sb, p);
    }
}

fn training_step_matches(sa: &ShapeData, sb: &ShapeData, p: FmapParams) {
    let (ta, tb) = (
        TrainShape::new(sa, &p).unwrap(),
        TrainShape::new(sb, &p).unwrap(),
    );
    let net = DiffusionNet::<f32>::new(NetConfig::default(), 3).unwrap();
    let mut tr = Trainer::new(net.clone(), p);
    let seed = 11;
    let rep = tr.loss_and_gradient(&ta, &tb, seed).unwrap();
    let got = tr.gradient().to_vec();

    let [da, db] = dropout_seeds(seed);
    let d = net.config.c_out;
    let mut grads = vec![0.0f32; net.layout.total];
    let (mut tpa, mut tpb) = (Tape::new(), Tape::new());
    let (mut fa, mut fb) = (vec![0.0f32; ta.n() * d], vec![0.0f32; tb.n() * d]);
    net.forward(
        &ta.input,
        &ta.wks,
        Mode::Train { seed: da },
        &mut tpa,
        &mut fa,
    )
    .unwrap();
    net.forward(
        &tb.input,
        &tb.wks,
        Mode::Train { seed: db },
        &mut tpb,
        &mut fb,
    )
    .unwrap();
    let to64 = |v: &[f32]| v.iter().map(|&x| x as f64).collect::<Vec<f64>>();
    let (mut ga, mut gb) = (vec![0.0; ta.n() * d], vec![0.0; tb.n() * d]);
    let o = pair_loss(
        &ta.pair,
        &tb.pair,
        &to64(&fa),
        &to64(&fb),
        d,
        &p,
        Some((&mut ga, &mut gb)),
    )
    .unwrap();
    let to32 = |v: &[f64]| v.iter().map(|&x| x as f32).collect::<Vec<f32>>();
    net.backward(&ta.input, &ta.wks, &mut tpa, &to32(&ga), &mut grads, None)
        .unwrap();
    net.backward(&tb.input, &tb.wks, &mut tpb, &to32(&gb), &mut grads, None)
        .unwrap();
    let le = (rep.loss - o.loss).abs() / o.loss;
    println!(
        "training step (w_couple {}): loss {} vs {} (relative {le:.1e}; coupling {} vs {})",
        p.w_couple, rep.loss, o.loss, rep.loss_couple, o.loss_couple
    );
    assert_eq!(o.loss_couple > 0.0, p.w_couple != 0.0);
    assert!(le < 1e-5, "loss differs by {le:.2e}");
    // Tensor by tensor (a small tensor such as a bias would hide in a global norm).
    let mut worst = (0.0f64, String::new());
    for t in &net.layout.tensors {
        let r = t.offset..t.offset + t.len();
        let num: f64 = got[r.clone()]
            .iter()
            .zip(&grads[r.clone()])
            .map(|(&x, &y)| ((x - y) as f64).powi(2))
            .sum();
        let den: f64 = grads[r].iter().map(|&y| (y as f64).powi(2)).sum();
        let e = (num / den.max(1e-300)).sqrt();
        if e > worst.0 {
            worst = (e, t.name.clone());
        }
    }
    println!(
        "training step: worst tensor gradient relative error {:.1e} ({})",
        worst.0, worst.1
    );
    // Both sides round in f32 (the reference sums a bias gradient over 5 000 rows in f32,
    // ~1e-4 relative); a wrong term is off by O(1).
    assert!(
        worst.0 < 1e-3,
        "gradient of {} differs by {:.2e}",
        worst.1,
        worst.0
    );
}
