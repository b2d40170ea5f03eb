//! Dense Cholesky factorisation `M = L Lᴴ` of a small Hermitian positive-definite matrix,
//! in place, and the solve `M x = b`; generic over real and complex scalars (one code path:
//! `conj` is the identity on reals).

use crate::error::{Error, Result};
use crate::scalar::Scalar;

/// Factorises the row-major `n × n` matrix `a` in place; on return its lower triangle
/// holds `L` (the strict upper triangle is left as it was). Fails with
/// [`Error::NotPositiveDefinite`] at the first non-positive (or non-finite) pivot.
pub fn cholesky<T: Scalar<Real = f64>>(a: &mut [T], n: usize) -> Result<()> {
    if a.len() < n * n {
        return Err(Error::ShapeMismatch {
            what: "cholesky matrix",
            expected: n * n,
            got: a.len(),
        });
    }
    for j in 0..n {
        let mut d = a[j * n + j].re();
        for p in 0..j {
            d -= a[j * n + p].abs2();
        }
        if d.is_nan() || d <= 0.0 || !d.is_finite() {
            return Err(Error::NotPositiveDefinite { pivot: j });
        }
        let ljj = libm::sqrt(d);
        a[j * n + j] = T::from_real(ljj);
        for i in j + 1..n {
            let mut s = a[i * n + j];
            for p in 0..j {
                s -= a[i * n + p] * a[j * n + p].conj();
            }
            a[i * n + j] = s.scale(1.0 / ljj);
        }
    }
    Ok(())
}

/// Solves `L Lᴴ x = b` in place in `b` with the factor from [`cholesky`].
pub fn cholesky_solve<T: Scalar<Real = f64>>(l: &[T], n: usize, b: &mut [T]) {
    for i in 0..n {
        let mut s = b[i];
        for p in 0..i {
            s -= l[i * n + p] * b[p];
        }
        b[i] = s.scale(1.0 / l[i * n + i].re());
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for p in i + 1..n {
            s -= l[p * n + i].conj() * b[p];
        }
        b[i] = s.scale(1.0 / l[i * n + i].re());
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Complex64;
    use alloc::vec::Vec;

    #[test]
    fn solves_hermitian_systems() {
        let n = 5;
        // M = Bᴴ B + I with a fixed complex B.
        let b: Vec<Complex64> = (0..n * n)
            .map(|i| Complex64::new((i as f64 * 0.37).sin(), (i as f64 * 0.71).cos()))
            .collect();
        let mut m = alloc::vec![Complex64::new(0.0, 0.0); n * n];
        for i in 0..n {
            for j in 0..n {
                let mut s = if i == j {
                    Complex64::new(1.0, 0.0)
                } else {
                    Complex64::new(0.0, 0.0)
                };
                for p in 0..n {
                    s += b[p * n + i].conj() * b[p * n + j];
                }
                m[i * n + j] = s;
            }
        }
        let rhs: Vec<Complex64> = (0..n).map(|i| Complex64::new(i as f64, 1.0)).collect();
        let mut l = m.clone();
        cholesky(&mut l, n).unwrap();
        let mut x = rhs.clone();
        cholesky_solve(&l, n, &mut x);
        for i in 0..n {
            let mut s = Complex64::new(0.0, 0.0);
            for j in 0..n {
                s += m[i * n + j] * x[j];
            }
            assert!((s - rhs[i]).norm() < 1e-12);
        }
        let mut bad = alloc::vec![1.0f64, 2.0, 2.0, 1.0];
        assert!(cholesky(&mut bad, 2).is_err());
    }
}
