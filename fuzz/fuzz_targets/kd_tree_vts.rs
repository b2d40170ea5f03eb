//! `.vts` parsing and the exact k-d tree on arbitrary input.
//!
//! - `parse_vts(bytes, n)`: a list of 0-based indices below `n`, one per non-blank line,
//!   or an error — never a panic, never more entries than lines;
//! - `KdTree::<f32|f64>::with_leaf_size` on arbitrary small point sets (dimension ≤ 8,
//!   ≤ 64 points, duplicates, coordinates up to `MAX`, NaN/∞ → an error naming a row):
//!   every query (NaN → error) gets exactly the brute-force answer under
//!   `squared_distance` (lowest index among ties), through `nearest`, `nearest_all` and
//!   `nearest_all_with_distances` alike, and (in `f64`) `nearest_exact`, the blocked
//!   products with their `f64` re-check, gives the same answers.
#![no_main]
use arbitrary::Unstructured;
use duofm_kernel::correspondence::kd_tree::{squared_distance, KdTree};
use duofm_kernel::correspondence::nearest_exact;
use duofm_kernel::correspondence::vts::parse_vts;
use duofm_kernel::scalar::Real;
use duofm_kernel::Error;
use libfuzzer_sys::fuzz_target;

fn num<T: Real>(u: &mut Unstructured, scale: f64, grid: bool) -> T {
    let m: i8 = u.arbitrary().unwrap_or(0);
    let x = match m {
        -128 => f64::NAN,
        127 => f64::INFINITY,
        126 => f64::MAX,
        -126 => -1e300,
        125 => 5e-324,
        // On a grid of 8 values, so that ties and duplicates are common.
        _ if grid => (m % 4) as f64 * scale,
        _ => m as f64 * scale,
    };
    T::from_f64(x)
}

fn tree_case<T: Real>(u: &mut Unstructured) {
    let dim = 1 + u.arbitrary::<u8>().unwrap_or(0) as usize % 8;
    let leaf = 1 + u.arbitrary::<u8>().unwrap_or(0) as usize % 20;
    let n = u.arbitrary::<u8>().unwrap_or(0) as usize % 65;
    let e: i8 = u.arbitrary().unwrap_or(0);
    let scale = 2f64.powi(e as i32 * 8);
    let grid: bool = u.arbitrary().unwrap_or(true);
    let pts: Vec<T> = (0..n * dim).map(|_| num(u, scale, grid)).collect();
    let nq = 1 + u.arbitrary::<u8>().unwrap_or(0) as usize % 8;
    let qs: Vec<T> = (0..nq * dim).map(|_| num(u, scale, grid)).collect();
    let tree = match KdTree::with_leaf_size(&pts, dim, leaf) {
        Ok(t) => t,
        Err(Error::NonFinite { vertex }) => {
            let row = &pts[vertex * dim..(vertex + 1) * dim];
            assert!(
                row.iter().any(|x| !x.is_finite()),
                "NonFinite names a finite row"
            );
            assert!(
                pts[..vertex * dim].iter().all(|x| x.is_finite()),
                "not the first bad row"
            );
            return;
        }
        Err(Error::InvalidParameter { .. }) => {
            assert_eq!(n, 0);
            return;
        }
        Err(e) => panic!("unexpected error {e:?}"),
    };
    assert!(pts.iter().all(|x| x.is_finite()));
    assert_eq!((tree.dim(), tree.n_points()), (dim, n));
    let mut want = Vec::new();
    for q in qs.chunks_exact(dim) {
        let got = tree.nearest(q);
        if !q.iter().all(|x| x.is_finite()) {
            assert!(matches!(got, Err(Error::NonFinite { .. })));
            want.push(None);
            continue;
        }
        let mut best = (squared_distance(q, &pts[..dim]), 0usize);
        for (i, p) in pts.chunks_exact(dim).enumerate().skip(1) {
            let d = squared_distance(q, p);
            if d < best.0 {
                best = (d, i);
            }
        }
        let got = got.expect("finite query");
        assert_eq!(
            (got.index, got.dist2.to_f64().to_bits()),
            (best.1, best.0.to_f64().to_bits()),
            "tree {:?} vs brute force {:?} for {q:?}",
            (got.index, got.dist2),
            best
        );
        want.push(Some(best));
    }
    let mut out = vec![usize::MAX; nq];
    let mut d2 = vec![T::ZERO; nq];
    let all = tree.nearest_all(&qs, &mut out);
    let with = tree.nearest_all_with_distances(&qs, &mut out.clone(), &mut d2);
    match want.iter().position(|w| w.is_none()) {
        Some(r) => {
            assert!(matches!(all, Err(Error::NonFinite { vertex }) if vertex == r));
            assert!(matches!(with, Err(Error::NonFinite { vertex }) if vertex == r));
        }
        None => {
            all.unwrap();
            with.unwrap();
            for (r, w) in want.iter().enumerate() {
                let (d, i) = w.unwrap();
                assert_eq!(out[r], i);
                assert_eq!(d2[r].to_f64().to_bits(), d.to_f64().to_bits());
            }
            if core::mem::size_of::<T>() == 8 {
                let p64: Vec<f64> = pts.iter().map(|x| x.to_f64()).collect();
                let q64: Vec<f64> = qs.iter().map(|x| x.to_f64()).collect();
                let mut ex = vec![usize::MAX; nq];
                nearest_exact(&q64, &p64, dim, &mut ex).unwrap();
                assert_eq!(ex, out, "nearest_exact vs the tree for {qs:?} in {pts:?}");
            }
        }
    }
    // Wrong query shapes are errors.
    assert!(tree.nearest(&qs[..dim - 1]).is_err());
    assert!(tree.nearest_all(&qs, &mut out[..nq - 1]).is_err());
}

fuzz_target!(|data: &[u8]| {
    let Some((&mode, rest)) = data.split_first() else {
        return;
    };
    match mode % 3 {
        0 => {
            // parse_vts: the next 2 bytes give the vertex count (0xFFFF: no check).
            let (n, body) = match rest {
                [a, b, body @ ..] => (u16::from_le_bytes([*a, *b]) as usize, body),
                _ => (0, rest),
            };
            let n = if n == 0xFFFF { usize::MAX } else { n };
            if let Ok(v) = parse_vts(body, n) {
                assert!(!v.is_empty());
                assert!(v.iter().all(|&i| i < n));
                let lines = body.iter().filter(|&&c| c == b'\n').count() + 1;
                assert!(v.len() <= lines);
            }
        }
        1 => tree_case::<f64>(&mut Unstructured::new(rest)),
        _ => tree_case::<f32>(&mut Unstructured::new(rest)),
    }
});
