//! Exact nearest neighbours with a k-d tree.
//!
//! **Input.** `n` points of dimension `d ≥ 1`, row-major `n × d` (`points[i·d + a]` is
//! coordinate `a` of point `i`), in `f32` or `f64` (any [`Real`]).
//!
//! **Answer.** For a query `q`, the index `argmin_i (‖q − p_i‖², i)`: the point at the
//! smallest squared Euclidean distance, the **lowest index** among exact ties. The squared
//! distance is always the one [`squared_distance`] computes (a fixed summation order: eight
//! interleaved partial sums), so the tree returns exactly what a brute-force scan with that
//! function returns, ties included. Nothing is approximate.
//!
//! **Tree** (Friedman, Bentley & Finkel, *ACM TOMS* 3(3), 1977). Each node splits its
//! points at the median (in the order coordinate, then index) of the axis of largest
//! spread; nodes with at most `leaf_size` points (or whose points all coincide) are leaf
//! buckets. The points are copied in tree order, so a leaf is one contiguous block.
//!
//! **Search.** Depth first, near child first. The far child is visited unless a lower
//! bound on the distance to its cell exceeds the best distance found so far. The bound is
//! the incremental distance of Arya & Mount (*Algorithms for fast vector quantization*,
//! DCC 1993): the squared distance from `q` to the cell's box restricted to the split
//! axes, updated in O(1) per node as `rd' = rd + (new_offset² − old_offset²)`. In high
//! dimension (`d = 50`, the DUO-FM map extraction) the bound prunes little, so the leaf
//! scan also stops summing a point's distance as soon as the partial sum exceeds the
//! best distance (partial sums of squares only grow, so this never discards a winner).
//! That keeps the tree at or below the cost of a brute-force scan.
//!
//! **Exactness under rounding.** The far child is pruned only when
//! `rd > best · (1 + 4 (d + depth + 8) ε)`; the factor covers the rounding of both the
//! bound and the distances, so a rounded bound can never prune an exact tie. The early
//! exit is exact: floating-point sums of non-negative terms are non-decreasing.

use crate::error::{Error, Result};
use crate::scalar::Real;
use alloc::vec::Vec;
use core::cmp::Ordering;

/// The default number of points in a leaf bucket.
pub const DEFAULT_LEAF_SIZE: usize = 16;

/// The answer to one query: the nearest point and its squared distance.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Nearest<T> {
    /// Index (row) of the nearest point in the tree's input.
    pub index: usize,
    /// Its squared Euclidean distance to the query, as [`squared_distance`] computes it.
    pub dist2: T,
}

#[derive(Copy, Clone, Debug)]
enum Node<T> {
    /// Points `begin..end` of the tree order.
    Leaf { begin: usize, end: usize },
    /// Points with `x[axis] ≤ value` are under `left`, those with `x[axis] ≥ value` under
    /// `right` (points equal to `value` may be on either side).
    Split {
        axis: usize,
        value: T,
        left: usize,
        right: usize,
    },
}

/// An exact k-d tree over `n` points of dimension `d`, built once.
#[derive(Clone, Debug)]
pub struct KdTree<T> {
    dim: usize,
    /// The points in tree order, `n × d` row-major.
    data: Vec<T>,
    /// `index[pos]` is the input row of the point stored at tree position `pos`.
    index: Vec<usize>,
    nodes: Vec<Node<T>>,
    /// `1 + 4 (d + depth + 8) ε`: the pruning slack that keeps ties exact.
    prune_factor: T,
}

/// The squared Euclidean distance `Σ_a (a_a − b_a)²` of two equally long slices.
///
/// The sum is formed in a fixed order: coordinate `a` goes to partial sum `a mod 8`, and
/// the eight partial sums are added pairwise at the end. This is the distance every
/// [`KdTree`] answer is exact for; a brute-force scan using it gives identical results,
/// ties included. When the lengths differ the extra entries of the longer slice are
/// ignored.
pub fn squared_distance<T: Real>(a: &[T], b: &[T]) -> T {
    let mut acc = [T::ZERO; 8];
    let m = a.len().min(b.len());
    let (a, b) = (&a[..m], &b[..m]);
    let full = m - m % 8;
    for (ca, cb) in a[..full].chunks_exact(8).zip(b[..full].chunks_exact(8)) {
        for j in 0..8 {
            let t = ca[j] - cb[j];
            acc[j] += t * t;
        }
    }
    for (j, (&x, &y)) in a[full..].iter().zip(&b[full..]).enumerate() {
        let t = x - y;
        acc[j] += t * t;
    }
    combine(&acc)
}

#[inline]
fn combine<T: Real>(acc: &[T; 8]) -> T {
    ((acc[0] + acc[1]) + (acc[2] + acc[3])) + ((acc[4] + acc[5]) + (acc[6] + acc[7]))
}

/// [`squared_distance`], or `None` as soon as a partial sum exceeds `bound` (then the
/// full sum would too). When it returns `Some`, the value is bit-identical to
/// [`squared_distance`].
#[inline]
fn squared_distance_bounded<T: Real>(a: &[T], b: &[T], bound: T) -> Option<T> {
    let mut acc = [T::ZERO; 8];
    let m = a.len();
    let full = m - m % 8;
    let mut chunks = 0usize;
    for (ca, cb) in a[..full].chunks_exact(8).zip(b[..full].chunks_exact(8)) {
        for j in 0..8 {
            let t = ca[j] - cb[j];
            acc[j] += t * t;
        }
        chunks += 1;
        if chunks.is_multiple_of(2) && combine(&acc) > bound {
            return None;
        }
    }
    for (j, (&x, &y)) in a[full..].iter().zip(&b[full..]).enumerate() {
        let t = x - y;
        acc[j] += t * t;
    }
    Some(combine(&acc))
}

#[inline]
fn cmp_real<T: Real>(x: T, y: T) -> Ordering {
    x.partial_cmp(&y).unwrap_or(Ordering::Equal)
}

struct Best<T> {
    dist2: T,
    index: usize,
}

/// Scratch of the build: per-axis minima and maxima of the current node.
struct BuildScratch<T> {
    lo: Vec<T>,
    hi: Vec<T>,
}

impl<T: Real> KdTree<T> {
    /// Builds the tree over `points` (`n × dim`, row-major) with leaf buckets of
    /// [`DEFAULT_LEAF_SIZE`] points.
    ///
    /// Errors: [`Error::InvalidParameter`] when `dim` is 0 or there is no point,
    /// [`Error::ShapeMismatch`] when `points.len()` is not a multiple of `dim`,
    /// [`Error::NonFinite`] naming the first row with a NaN or infinite coordinate, and
    /// [`Error::OutOfMemory`].
    pub fn new(points: &[T], dim: usize) -> Result<Self> {
        Self::with_leaf_size(points, dim, DEFAULT_LEAF_SIZE)
    }

    /// [`KdTree::new`] with a chosen leaf bucket size (at least 1; larger buckets mean a
    /// shallower tree, which pays off in high dimension).
    pub fn with_leaf_size(points: &[T], dim: usize, leaf_size: usize) -> Result<Self> {
        if dim == 0 {
            return Err(Error::InvalidParameter {
                what: "k-d tree dimension must be at least 1",
            });
        }
        if leaf_size == 0 {
            return Err(Error::InvalidParameter {
                what: "k-d tree leaf size must be at least 1",
            });
        }
        if !points.len().is_multiple_of(dim) {
            return Err(Error::ShapeMismatch {
                what: "k-d tree points (length must be a multiple of the dimension)",
                expected: points.len() - points.len() % dim,
                got: points.len(),
            });
        }
        let n = points.len() / dim;
        if n == 0 {
            return Err(Error::InvalidParameter {
                what: "k-d tree needs at least one point",
            });
        }
        if let Some(bad) = points.iter().position(|x| !x.is_finite()) {
            return Err(Error::NonFinite { vertex: bad / dim });
        }

        let mut perm = Vec::new();
        perm.try_reserve_exact(n)?;
        perm.extend(0..n);
        let mut scratch = BuildScratch {
            lo: Vec::new(),
            hi: Vec::new(),
        };
        scratch.lo.try_reserve_exact(dim)?;
        scratch.hi.try_reserve_exact(dim)?;
        scratch.lo.resize(dim, T::ZERO);
        scratch.hi.resize(dim, T::ZERO);
        let mut nodes = Vec::new();
        nodes.try_reserve(2 * n.div_ceil(leaf_size) + 1)?;
        let mut depth = 0usize;
        build_node(
            &mut nodes,
            points,
            dim,
            &mut perm,
            0,
            leaf_size,
            0,
            &mut depth,
            &mut scratch,
        )?;

        let mut data = Vec::new();
        data.try_reserve_exact(n * dim)?;
        for &i in &perm {
            data.extend_from_slice(&points[i * dim..(i + 1) * dim]);
        }
        let slack = 4.0 * (dim + depth + 8) as f64 * T::eps().to_f64();
        Ok(KdTree {
            dim,
            data,
            index: perm,
            nodes,
            prune_factor: T::from_f64(1.0 + slack),
        })
    }

    /// The dimension `d` of the points.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// The number of points `n` (at least 1).
    pub fn n_points(&self) -> usize {
        self.index.len()
    }

    /// The nearest point to `query` (length `d`), lowest index among ties.
    ///
    /// Errors: [`Error::ShapeMismatch`] when `query.len() != d`, [`Error::NonFinite`]
    /// (`vertex: 0`) when the query has a NaN or infinite coordinate, and
    /// [`Error::OutOfMemory`] (the search keeps `d` scalars of scratch).
    pub fn nearest(&self, query: &[T]) -> Result<Nearest<T>> {
        if query.len() != self.dim {
            return Err(Error::ShapeMismatch {
                what: "k-d tree query length (the dimension)",
                expected: self.dim,
                got: query.len(),
            });
        }
        if !query.iter().all(|x| x.is_finite()) {
            return Err(Error::NonFinite { vertex: 0 });
        }
        let mut off = self.offsets()?;
        Ok(self.query(query, &mut off))
    }

    /// The nearest point to every row of `queries` (`m × d`, row-major): `out[r]` is the
    /// index for query row `r`, lowest index among ties.
    ///
    /// Errors: [`Error::ShapeMismatch`] when `queries.len()` is not `out.len() · d`,
    /// [`Error::NonFinite`] naming the first query row with a NaN or infinite coordinate
    /// (`out` is then written up to that row), and [`Error::OutOfMemory`].
    pub fn nearest_all(&self, queries: &[T], out: &mut [usize]) -> Result<()> {
        self.check_queries(queries, out.len())?;
        let mut off = self.offsets()?;
        for (r, (q, o)) in queries.chunks_exact(self.dim).zip(out).enumerate() {
            if !q.iter().all(|x| x.is_finite()) {
                return Err(Error::NonFinite { vertex: r });
            }
            *o = self.query(q, &mut off).index;
        }
        Ok(())
    }

    /// [`KdTree::nearest_all`], also writing each answer's squared distance to `dist2`
    /// (length `m`, like `out`).
    pub fn nearest_all_with_distances(
        &self,
        queries: &[T],
        out: &mut [usize],
        dist2: &mut [T],
    ) -> Result<()> {
        if dist2.len() != out.len() {
            return Err(Error::ShapeMismatch {
                what: "k-d tree distance output (one per query)",
                expected: out.len(),
                got: dist2.len(),
            });
        }
        self.check_queries(queries, out.len())?;
        let mut off = self.offsets()?;
        for (r, ((q, o), d2)) in queries
            .chunks_exact(self.dim)
            .zip(out)
            .zip(dist2)
            .enumerate()
        {
            if !q.iter().all(|x| x.is_finite()) {
                return Err(Error::NonFinite { vertex: r });
            }
            let nn = self.query(q, &mut off);
            *o = nn.index;
            *d2 = nn.dist2;
        }
        Ok(())
    }

    fn check_queries(&self, queries: &[T], m: usize) -> Result<()> {
        if queries.len() != m * self.dim {
            return Err(Error::ShapeMismatch {
                what: "k-d tree queries (one row of the dimension per output)",
                expected: m * self.dim,
                got: queries.len(),
            });
        }
        Ok(())
    }

    fn offsets(&self) -> Result<Vec<T>> {
        let mut off = Vec::new();
        off.try_reserve_exact(self.dim)?;
        off.resize(self.dim, T::ZERO);
        Ok(off)
    }

    /// One query; `off` is all zeros on entry and on exit.
    fn query(&self, q: &[T], off: &mut [T]) -> Nearest<T> {
        let mut best = Best {
            dist2: T::from_f64(f64::INFINITY),
            index: usize::MAX,
        };
        self.search(0, q, T::ZERO, off, &mut best);
        Nearest {
            index: best.index,
            dist2: best.dist2,
        }
    }

    fn search(&self, node: usize, q: &[T], rd: T, off: &mut [T], best: &mut Best<T>) {
        match self.nodes[node] {
            Node::Leaf { begin, end } => self.scan(begin, end, q, best),
            Node::Split {
                axis,
                value,
                left,
                right,
            } => {
                let qa = q[axis];
                let (near, far, new_off) = if qa < value {
                    (left, right, value - qa)
                } else {
                    (right, left, qa - value)
                };
                self.search(near, q, rd, off, best);
                let old = off[axis];
                let far_rd = rd + (new_off * new_off - old * old);
                // Visit unless the bound is greater; a NaN bound (∞ − ∞) visits.
                let bound = best.dist2 * self.prune_factor;
                if far_rd.partial_cmp(&bound) != Some(Ordering::Greater) {
                    off[axis] = new_off;
                    self.search(far, q, far_rd, off, best);
                    off[axis] = old;
                }
            }
        }
    }

    fn scan(&self, begin: usize, end: usize, q: &[T], best: &mut Best<T>) {
        let d = self.dim;
        for pos in begin..end {
            let p = &self.data[pos * d..(pos + 1) * d];
            if let Some(d2) = squared_distance_bounded(q, p, best.dist2) {
                let idx = self.index[pos];
                if d2 < best.dist2 || (d2 == best.dist2 && idx < best.index) {
                    best.dist2 = d2;
                    best.index = idx;
                }
            }
        }
    }
}

/// Builds the subtree over `perm` (tree positions `lo..lo + perm.len()`), returns its node.
#[allow(clippy::too_many_arguments)]
fn build_node<T: Real>(
    nodes: &mut Vec<Node<T>>,
    points: &[T],
    dim: usize,
    perm: &mut [usize],
    lo: usize,
    leaf_size: usize,
    depth: usize,
    max_depth: &mut usize,
    scratch: &mut BuildScratch<T>,
) -> Result<usize> {
    let id = nodes.len();
    nodes.try_reserve(1)?;
    nodes.push(Node::Leaf {
        begin: lo,
        end: lo + perm.len(),
    });
    *max_depth = (*max_depth).max(depth);
    if perm.len() <= leaf_size {
        return Ok(id);
    }
    // Axis of largest spread (lowest axis among ties).
    let first = &points[perm[0] * dim..(perm[0] + 1) * dim];
    scratch.lo.copy_from_slice(first);
    scratch.hi.copy_from_slice(first);
    for &i in &perm[1..] {
        let row = &points[i * dim..(i + 1) * dim];
        for a in 0..dim {
            if row[a] < scratch.lo[a] {
                scratch.lo[a] = row[a];
            }
            if row[a] > scratch.hi[a] {
                scratch.hi[a] = row[a];
            }
        }
    }
    let mut axis = 0;
    let mut spread = T::ZERO;
    for a in 0..dim {
        let s = scratch.hi[a] - scratch.lo[a];
        if s > spread {
            spread = s;
            axis = a;
        }
    }
    if spread == T::ZERO {
        // Every point of this node is the same point: one bucket.
        return Ok(id);
    }
    let mid = perm.len() / 2;
    perm.select_nth_unstable_by(mid, |&i, &j| {
        cmp_real(points[i * dim + axis], points[j * dim + axis]).then(i.cmp(&j))
    });
    let value = points[perm[mid] * dim + axis];
    let (l, r) = perm.split_at_mut(mid);
    let left = build_node(
        nodes,
        points,
        dim,
        l,
        lo,
        leaf_size,
        depth + 1,
        max_depth,
        scratch,
    )?;
    let right = build_node(
        nodes,
        points,
        dim,
        r,
        lo + mid,
        leaf_size,
        depth + 1,
        max_depth,
        scratch,
    )?;
    nodes[id] = Node::Split {
        axis,
        value,
        left,
        right,
    };
    Ok(id)
}

#[cfg(test)]
mod tests {
    use super::*;
    use alloc::vec;
    use proptest::prelude::*;

    /// The reference: a plain scan with [`squared_distance`], lowest index among ties.
    fn brute<T: Real>(points: &[T], dim: usize, q: &[T]) -> (usize, T) {
        let mut best = (usize::MAX, T::from_f64(f64::INFINITY));
        for (i, p) in points.chunks_exact(dim).enumerate() {
            let d2 = squared_distance(q, p);
            if d2 < best.1 || (d2 == best.1 && best.0 == usize::MAX) {
                best = (i, d2);
            }
        }
        best
    }

    fn check<T: Real>(points: &[T], dim: usize, queries: &[T], leaf: usize) {
        let tree = KdTree::with_leaf_size(points, dim, leaf).unwrap();
        let m = queries.len() / dim;
        let mut out = vec![0usize; m];
        let mut d2 = vec![T::ZERO; m];
        tree.nearest_all_with_distances(queries, &mut out, &mut d2)
            .unwrap();
        let mut out2 = vec![0usize; m];
        tree.nearest_all(queries, &mut out2).unwrap();
        assert_eq!(out, out2);
        for (r, q) in queries.chunks_exact(dim).enumerate() {
            let (bi, bd) = brute(points, dim, q);
            assert_eq!((out[r], d2[r]), (bi, bd), "query {r}");
            let one = tree.nearest(q).unwrap();
            assert_eq!((one.index, one.dist2), (bi, bd));
        }
    }

    struct Lcg(u64);
    impl Lcg {
        fn next(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

        /// Small integer coordinates: many exact ties and duplicates.
        #[test]
        fn equals_brute_force_with_ties(
            dim in 1usize..24,
            n in 1usize..120,
            leaf in 1usize..9,
            seed in any::<u64>(),
        ) {
            let mut rng = Lcg(seed);
            let pts: Vec<f64> = (0..n * dim).map(|_| (rng.next() * 5.0).floor() - 2.0).collect();
            let qs: Vec<f64> = (0..40 * dim).map(|_| (rng.next() * 7.0).floor() - 3.0).collect();
            check(&pts, dim, &qs, leaf);
            let pts32: Vec<f32> = pts.iter().map(|&x| x as f32).collect();
            let qs32: Vec<f32> = qs.iter().map(|&x| x as f32).collect();
            check(&pts32, dim, &qs32, leaf);
        }

        /// Continuous coordinates, dimensions up to 60 (DUO-FM uses 50).
        #[test]
        fn equals_brute_force_random(
            dim in 1usize..61,
            n in 1usize..300,
            seed in any::<u64>(),
        ) {
            let mut rng = Lcg(seed);
            // Decaying scales, like a spectral embedding.
            let pts: Vec<f32> = (0..n * dim)
                .map(|i| ((rng.next() - 0.5) / (1.0 + (i % dim) as f64)) as f32)
                .collect();
            let mut qs: Vec<f32> = (0..30 * dim)
                .map(|i| ((rng.next() - 0.5) / (1.0 + (i % dim) as f64)) as f32)
                .collect();
            // Some queries are exactly data points.
            qs[..dim.min(pts.len())].copy_from_slice(&pts[..dim]);
            check(&pts, dim, &qs, DEFAULT_LEAF_SIZE);
            let pts64: Vec<f64> = pts.iter().map(|&x| x as f64).collect();
            let qs64: Vec<f64> = qs.iter().map(|&x| x as f64).collect();
            check(&pts64, dim, &qs64, 4);
        }
    }

    #[test]
    fn high_dimension_exact() {
        let (n, dim) = (2000, 50);
        let mut rng = Lcg(7);
        let pts: Vec<f64> = (0..n * dim).map(|_| rng.next() - 0.5).collect();
        let qs: Vec<f64> = (0..100 * dim).map(|_| rng.next() - 0.5).collect();
        check(&pts, dim, &qs, DEFAULT_LEAF_SIZE);
    }

    #[test]
    fn duplicate_points_give_the_lowest_index() {
        // Points 1, 3 and 4 coincide; 0 and 2 are elsewhere.
        let pts = [5.0, 5.0, 1.0, 1.0, -3.0, 0.0, 1.0, 1.0, 1.0, 1.0];
        for leaf in 1..4 {
            let tree = KdTree::with_leaf_size(&pts, 2, leaf).unwrap();
            let nn = tree.nearest(&[1.0, 1.0]).unwrap();
            assert_eq!((nn.index, nn.dist2), (1, 0.0));
            assert_eq!(tree.nearest(&[1.2, 0.9]).unwrap().index, 1);
        }
        // All points identical: one bucket, lowest index.
        let same = [2.0f32; 3 * 40];
        let tree = KdTree::with_leaf_size(&same, 3, 2).unwrap();
        assert_eq!(tree.nearest(&[0.0, 0.0, 0.0]).unwrap().index, 0);
        // Equidistant, not identical: 0 and 1 are both at distance 1 from the origin.
        let tie = [1.0, 0.0, -1.0, 0.0, 0.0, 1.0, 0.0, -1.0];
        for leaf in 1..3 {
            let tree = KdTree::with_leaf_size(&tie, 2, leaf).unwrap();
            let nn = tree.nearest(&[0.0, 0.0]).unwrap();
            assert_eq!((nn.index, nn.dist2), (0, 1.0));
            // Points 1 (−1, 0) and 3 (0, −1) tie for this query.
            assert_eq!(tree.nearest(&[-0.5, -0.5]).unwrap().index, 1);
        }
    }

    #[test]
    fn one_dimension_and_one_point() {
        let pts = [3.0, -1.0, 10.0, 4.0, 0.5];
        let tree = KdTree::with_leaf_size(&pts, 1, 1).unwrap();
        let mut out = [0usize; 4];
        tree.nearest_all(&[3.4, -100.0, 7.0, 0.6], &mut out)
            .unwrap();
        assert_eq!(out, [0, 1, 2, 4]);
        let tree = KdTree::new(&[1.0f32, 2.0, 3.0], 3).unwrap();
        assert_eq!(tree.n_points(), 1);
        let nn = tree.nearest(&[0.0, 0.0, 0.0]).unwrap();
        assert_eq!((nn.index, nn.dist2), (0, 14.0));
    }

    #[test]
    fn bad_input_is_an_error() {
        assert!(matches!(
            KdTree::<f64>::new(&[], 3),
            Err(Error::InvalidParameter { .. })
        ));
        assert!(matches!(
            KdTree::new(&[1.0, 2.0], 0),
            Err(Error::InvalidParameter { .. })
        ));
        assert!(matches!(
            KdTree::with_leaf_size(&[1.0, 2.0], 1, 0),
            Err(Error::InvalidParameter { .. })
        ));
        assert!(matches!(
            KdTree::new(&[1.0, 2.0, 3.0], 2),
            Err(Error::ShapeMismatch { .. })
        ));
        assert_eq!(
            KdTree::new(&[1.0, 2.0, 3.0, f64::NAN], 2).unwrap_err(),
            Error::NonFinite { vertex: 1 }
        );
        let tree = KdTree::new(&[1.0, 2.0, 3.0, 4.0], 2).unwrap();
        assert!(matches!(
            tree.nearest(&[1.0]),
            Err(Error::ShapeMismatch { .. })
        ));
        assert_eq!(
            tree.nearest(&[1.0, f64::INFINITY]).unwrap_err(),
            Error::NonFinite { vertex: 0 }
        );
        let mut out = [0usize; 2];
        assert!(matches!(
            tree.nearest_all(&[1.0, 2.0, 3.0], &mut out),
            Err(Error::ShapeMismatch { .. })
        ));
        assert_eq!(
            tree.nearest_all(&[1.0, 2.0, f64::NAN, 0.0], &mut out)
                .unwrap_err(),
            Error::NonFinite { vertex: 1 }
        );
        let mut d2 = [0.0; 1];
        assert!(matches!(
            tree.nearest_all_with_distances(&[1.0, 2.0, 3.0, 4.0], &mut out, &mut d2),
            Err(Error::ShapeMismatch { .. })
        ));
    }

    #[test]
    fn huge_coordinates_do_not_break_ties() {
        // Squared distances overflow to infinity: every point ties at ∞, lowest index wins.
        let pts = [1e300, -1e300, 3e300, 2e300];
        let tree = KdTree::with_leaf_size(&pts, 1, 1).unwrap();
        let nn = tree.nearest(&[-1.7e308]).unwrap();
        assert_eq!(nn.index, 0);
        assert_eq!(nn.index, brute(&pts, 1, &[-1.7e308]).0);
    }
}
