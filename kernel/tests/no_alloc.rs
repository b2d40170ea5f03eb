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
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

struct Counting;
static COUNT: AtomicUsize = AtomicUsize::new(0);
static ARMED: AtomicBool = AtomicBool::new(false);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        if ARMED.load(Ordering::SeqCst) {
            COUNT.fetch_add(1, Ordering::SeqCst);
        }
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, s: usize) -> *mut u8 {
        if ARMED.load(Ordering::SeqCst) {
            COUNT.fetch_add(1, Ordering::SeqCst);
        }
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
    COUNT.store(0, Ordering::SeqCst);
    ARMED.store(true, Ordering::SeqCst);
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
    ARMED.store(false, Ordering::SeqCst);
    let info = info.unwrap();
    assert_eq!(
        COUNT.load(Ordering::SeqCst),
        0,
        "allocations inside the Lanczos iteration"
    );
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
