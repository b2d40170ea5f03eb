//! LDLᴴ against direct residual checks on random Hermitian matrices (real and complex),
//! with and without a diagonal shift, single vectors and blocks.

use super::*;
use crate::scalar::Scalar;
use crate::sparse::{Csr, Triplets};
use alloc::vec::Vec;
use num_complex::Complex64;
use proptest::prelude::*;

struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

trait Rand: Scalar<Real = f64> {
    fn rand(r: &mut Rng) -> Self;
}
impl Rand for f64 {
    fn rand(r: &mut Rng) -> Self {
        r.next() - 0.5
    }
}
impl Rand for Complex64 {
    fn rand(r: &mut Rng) -> Self {
        Complex64::new(r.next() - 0.5, r.next() - 0.5)
    }
}

/// A random sparse Hermitian matrix, diagonally dominant (so definite) when `definite`,
/// otherwise with a diagonal of mixed sign.
fn random_hermitian<T: Rand>(n: usize, density: f64, seed: u64, definite: bool) -> Csr<T> {
    let mut r = Rng(seed | 1);
    let mut t = Triplets::new(n, n);
    let mut rowsum = alloc::vec![0.0; n];
    for i in 0..n {
        for j in 0..i {
            if r.next() < density {
                let v = T::rand(&mut r);
                t.push(i, j, v);
                t.push(j, i, v.conj());
                let a = libm::sqrt(v.abs2());
                rowsum[i] += a;
                rowsum[j] += a;
            }
        }
    }
    for i in 0..n {
        let sign = if definite || r.next() < 0.7 {
            1.0
        } else {
            -1.0
        };
        t.push(i, i, T::from_real(sign * (rowsum[i] + 0.1 + r.next())));
    }
    t.into_csr()
}

fn residual<T: Scalar<Real = f64>>(a: &Csr<T>, shift: Option<&[f64]>, x: &[T], b: &[T]) -> f64 {
    let mut y = alloc::vec![T::ZERO; x.len()];
    a.mul_vec(x, &mut y).unwrap();
    let mut worst = 0.0f64;
    let mut scale = 0.0f64;
    for i in 0..x.len() {
        let s = shift.map(|s| s[i]).unwrap_or(0.0);
        let r = y[i] + x[i].scale(s) - b[i];
        worst = worst.max(libm::sqrt(r.abs2()));
        scale = scale.max(libm::sqrt(b[i].abs2()));
    }
    worst / scale
}

fn check<T: Rand + Scalar<Real = f64>>(n: usize, density: f64, seed: u64, definite: bool) {
    let a = random_hermitian::<T>(n, density, seed, definite);
    let sym = LdltSymbolic::new(&a).unwrap();
    let mut r = Rng(seed ^ 0x55);
    let shift: Vec<f64> = (0..n).map(|_| r.next()).collect();
    let f = Ldlt::factor(sym, &a, Some(&shift)).unwrap();
    let b: Vec<T> = (0..n).map(|_| T::rand(&mut r)).collect();
    let mut x = b.clone();
    let mut work = alloc::vec![T::ZERO; f.solve_req(3)];
    f.solve_in_place(&mut x, &mut work).unwrap();
    assert!(residual(&a, Some(&shift), &x, &b) < 1e-10);
    // Block of 3 right-hand sides (row-major).
    let bb: Vec<T> = (0..3 * n).map(|_| T::rand(&mut r)).collect();
    let mut xb = bb.clone();
    f.solve_block_in_place(&mut xb, 3, &mut work).unwrap();
    for c in 0..3 {
        let xc: Vec<T> = (0..n).map(|i| xb[i * 3 + c]).collect();
        let bc: Vec<T> = (0..n).map(|i| bb[i * 3 + c]).collect();
        assert!(residual(&a, Some(&shift), &xc, &bc) < 1e-10);
    }
    // Every block width (the fixed-width copies for 1, 2, 4, 8 and the general one for 3)
    // sums in the same order: each column equals its single-vector solve, bit for bit.
    for b in [2usize, 3, 4, 8] {
        let rhs: Vec<T> = (0..b * n).map(|_| T::rand(&mut r)).collect();
        let mut blk = rhs.clone();
        let mut wb = alloc::vec![T::ZERO; f.solve_req(b)];
        f.solve_block_in_place(&mut blk, b, &mut wb).unwrap();
        for c in 0..b {
            let mut one: Vec<T> = (0..n).map(|i| rhs[i * b + c]).collect();
            f.solve_in_place(&mut one, &mut wb).unwrap();
            for i in 0..n {
                assert_eq!(blk[i * b + c], one[i], "block {b}, column {c}, row {i}");
            }
        }
    }
    // Column-major right-hand sides with a diagonal scaling: the same bits as scaling,
    // interleaving and the block solve.
    let sc: Vec<f64> = (0..n).map(|_| 1.0 + r.next().abs()).collect();
    let xc: Vec<T> = (0..3 * n).map(|_| T::rand(&mut r)).collect();
    let mut yc = alloc::vec![T::ZERO; 3 * n];
    f.solve_columns_scaled(&xc, &sc, &mut yc, 3, &mut work)
        .unwrap();
    let mut rm: Vec<T> = (0..3 * n)
        .map(|q| xc[(q % 3) * n + q / 3].scale(sc[q / 3]))
        .collect();
    f.solve_block_in_place(&mut rm, 3, &mut work).unwrap();
    for c in 0..3 {
        for i in 0..n {
            assert_eq!(yc[c * n + i], rm[i * 3 + c]);
        }
    }
    // Refactor without the shift, reusing the analysis.
    let mut f = f;
    f.refactor(&a, None).unwrap();
    let mut x = b.clone();
    f.solve_in_place(&mut x, &mut work).unwrap();
    assert!(residual(&a, None, &x, &b) < 1e-10);
    if definite {
        assert_eq!(f.negative_pivots(), 0);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 32, ..ProptestConfig::default() })]
    #[test]
    fn real_definite(n in 1usize..120, density in 0.0f64..0.2, seed in any::<u64>()) {
        check::<f64>(n, density, seed, true);
    }
    #[test]
    fn complex_definite(n in 1usize..120, density in 0.0f64..0.2, seed in any::<u64>()) {
        check::<Complex64>(n, density, seed, true);
    }
}

#[test]
fn indefinite_reports_inertia() {
    // diag(2, -1, 3) coupled weakly: two positive, one negative eigenvalue.
    let mut t = Triplets::new(3, 3);
    t.push(0, 0, 2.0);
    t.push(1, 1, -1.0);
    t.push(2, 2, 3.0);
    t.push(0, 1, 0.1);
    t.push(1, 0, 0.1);
    let a = t.into_csr();
    let f = Ldlt::factor(LdltSymbolic::new(&a).unwrap(), &a, None).unwrap();
    assert_eq!(f.negative_pivots(), 1);
}

#[test]
fn singular_pivot_is_an_error() {
    let mut t = Triplets::new(2, 2);
    t.push(0, 0, 1.0);
    t.push(0, 1, 1.0);
    t.push(1, 0, 1.0);
    t.push(1, 1, 1.0);
    let a = t.into_csr();
    let sym = LdltSymbolic::with_ordering(&a, alloc::vec![0, 1]).unwrap();
    assert!(matches!(
        Ldlt::factor(sym, &a, None),
        Err(crate::Error::SingularPivot { .. })
    ));
}

#[test]
fn mesh_laplacian_fill_is_moderate() {
    use crate::geometry::{cotan_laplacian, COTAN_DENOM_EPS};
    let m = crate::mesh::shapes::icosphere(4);
    let l = cotan_laplacian(&m, COTAN_DENOM_EPS);
    let sym = LdltSymbolic::new(&l).unwrap();
    let n = l.nrows();
    // Nested dissection on a 2562-vertex sphere: far below the O(n^1.5) of a banded order.
    assert!(sym.nnz_l() < 40 * n, "fill {} for n = {n}", sym.nnz_l());
    let shift = alloc::vec![1e-3; n];
    let f = Ldlt::factor(sym, &l, Some(&shift)).unwrap();
    assert_eq!(f.negative_pivots(), 0);
}

/// `L D Lᴴ` rebuilt densely from the stored factor equals `P (A + diag(shift)) Pᵀ`, and the
/// supernodes share their patterns (column `j` of supernode `f..l`: rows `j+1..l`, then the
/// rows below the supernode), for real and complex matrices with large fronts.
fn reconstruct<T: Rand + Scalar<Real = f64>>(n: usize, density: f64, seed: u64) {
    let a = random_hermitian::<T>(n, density, seed, true);
    let sym = LdltSymbolic::new(&a).unwrap();
    let s = &sym;
    for (q, w) in s.sn_start.windows(2).enumerate() {
        let (f, l) = (w[0], w[1]);
        assert!(f < l, "empty supernode {q}");
        let below = &s.row_idx[s.col_ptr[l - 1]..s.col_ptr[l]];
        for j in f..l {
            let col = &s.row_idx[s.col_ptr[j]..s.col_ptr[j + 1]];
            let want: Vec<u32> = (j + 1..l)
                .map(|r| r as u32)
                .chain(below.iter().copied())
                .collect();
            assert_eq!(col, &want[..], "column {j} of supernode {f}..{l}");
        }
    }
    let shift: Vec<f64> = (0..n).map(|i| 0.5 + (i % 3) as f64).collect();
    let fct = Ldlt::factor(sym.clone(), &a, Some(&shift)).unwrap();
    let mut ld = alloc::vec![T::ZERO; n * n];
    for j in 0..n {
        ld[j * n + j] = T::ONE;
        for p in sym.col_ptr[j]..sym.col_ptr[j + 1] {
            ld[sym.row_idx[p] as usize * n + j] = fct.values[p];
        }
    }
    let mut worst = 0.0f64;
    for i in 0..n {
        let (cols, vals) = a.row(sym.perm[i]);
        let mut row = alloc::vec![T::ZERO; n];
        for (&c, &v) in cols.iter().zip(vals) {
            row[sym.pinv[c]] += v;
        }
        row[i] += T::from_real(shift[sym.perm[i]]);
        for j in 0..n {
            let mut x = T::ZERO;
            for t in 0..=i.min(j) {
                x += ld[i * n + t].scale(fct.d[t]) * ld[j * n + t].conj();
            }
            worst = worst.max((x - row[j]).abs2().sqrt());
        }
    }
    assert!(worst < 1e-12, "|LDLᴴ − PAPᵀ| = {worst:e} (n = {n})");
}

#[test]
fn factor_reconstructs_the_matrix() {
    for (n, density, seed) in [
        (1, 0.0, 1),
        (7, 0.5, 2),
        (60, 0.05, 3),
        (90, 0.3, 4),
        (150, 0.02, 5),
    ] {
        reconstruct::<f64>(n, density, seed);
        reconstruct::<Complex64>(n, density, seed + 100);
    }
}
