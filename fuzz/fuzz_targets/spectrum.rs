//! The eigensolver on arbitrary small symmetric and Hermitian matrices with a positive
//! mass: eigenpairs with small residuals, or an error — never a panic or a hang.
#![no_main]
use arbitrary::Arbitrary;
use duofm_kernel::eigen::{accuracy, generalized_smallest, SpectrumParams};
use duofm_kernel::sparse::Triplets;
use duofm_kernel::Complex64;
use libfuzzer_sys::fuzz_target;

#[derive(Arbitrary, Debug)]
struct Input {
    n: u8,
    entries: Vec<(u8, u8, i8, i8)>,
    mass: Vec<u8>,
    k: u8,
    complex: bool,
}

fuzz_target!(|inp: Input| {
    let n = (inp.n as usize % 40) + 1;
    let k = (inp.k as usize % n) + 1;
    let mass: Vec<f64> = (0..n)
        .map(|i| 1.0 + *inp.mass.get(i).unwrap_or(&1) as f64 / 16.0)
        .collect();
    let mut tr = Triplets::new(n, n);
    let mut tc = Triplets::new(n, n);
    let mut diag = vec![0.0f64; n];
    let mut psd = true;
    for &(i, j, a, b) in inp.entries.iter().take(200) {
        let (i, j) = (i as usize % n, j as usize % n);
        if i == j {
            continue;
        }
        let w = a as f64 / 16.0;
        psd &= w >= 0.0;
        // A graph Laplacian (PSD when weights are positive, indefinite otherwise).
        tr.push(i, j, -w);
        tr.push(j, i, -w);
        let z = Complex64::from_polar(w, b as f64 / 20.0);
        tc.push(i, j, -z);
        tc.push(j, i, -z.conj());
        diag[i] += w;
        diag[j] += w;
    }
    for i in 0..n {
        tr.push(i, i, diag[i]);
        tc.push(i, i, Complex64::new(diag[i], 0.0));
    }
    if inp.complex {
        let a = tc.into_csr();
        if let Ok(e) = generalized_smallest(&a, &mass, &SpectrumParams::connection(k)) {
            assert!(e.values.iter().all(|v| v.is_finite()));
            // A zero matrix has an all-zero spectrum, where a relative residual means nothing.
            if a.data().iter().any(|z| z.norm() > 0.0) {
                let (res, orth) = accuracy(&a, 0.0, &mass, &e);
                assert!(
                    res < 1e-4 && orth < 1e-8,
                    "residual {res}, orthonormality {orth}"
                );
            }
        }
    } else {
        let a = tr.into_csr();
        if let Ok(e) = generalized_smallest(&a, &mass, &SpectrumParams::diffusionnet(k)) {
            assert!(e.values.iter().all(|v| v.is_finite() && *v >= 0.0));
            // Negative eigenvalues are clipped to 0 (DiffusionNet), so residuals are only
            // meaningful for a PSD matrix.
            if psd {
                let (res, orth) = accuracy(&a, 1e-8, &mass, &e);
                assert!(
                    res < 1e-4 && orth < 1e-8,
                    "residual {res}, orthonormality {orth}"
                );
            }
        }
    }
});
