//! The spectrum against dense solutions on small meshes: one and several components,
//! boundaries, exact multiplicities, complex Hermitian, slicing on and off.

use super::*;
use crate::geometry::{
    connection_laplacian, cotan_laplacian, mass_lumped, mass_voronoi, polar_coordinates,
    COTAN_DENOM_EPS,
};
use crate::mesh::shapes::{demo_blob, grid, icosphere};
use crate::mesh::TriMesh;
use alloc::vec::Vec;
use nalgebra::{DMatrix, SymmetricEigen};
use num_complex::Complex64;

/// Dense generalized eigenvalues of `(A + εI, M)`, real or complex (real embedding).
fn dense_gen<T: Scalar<Real = f64>>(a: &Csr<T>, eps: f64, m: &[f64]) -> Vec<f64> {
    let n = a.nrows();
    let s = if T::COMPLEX { 2 } else { 1 };
    let mut d = DMatrix::zeros(s * n, s * n);
    for i in 0..n {
        let (c, v) = a.row(i);
        for (&j, x) in c.iter().zip(v) {
            let w = 1.0 / libm::sqrt(m[i] * m[j]);
            d[(i, j)] = x.re() * w;
            if T::COMPLEX {
                d[(n + i, n + j)] = x.re() * w;
                d[(i, n + j)] = -x.im() * w;
                d[(n + i, j)] = x.im() * w;
            }
        }
        d[(i, i)] += eps / m[i];
        if T::COMPLEX {
            d[(n + i, n + i)] += eps / m[i];
        }
    }
    let mut ev: Vec<f64> = SymmetricEigen::new(d).eigenvalues.iter().copied().collect();
    ev.sort_by(|x, y| x.partial_cmp(y).unwrap());
    ev.into_iter().step_by(s).collect()
}

fn check<T: Scalar<Real = f64>>(a: &Csr<T>, m: &[f64], p: &SpectrumParams, what: &str) {
    let e = generalized_smallest(a, m, p).unwrap_or_else(|err| panic!("{what}: {err}"));
    let d = dense_gen(a, p.diag_eps, m);
    let scale = d[p.k - 1].abs().max(1e-300);
    for j in 0..p.k {
        let expect = if p.clip_negative { d[j].max(0.0) } else { d[j] };
        let err = (e.values[j] - expect).abs();
        assert!(
            err <= 1e-9 * expect.abs() + 1e-11 * scale,
            "{what}: eigenvalue {j}: {} vs dense {expect}",
            e.values[j]
        );
    }
    let (res, orth) = accuracy(a, p.diag_eps, m, &e);
    if res >= 1e-8 {
        let (r, _) = residuals(a, p.diag_eps, m, &e, 0.0);
        std::println!(
            "{what}: {:?}",
            r.iter()
                .zip(&e.values)
                .map(|(x, l)| alloc::format!("{l:.3e}:{x:.1e}"))
                .collect::<Vec<_>>()
        );
    }
    assert!(res < 1e-8, "{what}: residual {res:e}");
    assert!(orth < 1e-10, "{what}: orthonormality {orth:e}");
}

#[test]
fn real_spectrum_matches_dense() {
    let mesh = demo_blob(2);
    let l = cotan_laplacian(&mesh, COTAN_DENOM_EPS);
    let m = mass_lumped(&mesh);
    for (k, block) in [(20, 1), (20, 4), (40, 4), (60, 2), (162, 4)] {
        let mut p = SpectrumParams::diffusionnet(k);
        p.lanczos.block = block;
        check(&l, &m, &p, &alloc::format!("blob k={k} b={block}"));
    }
}

#[test]
fn exact_multiplicities_components_and_boundaries() {
    // The icosphere has eigenvalue clusters of exact multiplicity (icosahedral symmetry).
    let s = icosphere(2);
    let l = cotan_laplacian(&s, COTAN_DENOM_EPS);
    let m = mass_lumped(&s);
    let p = SpectrumParams::diffusionnet(30);
    check(&l, &m, &p, "icosphere");
    // Three components (repeated zero eigenvalue), one with a boundary.
    let (mut v, mut f) = icosphere(1).into_parts();
    for (off, mesh) in [(3.0, icosphere(1)), (7.0, grid(4, 3))] {
        let base = v.len() as u32;
        let (v2, f2) = mesh.into_parts();
        v.extend(v2.iter().map(|p| [p[0] + off, p[1], p[2]]));
        f.extend(f2.iter().map(|t| t.map(|i| i + base)));
    }
    let mesh = TriMesh::new(v, f).unwrap();
    let l = cotan_laplacian(&mesh, COTAN_DENOM_EPS);
    let m = mass_lumped(&mesh);
    let e = generalized_smallest(&l, &m, &SpectrumParams::diffusionnet(12)).unwrap();
    assert!(
        e.values[..3].iter().all(|&x| x < 1e-5),
        "three near-zero eigenvalues: {:?}",
        &e.values[..4]
    );
    assert!(e.values[3] > 1e-2);
    check(
        &l,
        &m,
        &SpectrumParams::diffusionnet(12),
        "three components",
    );
    // A flat grid (boundary everywhere).
    let g = grid(9, 7);
    check(
        &cotan_laplacian(&g, COTAN_DENOM_EPS),
        &mass_lumped(&g),
        &SpectrumParams::diffusionnet(25),
        "grid",
    );
}

#[test]
fn complex_connection_spectrum_matches_dense() {
    for (mesh, k, what) in [
        (demo_blob(2), 20, "blob"),
        (grid(8, 6), 15, "grid"),
        (icosphere(2), 20, "sphere"),
    ] {
        let lc = connection_laplacian(&mesh, &polar_coordinates(&mesh, None));
        let mv = mass_voronoi(&mesh);
        check::<Complex64>(&lc, &mv, &SpectrumParams::connection(k), what);
    }
}

#[test]
fn tiny_and_invalid_inputs() {
    // A tetrahedron: n = 4, all eigenpairs.
    let v = alloc::vec![
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0]
    ];
    let t = TriMesh::new(v, alloc::vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]]).unwrap();
    let l = cotan_laplacian(&t, COTAN_DENOM_EPS);
    let m = mass_lumped(&t);
    check(&l, &m, &SpectrumParams::diffusionnet(4), "tet");
    assert!(generalized_smallest(&l, &m, &SpectrumParams::diffusionnet(5)).is_err());
    assert!(generalized_smallest(&l, &m, &SpectrumParams::diffusionnet(0)).is_err());
    let bad = alloc::vec![0.0; 4];
    assert!(generalized_smallest(&l, &bad, &SpectrumParams::diffusionnet(2)).is_err());
    // An iteration cap that cannot be met is a clear error, not a hang.
    let mesh = demo_blob(2);
    let mut p = SpectrumParams::diffusionnet(40);
    p.lanczos.max_restarts = 0;
    p.lanczos.ncv = 44;
    p.retries = 0;
    let r = generalized_smallest(
        &cotan_laplacian(&mesh, COTAN_DENOM_EPS),
        &mass_lumped(&mesh),
        &p,
    );
    assert!(
        matches!(r, Err(crate::Error::NoConvergence { .. })),
        "{r:?}"
    );
}

/// Regression (found by `cargo fuzz run spectrum`): a component whose matrix is a multiple
/// of the mass (one eigenvalue of full multiplicity), with explicit zero couplings.
#[test]
fn fully_degenerate_components() {
    use crate::sparse::Triplets;
    for n in [2usize, 3, 7, 19] {
        let mut t = Triplets::new(n, n);
        for i in 0..n {
            t.push(i, i, 0.0);
        }
        t.push(n - 1, 0, 0.0);
        t.push(0, n - 1, 0.0);
        let a = t.into_csr();
        let m = alloc::vec![1.0625; n];
        for k in [1usize, n.min(3)] {
            let e = generalized_smallest(&a, &m, &SpectrumParams::diffusionnet(k)).unwrap();
            let (res, orth) = accuracy(&a, 1e-8, &m, &e);
            assert!(
                res < 1e-8 && orth < 1e-10,
                "n={n} k={k}: residual {res:e} orth {orth:e} {:?}",
                e.values
            );
        }
    }
}

/// A weighted graph Laplacian: each edge `(i, j, w, φ)` couples `i` and `j` by
/// `−w·e^{iφ}` (the phase is dropped for real scalars) and adds `w` to both diagonals; any
/// vertex without an edge keeps a stored zero diagonal.
fn graph_laplacian<T: Scalar<Real = f64>>(n: usize, edges: &[(usize, usize, f64, f64)]) -> Csr<T> {
    let mut t = crate::sparse::Triplets::new(n, n);
    let mut diag = alloc::vec![0.0; n];
    for &(i, j, w, ph) in edges {
        let z = T::from_parts(w * libm::cos(ph), w * libm::sin(ph));
        t.push(i, j, -z);
        t.push(j, i, -z.conj());
        diag[i] += w;
        diag[j] += w;
    }
    for (i, &d) in diag.iter().enumerate() {
        t.push(i, i, T::from_real(d));
    }
    t.into_csr()
}

/// Residual below 1e-8 and `ΦᴴMΦ = I` to 1e-10 for each `k`.
fn assert_accurate<T: Scalar<Real = f64>>(
    a: &Csr<T>,
    m: &[f64],
    ks: &[usize],
    params: fn(usize) -> SpectrumParams,
) {
    for &k in ks {
        let p = params(k);
        let e = generalized_smallest(a, m, &p).unwrap();
        let (res, orth) = accuracy(a, p.diag_eps, m, &e);
        assert!(
            res < 1e-8 && orth < 1e-10,
            "k={k}: residual {res:e} orth {orth:e} {:?}",
            e.values
        );
    }
}

/// Regression (found by `cargo fuzz run spectrum`): an indefinite complex 2×2 component
/// (eigenvalues 0 and negative) among isolated zero vertices, nearest-zero selection.
#[test]
fn indefinite_complex_pair_with_isolated_vertices() {
    let a = graph_laplacian::<Complex64>(27, &[(18, 17, -1.125, -0.9)]);
    assert_accurate(
        &a,
        &[1.0625; 27],
        &[1, 2, 23, 27],
        SpectrumParams::connection,
    );
}

/// Regression (found by `cargo fuzz run spectrum`): couplings of both signs give a trace
/// of zero, so the trace said nothing about where the spectrum lies.
#[test]
fn zero_trace_indefinite_component() {
    let a =
        graph_laplacian::<Complex64>(37, &[(33, 1, -1.0 / 16.0, 0.7), (33, 15, 1.0 / 16.0, -0.2)]);
    assert_accurate(&a, &[1.0625; 37], &[3, 18, 37], SpectrumParams::connection);
}

/// Regression (found by `cargo fuzz run spectrum`): negative-semidefinite complex
/// components (all couplings negative), nearest-zero selection.
#[test]
fn negative_semidefinite_complex_components() {
    let edges = [
        (22, 10, -3.0, -2.0),
        (25, 21, -1.0, -1.0),
        (20, 21, -1.0, 89.0),
        (10, 35, -72.0, 89.0),
        (28, 19, -2.0, 1.0),
    ]
    .map(|(i, j, a, b): (usize, usize, f64, f64)| (i, j, a / 16.0, b / 20.0));
    let a = graph_laplacian::<Complex64>(39, &edges);
    assert_accurate(&a, &[1.0625; 39], &[1, 5, 39], SpectrumParams::connection);
}

/// Regression (found by `cargo fuzz run spectrum`): stored zero couplings joined vertices
/// into one "component" whose near-null space (eigenvalues ε/m_i, nearly equal) then
/// mixed; components now follow nonzero entries only.
#[test]
fn stored_zeros_do_not_join_components() {
    let edges = [
        (15, 0, 0.0, 0.0),
        (0, 14, 6.75, 0.0),
        (12, 1, 0.0, 0.0),
        (2, 0, 0.0, 0.0),
        (12, 0, 0.0, 0.0),
        (11, 0, 0.0, 0.0),
    ];
    let a = graph_laplacian::<f64>(27, &edges);
    let mut m = alloc::vec![1.0625; 27];
    m[0] = 1.0 + 147.0 / 16.0;
    m[1] = 1.0 + 91.0 / 16.0;
    assert_accurate(&a, &m, &[11], SpectrumParams::diffusionnet);
}

/// The interior-shift path on its own (not just through the fallback chain): all `k`
/// smallest eigenvalues against the dense solver, residuals and `M`-orthonormality after
/// the Rayleigh–Ritz step; and the public entry point with the path on and off agrees.
#[test]
fn interior_shift_matches_dense_and_the_shift_below() {
    let mesh = demo_blob(3);
    let l = cotan_laplacian(&mesh, COTAN_DENOM_EPS);
    let m = mass_lumped(&mesh);
    let n = m.len();
    let k = 64;
    assert!(n >= 4 * k, "{n}");
    let p = SpectrumParams::diffusionnet(k);
    let eps = p.diag_eps;
    let sym = LdltSymbolic::new(&l).unwrap();
    let tr_a: f64 = (0..n).map(|i| l.get(i, i).unwrap()).sum();
    let sigma0 = -0.3 * (k as f64 / n as f64) * tr_a / m.iter().sum::<f64>();
    let (_, neg) = factor_at(&sym, &l, &m, sigma0, eps).unwrap();
    assert_eq!(neg, 0);
    let scale = tr_a / m.iter().sum::<f64>();
    let (values, vecs, _, counted) = solve_split(&sym, &l, &m, k, eps, sigma0, scale, &p).unwrap();
    // The inertia count made beside the residual check lies above every pair found and
    // counts them all.
    let (c, below) = counted.unwrap();
    assert!(values.iter().all(|&v| v <= c) && below == k, "{c} {below}");
    let d = dense_gen(&l, eps, &m);
    for j in 0..k {
        assert!(
            (values[j] - d[j]).abs() <= 1e-9 * d[j].abs() + 1e-11 * d[k - 1],
            "eigenvalue {j}: {} vs dense {}",
            values[j],
            d[j]
        );
    }
    assert!(max_residual(&l, eps, &m, &values, &vecs, 1) <= VERIFY_TOL);
    // Two threads (with the `parallel` feature) split the work, not the arithmetic: the
    // same bits.
    let p2 = SpectrumParams {
        threads: 2,
        lanczos: super::super::lanczos::LanczosParams {
            threads: 2,
            ..p.lanczos
        },
        ..p
    };
    let (values2, vecs2, _, _) = solve_split(&sym, &l, &m, k, eps, sigma0, scale, &p2).unwrap();
    assert_eq!(values, values2);
    assert_eq!(vecs, vecs2);
    for i in 0..k {
        for j in 0..=i {
            let g: f64 = (0..n)
                .map(|r| vecs[i * n + r] * m[r] * vecs[j * n + r])
                .sum();
            let want = if i == j { 1.0 } else { 0.0 };
            assert!((g - want).abs() < 1e-10, "ΦᵀMΦ[{i},{j}] = {g}");
        }
    }
    let on = generalized_smallest(&l, &m, &p).unwrap();
    let off = generalized_smallest(
        &l,
        &m,
        &SpectrumParams {
            interior_shift: false,
            ..p
        },
    )
    .unwrap();
    for j in 0..k {
        assert!(
            (on.values[j] - off.values[j]).abs() <= 1e-9 * off.values[j].abs() + 1e-11 * d[k - 1],
            "{j}: {} vs {}",
            on.values[j],
            off.values[j]
        );
    }
}

/// The interior-shift path polishes a single complex vector with a Ritz step kept
/// orthogonal to the others (the only complex case the Rayleigh–Ritz step takes): a
/// spoiled eigenvector comes back accurate, `M`-orthogonal to the kept ones.
#[test]
fn polishing_one_complex_vector() {
    let mesh = icosphere(2);
    let lc = connection_laplacian(&mesh, &polar_coordinates(&mesh, None));
    let mv = mass_voronoi(&mesh);
    let (n, k) = (mv.len(), 6);
    let p = SpectrumParams {
        interior_shift: false,
        ..SpectrumParams::connection(k)
    };
    let e = generalized_smallest(&lc, &mv, &p).unwrap();
    // Column-major copies; the last column gets high-frequency noise (what the rounding of
    // indefinite solves leaves): (M⁻¹A)² of a pseudo-random vector, of relative size 1e-6.
    let col = |j: usize| -> Vec<Complex64> { (0..n).map(|i| e.vectors[i * k + j]).collect() };
    let keep: Vec<Complex64> = (0..k - 1).flat_map(col).collect();
    let mut noise: Vec<Complex64> = (0..n)
        .map(|i| Complex64::new((0.7 * i as f64).sin(), (1.3 * i as f64).cos()))
        .collect();
    let mut tmp = alloc::vec![Complex64::new(0.0, 0.0); n];
    for _ in 0..2 {
        lc.mul_vec(&noise, &mut tmp).unwrap();
        for i in 0..n {
            noise[i] = tmp[i] / mv[i];
        }
    }
    let scale = 1e-6 / noise.iter().map(|z| z.norm()).fold(0.0f64, f64::max);
    let mut rough = col(k - 1);
    for (v, z) in rough.iter_mut().zip(&noise) {
        *v += z * scale;
    }
    let lam = e.values[k - 1];
    let before = max_residual(&lc, 0.0, &mv, &[lam], &rough, 1);
    let sym = LdltSymbolic::new(&lc).unwrap();
    let (op, neg) = factor_at(&sym, &lc, &mv, -0.05 * e.values[k - 1].abs(), 0.0).unwrap();
    assert_eq!(neg, 0);
    let (mu, v) = crate::eigen::refine::refine(&op, &lc, 0.0, &mv, &rough, 1, &keep, 1).unwrap();
    let after = max_residual(&lc, 0.0, &mv, &mu, &v, 1);
    // One step damps a component along φ_e by about λ_k / λ_e (λ_max / λ_k is small on
    // this 162-vertex sphere).
    assert!(after < 0.2 * before, "residual {before:.2e} -> {after:.2e}");
    assert!(
        (mu[0] - lam).abs() <= 1e-10 * lam.abs(),
        "{} vs {lam}",
        mu[0]
    );
    for j in 0..k - 1 {
        let g: Complex64 = (0..n).map(|i| keep[j * n + i].conj() * v[i] * mv[i]).sum();
        assert!(g.norm() < 1e-12, "against {j}: {g}");
    }
    // Several complex vectors are refused (the small Gram matrices are formed real).
    assert!(crate::eigen::refine::refine(&op, &lc, 0.0, &mv, &keep[..2 * n], 2, &[], 1).is_err());
}

#[test]
fn a_shared_analysis_gives_the_same_pairs() {
    // The Laplacian and the connection Laplacian of a mesh share their pattern: one
    // analysis fits both, gives the very same results, and one of another pattern (or a
    // matrix in several components) is not used.
    let mesh = icosphere(2);
    let l = cotan_laplacian(&mesh, COTAN_DENOM_EPS);
    let m = mass_lumped(&mesh);
    let lc = connection_laplacian(&mesh, &polar_coordinates(&mesh, None));
    let mv = mass_voronoi(&mesh);
    let analysis = LdltSymbolic::new(&l).unwrap();
    assert!(analysis.fits(&l) && analysis.fits(&lc));
    let pr = SpectrumParams::diffusionnet(20);
    let pc = SpectrumParams::connection(20);
    let r0 = generalized_smallest(&l, &m, &pr).unwrap();
    let r1 = generalized_smallest_with(&l, &m, &pr, Some(&analysis)).unwrap();
    assert_eq!(r0, r1);
    let c0 = generalized_smallest(&lc, &mv, &pc).unwrap();
    let c1 = generalized_smallest_with(&lc, &mv, &pc, Some(&analysis)).unwrap();
    assert_eq!(c0, c1);
    // Another pattern: refused by `fits`, and the solver makes its own analysis.
    let other = icosphere(1);
    let lo = cotan_laplacian(&other, COTAN_DENOM_EPS);
    let mo = mass_lumped(&other);
    assert!(!analysis.fits(&lo));
    let o0 = generalized_smallest(&lo, &mo, &pr).unwrap();
    let o1 = generalized_smallest_with(&lo, &mo, &pr, Some(&analysis)).unwrap();
    assert_eq!(o0, o1);
    // Same size, different pattern: the edge from vertex 0 to its last neighbour dropped.
    let far = *l.row(0).0.last().unwrap();
    let mut t = crate::sparse::Triplets::new(l.nrows(), l.ncols());
    for i in 0..l.nrows() {
        let (c, v) = l.row(i);
        for (&j, &x) in c.iter().zip(v) {
            if (i, j) != (0, far) && (i, j) != (far, 0) {
                t.push(i, j, x);
            }
        }
    }
    assert!(!analysis.fits(&t.into_csr()));
}
