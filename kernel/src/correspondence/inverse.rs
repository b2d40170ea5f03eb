//! A vertex map turned around: `T_AB` from a map `T_BA` the other way.
//!
//! Each vertex `a` of `A` takes the vertex `b` of `B` whose image `T_BA(b)` lies nearest to
//! `a` in space (Euclidean, on `A` itself; the lowest `b` among ties). Where `T_BA` hits
//! `a`, that is an exact preimage; where it misses `a` (a map is rarely onto), the preimage of
//! the nearest image stands in. When `T_BA` is a bijection this is its inverse.

use super::kd_tree::KdTree;
use crate::error::{Error, Result};
use alloc::vec;
use alloc::vec::Vec;

/// `T_AB` from `t_ba` (one vertex of `A` per vertex of `B`) and `A`'s vertex positions
/// (module docs).
///
/// Errors: [`Error::InvalidParameter`] when `t_ba` is empty or names a vertex `A` does not
/// have, [`Error::NonFinite`] for a vertex of `A` with a NaN or infinite coordinate, and
/// [`Error::OutOfMemory`].
pub fn invert_map(vertices_a: &[[f64; 3]], t_ba: &[usize]) -> Result<Vec<usize>> {
    if t_ba.is_empty() || t_ba.iter().any(|&a| a >= vertices_a.len()) {
        return Err(Error::InvalidParameter {
            what: "the map to invert is empty or has an index out of range",
        });
    }
    let mut images = Vec::new();
    images.try_reserve_exact(3 * t_ba.len())?;
    for &a in t_ba {
        images.extend_from_slice(&vertices_a[a]);
    }
    let tree = KdTree::new(&images, 3)?;
    let mut queries = Vec::new();
    queries.try_reserve_exact(3 * vertices_a.len())?;
    for p in vertices_a {
        queries.extend_from_slice(p);
    }
    let mut out = vec![0; vertices_a.len()];
    tree.nearest_all(&queries, &mut out)?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn points(n: usize) -> Vec<[f64; 3]> {
        (0..n)
            .map(|i| {
                let x = i as f64;
                [libm::sin(1.3 * x), libm::cos(0.7 * x), 0.01 * x]
            })
            .collect()
    }

    #[test]
    fn a_permutation_turns_into_its_inverse() {
        let v = points(50);
        let perm: Vec<usize> = (0..50).map(|i| (i * 7 + 3) % 50).collect();
        let inv = invert_map(&v, &perm).unwrap();
        for b in 0..50 {
            assert_eq!(inv[perm[b]], b);
        }
    }

    #[test]
    fn missed_vertices_take_the_preimage_of_the_nearest_image() {
        let v = points(30);
        // B has 10 vertices mapped onto A's first ten (in reverse); the others are missed.
        let t: Vec<usize> = (0..10).rev().collect();
        let inv = invert_map(&v, &t).unwrap();
        let d2 = |p: [f64; 3], q: [f64; 3]| (0..3).map(|k| (p[k] - q[k]).powi(2)).sum::<f64>();
        for a in 0..30 {
            let best = (0..10)
                .min_by(|&x, &y| d2(v[t[x]], v[a]).total_cmp(&d2(v[t[y]], v[a])))
                .unwrap();
            assert_eq!(inv[a], best, "vertex {a}");
        }
        assert_eq!(inv[0], 9);
    }

    #[test]
    fn bad_input_is_an_error() {
        let v = points(5);
        assert!(invert_map(&v, &[]).is_err());
        assert!(invert_map(&v, &[0, 5]).is_err());
        let mut w = v.clone();
        w[2][1] = f64::NAN;
        assert!(invert_map(&w, &[0, 1]).is_err());
    }
}
