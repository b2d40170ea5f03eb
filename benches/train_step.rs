//! Timing of DiffusionNet and of one DUO-FM training step on a pair of precomputed shapes.
//!
//! ```text
//! duofm spectrum A.off --out a.npz && duofm spectrum B.off --out b.npz
//! cargo bench --bench train_step -- a.npz b.npz [REPS]
//! ```
//! With `DUOFM_MODEL=M.safetensors` the network is that model (default: a fresh
//! initialisation). Prints: eval forward of shape A; forward+backward of shape A (training mode); the
//! map layers and loss with gradients; one full step (both shapes, maps, loss, backward,
//! Adam) on one thread and on two.

mod common;

use common::{arg_or, positional, shape};
use duofm_kernel::fmap::FmapParams;
use duofm_kernel::nn::{DiffusionNet, Mode, NetConfig, Tape};
use duofm_kernel::train::{TrainShape, Trainer};
use std::time::Instant;

fn best<F: FnMut()>(reps: usize, mut f: F) -> f64 {
    f();
    let mut b = f64::INFINITY;
    for _ in 0..reps {
        let t = Instant::now();
        f();
        b = b.min(t.elapsed().as_secs_f64());
    }
    b
}

fn main() {
    let args = positional(2, "cargo bench --bench train_step -- A.npz B.npz [REPS]");
    let reps: usize = arg_or(&args, 2, 5);
    let fm = FmapParams::default();
    let load = |p: &str| TrainShape::new(&shape(p), &fm).unwrap();
    let (a, b) = (load(&args[0]), load(&args[1]));
    println!("shapes: {} and {} vertices", a.n(), b.n());
    // DUOFM_MODEL=weights.safetensors times a trained network instead of a fresh one.
    let net = match std::env::var("DUOFM_MODEL") {
        Ok(p) => {
            DiffusionNet::<f32>::from_safetensors(&std::fs::read(&p).unwrap(), 0.5)
                .unwrap()
                .0
        }
        Err(_) => DiffusionNet::<f32>::new(NetConfig::default(), 0).unwrap(),
    };
    let mut tape = Tape::new();
    let mut out = vec![0.0f32; a.n() * 128];
    let t_eval = best(reps, || {
        net.forward(&a.input, &a.wks, Mode::Eval, &mut tape, &mut out)
            .unwrap();
    });
    let mut tape2 = Tape::with_threads(2);
    let t_eval2 = best(reps, || {
        net.forward(&a.input, &a.wks, Mode::Eval, &mut tape2, &mut out)
            .unwrap();
    });
    let mut grads = vec![0.0f32; net.layout.total];
    let dout = vec![1e-3f32; a.n() * 128];
    let t_fb = best(reps, || {
        net.forward(
            &a.input,
            &a.wks,
            Mode::Train { seed: 1 },
            &mut tape,
            &mut out,
        )
        .unwrap();
        net.backward(&a.input, &a.wks, &mut tape, &dout, &mut grads, None)
            .unwrap();
    });
    // Dense-product flops actually performed (multiply-adds × 2): per block the diffusion
    // (2nkc), the gradient features' `Z = x_d W_catᵀ` (2nc²) and the MLP
    // (3c·c + c·c + c·c = 5nc²); first and last layers 2nc².
    let (c, k) = (128.0, 128.0);
    let fl = |n: usize| {
        let n = n as f64;
        2.0 * (2.0 * n * c * c + 4.0 * (2.0 * n * k * c + 2.0 * n * c * c + 5.0 * n * c * c))
    };
    // Backward: the diffusion's two products, the gradient features' ∂W_cat and ∂Z W_cat
    // (2nc² each), the MLP's ∂X and ∂W (2 × 5nc²); ∂W of first and last layers, ∂X of the last.
    let fl_back = |n: usize| {
        let n = n as f64;
        2.0 * (3.0 * n * c * c + 4.0 * (2.0 * n * k * c + 4.0 * n * c * c + 10.0 * n * c * c))
    };
    println!(
        "eval forward (A)            {:8.1} ms   {:6.1} GFLOP/s",
        t_eval * 1e3,
        fl(a.n()) / t_eval / 1e9
    );
    println!(
        "eval forward (A), 2 threads {:8.1} ms   {:6.1} GFLOP/s",
        t_eval2 * 1e3,
        fl(a.n()) / t_eval2 / 1e9
    );
    println!(
        "forward+backward (A, train) {:8.1} ms   {:6.1} GFLOP/s",
        t_fb * 1e3,
        (fl(a.n()) + fl_back(a.n())) / t_fb / 1e9
    );
    // Both shapes forward + backward (training mode), no map layers, on two threads.
    let mut tb = Tape::new();
    let mut outb = vec![0.0f32; b.n() * 128];
    let mut gb = vec![0.0f32; net.layout.total];
    let doutb = vec![1e-3f32; b.n() * 128];
    let t_both = best(reps, || {
        std::thread::scope(|sc| {
            let h = sc.spawn(|| {
                net.forward(
                    &b.input,
                    &b.wks,
                    Mode::Train { seed: 2 },
                    &mut tb,
                    &mut outb,
                )
                .unwrap();
                net.backward(&b.input, &b.wks, &mut tb, &doutb, &mut gb, None)
                    .unwrap();
            });
            net.forward(
                &a.input,
                &a.wks,
                Mode::Train { seed: 1 },
                &mut tape,
                &mut out,
            )
            .unwrap();
            net.backward(&a.input, &a.wks, &mut tape, &dout, &mut grads, None)
                .unwrap();
            h.join().unwrap();
        })
    });
    println!(
        "forward+backward (A and B, 2 threads, no map layers) {:8.1} ms",
        t_both * 1e3
    );
    for (name, par) in [("1 thread", false), ("2 threads", true)] {
        let mut tr = Trainer::new(net.clone(), fm);
        tr.parallel = par;
        let mut s = 0;
        let t = best(reps, || {
            s += 1;
            tr.step(&a, &b, s).unwrap();
        });
        println!("training step, {name:<9}      {:8.1} ms", t * 1e3);
    }
}
