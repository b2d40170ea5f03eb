//! `ShapeData::from_npz` (a shape's precomputation, as `duofm spectrum` writes it and the
//! training/evaluation cache reads it back), then `TrainShape::new`, its consumer.
//!
//! The first byte picks the input: even — the rest is the archive itself (raw bytes,
//! mutated from the committed seed); odd — the rest describes a consistent archive of a
//! small shape (≤ 8 vertices, ≤ 6 eigenpairs, ≤ 3 complex ones, random sparse
//! gradients), of which one array is then dropped, retyped, reshaped, given NaN/∞ or
//! out-of-range indices, and written with `NpzWriter` (so CRCs are right and the damage
//! reaches the shape checks rather than the container's).
//!
//! Asserted: no panic; an `Ok` result has the sizes its documentation promises; a
//! `TrainShape` built from it is finite.
#![no_main]
use arbitrary::Unstructured;
use duofm_kernel::fmap::FmapParams;
use duofm_kernel::io::npy::{NpyArray, NpyData};
use duofm_kernel::io::npz::NpzWriter;
use duofm_kernel::io::shape_npz::ShapeData;
use duofm_kernel::train::TrainShape;
use duofm_kernel::Complex64;
use libfuzzer_sys::fuzz_target;

fn num(u: &mut Unstructured) -> f64 {
    let m: i8 = u.arbitrary().unwrap_or(1);
    match m {
        -128 => f64::NAN,
        127 => f64::INFINITY,
        126 => 1e300,
        125 => 1e39, // beyond f32
        124 => 1e20, // its square is beyond f32
        _ => m as f64 / 16.0,
    }
}

fn f64s(u: &mut Unstructured, n: usize) -> Vec<f64> {
    (0..n).map(|_| num(u)).collect()
}

fn arr(shape: Vec<usize>, data: NpyData) -> NpyArray {
    NpyArray::new(shape, data).expect("consistent by construction")
}

/// A random `n × n` CSR matrix with up to 3 entries per row, as SciPy's four arrays.
fn csr(
    u: &mut Unstructured,
    name: &str,
    n: usize,
    complex: bool,
    out: &mut Vec<(String, NpyArray)>,
) {
    let mut indptr = vec![0i64];
    let mut indices = Vec::new();
    let mut data = Vec::new();
    for _ in 0..n {
        let mask: u8 = u.arbitrary().unwrap_or(0);
        for j in 0..n.min(8) {
            if mask & (1 << j) != 0 && indices.len() - *indptr.last().unwrap() as usize <= 3 {
                indices.push(j as i64);
                data.push(Complex64::new(num(u), if complex { num(u) } else { 0.0 }));
            }
        }
        indptr.push(indices.len() as i64);
    }
    let nnz = indices.len();
    out.push((
        format!("{name}_indptr"),
        arr(vec![n + 1], NpyData::I64(indptr)),
    ));
    out.push((
        format!("{name}_indices"),
        arr(vec![nnz], NpyData::I64(indices)),
    ));
    let d = if complex {
        NpyData::C128(data)
    } else {
        NpyData::F64(data.iter().map(|z| z.re).collect())
    };
    out.push((format!("{name}_data"), arr(vec![nnz], d)));
    out.push((
        format!("{name}_shape"),
        arr(vec![2], NpyData::I64(vec![n as i64, n as i64])),
    ));
}

/// Damages `a` in one of several ways.
fn damage(u: &mut Unstructured, a: &NpyArray) -> Option<NpyArray> {
    let how: u8 = u.arbitrary().unwrap_or(0);
    let len: usize = a.shape.iter().product();
    let as_f64 = a.to_f64();
    Some(match how % 8 {
        0 => return None, // dropped
        1 => arr(
            vec![len],
            NpyData::F32(as_f64?.iter().map(|&x| x as f32).collect()),
        ),
        2 => arr(
            vec![len],
            NpyData::I32(as_f64?.iter().map(|&x| x as i32).collect()),
        ),
        3 => arr(vec![len], NpyData::C128(a.to_c128()?)),
        4 => {
            // One element more or less.
            let mut v = as_f64?;
            if how & 8 != 0 {
                v.pop();
            } else {
                v.push(1.0);
            }
            arr(vec![v.len()], NpyData::F64(v))
        }
        5 => {
            // An integer array gets a huge, negative or off-by-one value.
            let mut v = a.to_i64()?;
            let at = u.arbitrary::<u8>().unwrap_or(0) as usize;
            let x = [-1i64, i64::MAX, i64::MIN, 9, 1 << 40][how as usize / 8 % 5];
            if v.is_empty() {
                v.push(x);
            } else {
                let n = v.len();
                v[at % n] = x;
            }
            arr(vec![v.len()], NpyData::I64(v))
        }
        6 => {
            // A NaN or infinity in a float array.
            let mut v = match &a.data {
                NpyData::F64(v) => v.clone(),
                _ => return Some(a.clone()),
            };
            if !v.is_empty() {
                let n = v.len();
                let at = u.arbitrary::<u8>().unwrap_or(0) as usize % n;
                v[at] = if how & 8 != 0 {
                    f64::NAN
                } else {
                    f64::NEG_INFINITY
                };
            }
            arr(a.shape.clone(), NpyData::F64(v))
        }
        _ => arr(vec![], NpyData::F64(vec![0.5])), // a scalar
    })
}

fn structured(u: &mut Unstructured) -> Vec<u8> {
    let n = u.arbitrary::<u8>().unwrap_or(0) as usize % 9;
    let k = u.arbitrary::<u8>().unwrap_or(0) as usize % 7;
    let kq = u.arbitrary::<u8>().unwrap_or(0) as usize % 4;
    let nf = u.arbitrary::<u8>().unwrap_or(0) as usize % 9;
    let mut a: Vec<(String, NpyArray)> = Vec::new();
    a.push((
        "vertices".into(),
        arr(vec![n, 3], NpyData::F64(f64s(u, 3 * n))),
    ));
    let faces: Vec<i64> = (0..3 * nf)
        .map(|_| u.arbitrary::<u8>().unwrap_or(0) as i64 % (n as i64 + 1))
        .collect();
    a.push(("faces".into(), arr(vec![nf, 3], NpyData::I64(faces))));
    // Sorted, non-negative eigenvalues (like the solver's), occasionally not.
    let mut evals: Vec<f64> = f64s(u, k).iter().map(|x| x.abs()).collect();
    evals.sort_by(f64::total_cmp);
    a.push(("evals".into(), arr(vec![k], NpyData::F64(evals))));
    a.push((
        "evecs".into(),
        arr(vec![n, k], NpyData::F64(f64s(u, n * k))),
    ));
    let mass: Vec<f64> = f64s(u, n).iter().map(|x| x.abs() + 0.1).collect();
    a.push(("mass".into(), arr(vec![n], NpyData::F64(mass))));
    csr(u, "gradX", n, false, &mut a);
    csr(u, "gradY", n, false, &mut a);
    if kq > 0 {
        let mut cevals: Vec<f64> = f64s(u, kq).iter().map(|x| x.abs()).collect();
        cevals.sort_by(f64::total_cmp);
        a.push(("cevals".into(), arr(vec![kq], NpyData::F64(cevals))));
        let cv: Vec<Complex64> = (0..n * kq)
            .map(|_| Complex64::new(num(u), num(u)))
            .collect();
        a.push(("cevecs".into(), arr(vec![n, kq], NpyData::C128(cv))));
        csr(u, "gradC", n, true, &mut a);
    }
    let vmap: Vec<i64> = (0..n).map(|i| i as i64).collect();
    a.push(("vertex_map".into(), arr(vec![n], NpyData::I64(vmap))));
    a.push((
        "mass_voronoi".into(),
        arr(vec![n], NpyData::F64(f64s(u, n))),
    ));
    // Damage one array (or none).
    let which = u.arbitrary::<u8>().unwrap_or(255) as usize;
    if which < a.len() {
        match damage(u, &a[which].1) {
            Some(x) => a[which].1 = x,
            None => {
                a.remove(which);
            }
        }
    }
    let mut w = NpzWriter::new();
    for (name, x) in &a {
        w.add(name, x).expect("small archive");
    }
    w.finish()
}

fuzz_target!(|data: &[u8]| {
    let Some((&mode, rest)) = data.split_first() else {
        return;
    };
    let bytes;
    let input = if mode % 2 == 0 {
        rest
    } else {
        bytes = structured(&mut Unstructured::new(rest));
        &bytes[..]
    };
    let Ok(s) = ShapeData::from_npz(input) else {
        return;
    };
    let n = s.n();
    assert_eq!(s.mass.len(), n);
    assert_eq!(s.evecs.len(), n * s.evals.len());
    assert_eq!(s.cevecs.len(), n * s.cevals.len());
    assert!(s.faces.iter().flatten().all(|&i| i < n));
    assert_eq!(s.grad_c.is_some(), !s.cevals.is_empty());
    for kq in [0, s.cevals.len().min(2)] {
        let fm = FmapParams {
            k: s.evals.len().clamp(1, 4),
            kq,
            ..FmapParams::default()
        };
        if let Ok(t) = TrainShape::new(&s, &fm) {
            assert_eq!(t.n(), n);
            assert!(t.wks.iter().all(|v| v.is_finite()), "non-finite WKS");
            assert!(
                t.pair.basis.iter().all(|v| v.is_finite()),
                "non-finite basis"
            );
        }
    }
});
