//! The Lanczos iteration runs entirely in caller-provided memory: with the operator
//! factored and the workspace sized by `lanczos_req`, `lanczos_largest` performs no heap
//! allocation (counted by a global allocator), for real and complex scalars.

use duofm_kernel::eigen::{lanczos_largest, lanczos_req, LanczosParams, LinOp, ShiftInvert};
use duofm_kernel::geometry::{
    connection_laplacian, cotan_laplacian, mass_lumped, mass_voronoi, polar_coordinates,
    COTAN_DENOM_EPS,
};
use duofm_kernel::mesh::shapes::demo_blob;
use duofm_kernel::scalar::Scalar;
use duofm_kernel::sparse::{Csr, LdltSymbolic};
use duofm_kernel::Complex64;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

// Per thread, so tests running in parallel do not count each other's allocations.
thread_local! {
    static COUNT: Cell<usize> = const { Cell::new(0) };
    static ARMED: Cell<bool> = const { Cell::new(false) };
}

fn count() {
    if ARMED.with(|a| a.get()) {
        COUNT.with(|c| c.set(c.get() + 1));
    }
}

fn arm() {
    COUNT.with(|c| c.set(0));
    ARMED.with(|a| a.set(true));
}

/// Disarms and returns the number of allocations since [`arm`].
fn disarm() -> usize {
    ARMED.with(|a| a.set(false));
    COUNT.with(|c| c.get())
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, s: usize) -> *mut u8 {
        count();
        unsafe { System.realloc(p, l, s) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn run<T: Scalar<Real = f64>>(
    a: &Csr<T>,
    mass: &[f64],
    k: usize,
    block: usize,
    restarts_expected: bool,
) {
    let n = a.nrows();
    let op = ShiftInvert::new(LdltSymbolic::new(a).unwrap(), a, mass, -1.0, 1e-8).unwrap();
    // A small basis forces restarts, so the restart path is covered too.
    let p = LanczosParams {
        block,
        ncv: 2 * k,
        ..LanczosParams::default()
    };
    let (ns, nr) = lanczos_req::<T>(n, k, &p, op.work_len(block)).unwrap();
    let mut work = vec![T::ZERO; ns];
    let mut rwork = vec![0.0; nr];
    let mut theta = vec![0.0; k];
    let mut vecs = vec![T::ZERO; n * k];
    arm();
    let info = lanczos_largest(
        &op,
        mass,
        k,
        &p,
        &mut theta,
        &mut vecs,
        &mut work,
        &mut rwork,
        &[],
    );
    let allocations = disarm();
    let info = info.unwrap();
    assert_eq!(allocations, 0, "allocations inside the Lanczos iteration");
    if restarts_expected {
        assert!(
            info.restarts > 0,
            "the test should exercise restarts: {info:?}"
        );
    }
}

#[test]
fn lanczos_iteration_does_not_allocate() {
    let mesh = demo_blob(3);
    let l = cotan_laplacian(&mesh, COTAN_DENOM_EPS);
    run(&l, &mass_lumped(&mesh), 30, 4, true);
    run(&l, &mass_lumped(&mesh), 30, 1, true);
    let lc = connection_laplacian(&mesh, &polar_coordinates(&mesh, None));
    run::<Complex64>(&lc, &mass_voronoi(&mesh), 20, 1, true);
}

/// After a warm-up call has sized the tape, DiffusionNet's forward and backward passes
/// (training mode, with dropout) allocate nothing, and neither does an Adam step.
#[test]
fn diffusionnet_forward_backward_and_adam_do_not_allocate_after_warm_up() {
    use duofm_kernel::nn::{Adam, DiffusionNet, Mode, NetConfig, ShapeInput, Tape};
    use duofm_kernel::precompute::precompute;
    let m = demo_blob(3);
    let d = precompute(&m, 32, 0).unwrap();
    let s = ShapeInput::<f32>::from_f64(&d.evecs, &d.evals, &d.mass, &d.grad_x, &d.grad_y).unwrap();
    let cfg = NetConfig {
        c_in: 16,
        c_out: 8,
        width: 16,
        n_blocks: 2,
        mlp_hidden: vec![16, 16],
        dropout: 0.5,
    };
    let mut net = DiffusionNet::<f32>::new(cfg, 1).unwrap();
    let n = s.n;
    let x: Vec<f32> = (0..n * 16).map(|i| ((i * 37) % 11) as f32 * 0.1).collect();
    let dout = vec![0.01f32; n * 8];
    let mut out = vec![0.0f32; n * 8];
    let mut grads = vec![0.0f32; net.layout.total];
    let mut tape = Tape::new();
    let mut adam = Adam::new(net.layout.total);
    for step in 0..3u64 {
        if step == 1 {
            arm();
        }
        net.forward(&s, &x, Mode::Train { seed: step }, &mut tape, &mut out)
            .unwrap();
        net.backward(&s, &x, &mut tape, &dout, &mut grads, None)
            .unwrap();
        adam.step(&mut net.params, &grads).unwrap();
        net.clamp_times();
    }
    assert_eq!(disarm(), 0, "allocations after warm-up");
}
