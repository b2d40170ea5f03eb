//! Sparse × dense products `Y (+)= A X` for a CSR matrix `A` and row-major `X` (`n × c`),
//! used for the gradient operators (`∇_x x_d`, `∇_y x_d`) and their transposes in the
//! backward pass. Each output row is a sum of scaled input rows, a loop the compiler
//! vectorises over the `c` channels. [`spmm_pair`], [`spmm_complex`] and [`spmm_add2`]
//! apply two matrices with one sparsity pattern (`∇_x` and `∇_y` share theirs) in one pass
//! over it; [`spmm_complex`] treats them as the real and imaginary parts of one complex
//! matrix.

use crate::error::{Error, Result};
use crate::multiversion::multiversion;
use crate::nn::NnFloat;
use crate::sparse::Csr;

multiversion! {
    /// `y[i, :] (+)= Σ_j a_ij x[j, :]`; `x` has `a.ncols()` rows of width `c` (stride `ldx`),
    /// `y` has `a.nrows()` rows (stride `ldy`).
    pub fn spmm<T: NnFloat>(
        a: &Csr<T>, x: &[T], ldx: usize, c: usize, y: &mut [T], ldy: usize, accumulate: bool,
    ) -> Result<()> => spmm_impl
}

multiversion! {
    /// Forward pair: `ya = A x` and `yb = B x` in one pass over the shared pattern (`a` and
    /// `b` must satisfy [`same_pattern`]). `x` has stride `ldx`, the outputs stride `c`.
    pub fn spmm_pair<T: NnFloat>(
        a: &Csr<T>, b: &Csr<T>, x: &[T], ldx: usize, c: usize, ya: &mut [T], yb: &mut [T],
    ) -> Result<()> => spmm_pair_impl
}

multiversion! {
    /// Complex product `y = (A + i σB) z` with `σ = −1` if `conj` (`Aᵀ − i Bᵀ` is the
    /// adjoint of `A + i B` when `a`, `b` are the transposes), else `+1`. Rows of `z`
    /// (`a.ncols()` of them, stride `2c`) and of `y` (`a.nrows()`, stride `ldy ≥ 2c`) hold
    /// `c` real parts followed by `c` imaginary parts:
    /// `y_re = A z_re − σB z_im`, `y_im = σB z_re + A z_im`.
    /// `a` and `b` must satisfy [`same_pattern`].
    pub fn spmm_complex<T: NnFloat>(
        a: &Csr<T>, b: &Csr<T>, conj: bool, z: &[T], c: usize, y: &mut [T], ldy: usize,
    ) -> Result<()> => spmm_complex_impl
}

multiversion! {
    /// Backward pair: `y += A xa + B xb` (`accumulate`) or `y = A xa + B xb` in one pass over
    /// the shared pattern (`a` and `b` must satisfy [`same_pattern`]). `xa`, `xb` have
    /// stride `c`, `y` stride `ldy`.
    pub fn spmm_add2<T: NnFloat>(
        a: &Csr<T>, b: &Csr<T>, xa: &[T], xb: &[T], c: usize, y: &mut [T], ldy: usize,
        accumulate: bool,
    ) -> Result<()> => spmm_add2_impl
}

fn check_operands<T: NnFloat>(
    a: &Csr<T>,
    x: &[T],
    ldx: usize,
    c: usize,
    y: &[T],
    ldy: usize,
) -> Result<()> {
    let (nr, nc) = (a.nrows(), a.ncols());
    if (nc > 0 && x.len() < (nc - 1) * ldx + c) || (nr > 0 && y.len() < (nr - 1) * ldy + c) {
        return Err(Error::ShapeMismatch {
            what: "spmm operand",
            expected: nc * c,
            got: x.len(),
        });
    }
    Ok(())
}

/// The body of [`spmm`].
#[inline(always)]
fn spmm_impl<T: NnFloat>(
    a: &Csr<T>,
    x: &[T],
    ldx: usize,
    c: usize,
    y: &mut [T],
    ldy: usize,
    accumulate: bool,
) -> Result<()> {
    check_operands(a, x, ldx, c, y, ldy)?;
    let (ip, ix, data) = (a.indptr(), a.indices(), a.data());
    for i in 0..a.nrows() {
        let yi = &mut y[i * ldy..i * ldy + c];
        if !accumulate {
            yi.fill(T::ZERO);
        }
        for p in ip[i]..ip[i + 1] {
            let v = data[p];
            let xj = &x[ix[p] * ldx..ix[p] * ldx + c];
            for (o, &s) in yi.iter_mut().zip(xj) {
                *o += v * s;
            }
        }
    }
    Ok(())
}

/// Whether two CSR matrices have the same shape and sparsity pattern (then
/// [`spmm_pair`] applies both at once).
pub fn same_pattern<T: crate::scalar::Scalar>(a: &Csr<T>, b: &Csr<T>) -> bool {
    a.nrows() == b.nrows()
        && a.ncols() == b.ncols()
        && a.indptr() == b.indptr()
        && a.indices() == b.indices()
}

/// The body of [`spmm_pair`].
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn spmm_pair_impl<T: NnFloat>(
    a: &Csr<T>,
    b: &Csr<T>,
    x: &[T],
    ldx: usize,
    c: usize,
    ya: &mut [T],
    yb: &mut [T],
) -> Result<()> {
    if !same_pattern(a, b) {
        return Err(Error::InvalidParameter {
            what: "spmm_pair: the two matrices differ in sparsity pattern",
        });
    }
    check_operands(a, x, ldx, c, ya, c)?;
    check_operands(a, x, ldx, c, yb, c)?;
    let (ip, ix, da, db) = (a.indptr(), a.indices(), a.data(), b.data());
    for i in 0..a.nrows() {
        let r = i * c..i * c + c;
        let (ra, rb) = (&mut ya[r.clone()], &mut yb[r.clone()]);
        ra.fill(T::ZERO);
        rb.fill(T::ZERO);
        for p in ip[i]..ip[i + 1] {
            let (va, vb) = (da[p], db[p]);
            let xj = &x[ix[p] * ldx..ix[p] * ldx + c];
            for ((oa, ob), &s) in ra.iter_mut().zip(rb.iter_mut()).zip(xj) {
                *oa += va * s;
                *ob += vb * s;
            }
        }
    }
    Ok(())
}

/// The body of [`spmm_complex`].
#[inline(always)]
fn spmm_complex_impl<T: NnFloat>(
    a: &Csr<T>,
    b: &Csr<T>,
    conj: bool,
    z: &[T],
    c: usize,
    y: &mut [T],
    ldy: usize,
) -> Result<()> {
    if !same_pattern(a, b) {
        return Err(Error::InvalidParameter {
            what: "spmm_complex: the two matrices differ in sparsity pattern",
        });
    }
    let w = 2 * c;
    if ldy < w {
        return Err(Error::InvalidParameter {
            what: "spmm_complex: output stride below 2c",
        });
    }
    check_operands(a, z, w, w, y, ldy)?;
    let sign = if conj { -T::ONE } else { T::ONE };
    let (ip, ix, da, db) = (a.indptr(), a.indices(), a.data(), b.data());
    for i in 0..a.nrows() {
        let (yr, yi) = y[i * ldy..i * ldy + w].split_at_mut(c);
        yr.fill(T::ZERO);
        yi.fill(T::ZERO);
        for p in ip[i]..ip[i + 1] {
            let (va, vb, j) = (da[p], sign * db[p], ix[p]);
            let (zr, zi) = z[j * w..j * w + w].split_at(c);
            for (((or, oi), &sr), &si) in yr.iter_mut().zip(yi.iter_mut()).zip(zr).zip(zi) {
                *or += va * sr - vb * si;
                *oi += vb * sr + va * si;
            }
        }
    }
    Ok(())
}

/// The body of [`spmm_add2`].
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn spmm_add2_impl<T: NnFloat>(
    a: &Csr<T>,
    b: &Csr<T>,
    xa: &[T],
    xb: &[T],
    c: usize,
    y: &mut [T],
    ldy: usize,
    accumulate: bool,
) -> Result<()> {
    if !same_pattern(a, b) {
        return Err(Error::InvalidParameter {
            what: "spmm_add2: the two matrices differ in sparsity pattern",
        });
    }
    check_operands(a, xa, c, c, y, ldy)?;
    check_operands(a, xb, c, c, y, ldy)?;
    let (ip, ix, da, db) = (a.indptr(), a.indices(), a.data(), b.data());
    for i in 0..a.nrows() {
        let yi = &mut y[i * ldy..i * ldy + c];
        if !accumulate {
            yi.fill(T::ZERO);
        }
        for p in ip[i]..ip[i + 1] {
            let (va, vb, j) = (da[p], db[p], ix[p]);
            let (xj, zj) = (&xa[j * c..j * c + c], &xb[j * c..j * c + c]);
            for ((o, &s), &t) in yi.iter_mut().zip(xj).zip(zj) {
                *o += va * s + vb * t;
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use alloc::vec;
    use alloc::vec::Vec;

    #[test]
    fn pairs_match_single_products() {
        // 3 × 4 pattern shared by a and b.
        let ip = vec![0, 2, 3, 5];
        let ix = vec![0, 3, 1, 2, 3];
        let a =
            Csr::from_parts(3, 4, ip.clone(), ix.clone(), vec![1.0, -2.0, 0.5, 3.0, 1.5]).unwrap();
        let b = Csr::from_parts(3, 4, ip, ix, vec![0.25, 4.0, -1.0, 2.0, -0.5]).unwrap();
        let c = 3;
        let x: Vec<f64> = (0..4 * c).map(|i| (i as f64 * 0.7).sin()).collect();
        let z: Vec<f64> = (0..4 * c).map(|i| (i as f64 * 1.3).cos()).collect();
        let (mut ra, mut rb) = (vec![0.0; 3 * c], vec![0.0; 3 * c]);
        spmm(&a, &x, c, c, &mut ra, c, false).unwrap();
        spmm(&b, &x, c, c, &mut rb, c, false).unwrap();
        let (mut ya, mut yb) = (vec![9.0; 3 * c], vec![9.0; 3 * c]);
        assert!(spmm_pair(&a, &b, &x, c, c, &mut ya, &mut [0.0; 2]).is_err());
        spmm_pair(&a, &b, &x, c, c, &mut ya, &mut yb).unwrap();
        assert_eq!(ya, ra);
        assert_eq!(yb, rb);
        // (A ± iB) z with z = x + i z' (rows of 2c), against four real products.
        let zc: Vec<f64> = (0..4)
            .flat_map(|j| {
                x[j * c..j * c + c]
                    .iter()
                    .chain(&z[j * c..j * c + c])
                    .copied()
                    .collect::<Vec<_>>()
            })
            .collect();
        let (mut az, mut bz) = (vec![0.0; 3 * c], vec![0.0; 3 * c]);
        spmm(&a, &z, c, c, &mut az, c, false).unwrap();
        spmm(&b, &z, c, c, &mut bz, c, false).unwrap();
        let mut y0 = vec![0.0; 6 * c];
        for conj in [false, true] {
            let sg = if conj { -1.0 } else { 1.0 };
            let mut y = vec![9.0; 6 * c];
            spmm_complex(&a, &b, conj, &zc, c, &mut y, 2 * c).unwrap();
            for i in 0..3 {
                for ch in 0..c {
                    let k = i * c + ch;
                    let (re, im) = (ra[k] - sg * bz[k], sg * rb[k] + az[k]);
                    assert!((y[2 * i * c + ch] - re).abs() < 1e-14, "conj {conj}");
                    assert!((y[2 * i * c + c + ch] - im).abs() < 1e-14, "conj {conj}");
                }
            }
        }
        assert!(spmm_complex(&a, &b, false, &zc, c, &mut [0.0; 5], 2 * c).is_err());
        assert!(spmm_complex(&a, &b, false, &zc, c, &mut y0, c).is_err());
        // y += A x + B z against two accumulating products (4 × 3 outputs: the transposes).
        let (at, bt) = (a.adjoint(), b.adjoint());
        let x3: Vec<f64> = x[..3 * c].to_vec();
        let z3: Vec<f64> = z[..3 * c].to_vec();
        let mut want = vec![0.5; 4 * c];
        spmm(&at, &x3, c, c, &mut want, c, true).unwrap();
        spmm(&bt, &z3, c, c, &mut want, c, true).unwrap();
        let mut got = vec![0.5; 4 * c];
        spmm_add2(&at, &bt, &x3, &z3, c, &mut got, c, true).unwrap();
        for i in 0..4 * c {
            assert!((got[i] - want[i]).abs() < 1e-14);
        }
        // Without accumulation the old contents (0.5) are gone.
        let mut got = vec![0.5; 4 * c];
        spmm_add2(&at, &bt, &x3, &z3, c, &mut got, c, false).unwrap();
        for i in 0..4 * c {
            assert!((got[i] - (want[i] - 0.5)).abs() < 1e-14);
        }
        // A different pattern is refused.
        let d = Csr::from_parts(3, 4, vec![0, 1, 3, 5], vec![0, 1, 3, 2, 3], vec![1.0; 5]).unwrap();
        assert!(!same_pattern(&a, &d));
        assert!(spmm_pair(&a, &d, &x, c, c, &mut ya, &mut yb).is_err());
        assert!(spmm_complex(&a, &d, false, &zc, c, &mut y0, 2 * c).is_err());
        assert!(spmm_add2(&a, &d, &x3, &z3, c, &mut ya, c, true).is_err());
    }
}
