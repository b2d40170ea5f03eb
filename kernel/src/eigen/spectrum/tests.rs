//! The spectrum against dense solutions on small meshes.

use super::*;
use crate::geometry::{cotan_laplacian, mass_lumped, COTAN_DENOM_EPS};
use crate::mesh::shapes::demo_blob;
use alloc::format;
use alloc::vec::Vec;
use nalgebra::{DMatrix, SymmetricEigen};

fn dense_gen(a: &Csr<f64>, eps: f64, m: &[f64]) -> Vec<f64> {
    let n = a.nrows();
    let mut d = DMatrix::zeros(n, n);
    for i in 0..n {
        let (c, v) = a.row(i);
        for (&j, &x) in c.iter().zip(v) {
            d[(i, j)] = x / libm::sqrt(m[i] * m[j]);
        }
        d[(i, i)] += eps / m[i];
    }
    let mut ev: Vec<f64> = SymmetricEigen::new(d).eigenvalues.iter().copied().collect();
    ev.sort_by(|x, y| x.partial_cmp(y).unwrap());
    ev
}

#[test]
fn debug_blob() {
    let mesh = demo_blob(2);
    let l = cotan_laplacian(&mesh, COTAN_DENOM_EPS);
    let m = mass_lumped(&mesh);
    for (block, ncv, sigma) in [
        (1usize, 0usize, 1e-8),
        (1, 0, -1.0),
        (1, 100, -1.0),
        (4, 0, -1.0),
    ] {
        let mut p = SpectrumParams::diffusionnet(20);
        p.sigma = Some(sigma);
        p.lanczos.block = block;
        p.lanczos.ncv = ncv;
        p.retries = 0;
        let e = match generalized_smallest(&l, &m, &p) {
            Ok(e) => e,
            Err(err) => {
                std::println!("block {block}: {err}");
                continue;
            }
        };
        let d = dense_gen(&l, 1e-8, &m);
        let (res, orth) = accuracy(&l, 1e-8, &m, &e);
        let (rr, _) = residuals(&l, 1e-8, &m, &e, 0.0);
        std::println!(
            "{:?}",
            rr.iter().map(|x| format!("{x:.1e}")).collect::<Vec<_>>()
        );
        std::println!(
            "block {block} ncv {ncv} sigma {sigma}: restarts {} residual {res:e} orth {orth:e}",
            e.restarts
        );
        for j in 0..20 {
            std::println!("{block} {j} {} {}", e.values[j], d[j]);
        }
    }
}

#[test]
fn debug_block_lanczos() {
    use crate::eigen::{lanczos_largest, lanczos_req, LanczosParams, LinOp, ShiftInvert};
    let mesh = demo_blob(2);
    let l = cotan_laplacian(&mesh, COTAN_DENOM_EPS);
    let m = mass_lumped(&mesh);
    let n = l.nrows();
    let d = dense_gen(&l, 1e-8, &m);
    for (b, ncv) in [(1usize, 44usize), (2, 44), (4, 44), (4, 80)] {
        let op = ShiftInvert::new(LdltSymbolic::new(&l).unwrap(), &l, &m, -1.0, 1e-8).unwrap();
        let p = LanczosParams {
            block: b,
            ncv,
            max_restarts: 300,
            ..LanczosParams::default()
        };
        let k = 20;
        let (ns, nr) = lanczos_req::<f64>(n, k, &p, op.work_len(b)).unwrap();
        let mut w = alloc::vec![0.0; ns];
        let mut rw = alloc::vec![0.0; nr];
        let mut th = alloc::vec![0.0; k];
        let mut ve = alloc::vec![0.0; n * k];
        let r = lanczos_largest(&op, &m, k, &p, &mut th, &mut ve, &mut w, &mut rw);
        std::println!("b={b} ncv={ncv}: {:?}", r.map(|i| i.restarts));
        for q in [0usize, 5, 19] {
            std::println!("  {q}: {} vs {}", -1.0 + 1.0 / th[q], d[q]);
        }
    }
}
