//! Fill-reducing orderings for sparse symmetric factorisations.
//!
//! [`nested_dissection`] is George's automatic nested dissection on the graph of the
//! matrix: in each connected piece, a breadth-first level structure is grown from a
//! pseudo-peripheral vertex, the middle level (trimmed to the vertices that touch the next
//! level) becomes a separator ordered last, and the two sides are ordered recursively.
//! Pieces of at most [`LEAF_SIZE`] vertices are ordered by reverse Cuthill–McKee. On the
//! 2-manifold meshes of this project the level sets are short rings, so the separators
//! are `O(√n)` and the Cholesky fill stays near `O(n log n)`.
//!
//! The result is a permutation `perm` with `perm[new] = old`.

use super::Csr;
use crate::scalar::Scalar;
use alloc::vec::Vec;

/// Pieces at most this large are not dissected further.
pub const LEAF_SIZE: usize = 48;

/// Symmetric adjacency (no self loops) of the pattern of `a` (which must be square;
/// the pattern is symmetrised).
pub(crate) fn adjacency<T: Scalar>(a: &Csr<T>) -> (Vec<usize>, Vec<usize>) {
    let n = a.nrows();
    let mut deg = alloc::vec![0usize; n + 1];
    for i in 0..n {
        for &j in a.row(i).0 {
            if j != i {
                deg[i + 1] += 1;
                deg[j + 1] += 1;
            }
        }
    }
    for i in 0..n {
        deg[i + 1] += deg[i];
    }
    let mut next = deg.clone();
    let mut adj = alloc::vec![0usize; deg[n]];
    for i in 0..n {
        for &j in a.row(i).0 {
            if j != i {
                adj[next[i]] = j;
                next[i] += 1;
                adj[next[j]] = i;
                next[j] += 1;
            }
        }
    }
    // Sort and deduplicate each list.
    let mut ptr = alloc::vec![0usize; n + 1];
    let mut out = Vec::with_capacity(adj.len());
    for i in 0..n {
        let s = &mut adj[deg[i]..deg[i + 1]];
        s.sort_unstable();
        let mut last = usize::MAX;
        for &j in s.iter() {
            if j != last {
                out.push(j);
                last = j;
            }
        }
        ptr[i + 1] = out.len();
    }
    (ptr, out)
}

struct Graph<'a> {
    ptr: &'a [usize],
    adj: &'a [usize],
}

impl Graph<'_> {
    fn nbrs(&self, v: usize) -> &[usize] {
        &self.adj[self.ptr[v]..self.ptr[v + 1]]
    }
}

/// BFS inside the piece marked `mark[v] == tag`, from `root`; fills `order` (BFS order)
/// and `level`; returns the number of levels.
fn bfs(
    g: &Graph,
    mark: &[u32],
    tag: u32,
    root: usize,
    level: &mut [u32],
    order: &mut Vec<usize>,
) -> usize {
    order.clear();
    order.push(root);
    level[root] = 0;
    let mut head = 0;
    let mut depth = 0;
    // `level` doubles as the visited flag: u32::MAX means unvisited.
    while head < order.len() {
        let v = order[head];
        head += 1;
        let lv = level[v];
        depth = depth.max(lv as usize + 1);
        for &u in g.nbrs(v) {
            if mark[u] == tag && level[u] == u32::MAX {
                level[u] = lv + 1;
                order.push(u);
            }
        }
    }
    depth
}

/// Computes a nested-dissection ordering of the (symmetrised) pattern of `a`.
pub fn nested_dissection<T: Scalar>(a: &Csr<T>) -> Vec<usize> {
    let n = a.nrows();
    let (ptr, adj) = adjacency(a);
    let g = Graph {
        ptr: &ptr,
        adj: &adj,
    };
    let mut perm = alloc::vec![usize::MAX; n];
    let mut mark = alloc::vec![0u32; n];
    let mut level = alloc::vec![u32::MAX; n];
    let mut order = Vec::new();
    let mut next_tag = 1u32;
    // Work items: (vertices of the piece, first output position).
    let mut stack: Vec<(Vec<usize>, usize)> = alloc::vec![((0..n).collect(), 0)];
    while let Some((piece, lo)) = stack.pop() {
        let tag = next_tag;
        next_tag += 1;
        for &v in &piece {
            mark[v] = tag;
            level[v] = u32::MAX;
        }
        // Split into connected components first (the breadth-first search that finds a
        // connected piece is also the first sweep of its pseudo-peripheral search).
        let mut comps: Vec<Vec<usize>> = Vec::new();
        let mut first_depth = 0;
        for &v in &piece {
            if level[v] == u32::MAX {
                first_depth = bfs(&g, &mark, tag, v, &mut level, &mut order);
                comps.push(order.clone());
            }
        }
        if comps.len() > 1 {
            let mut pos = lo;
            for c in comps {
                let len = c.len();
                stack.push((c, pos));
                pos += len;
            }
            continue;
        }
        let comp = comps.pop().unwrap_or_default();
        let (root, depth) =
            pseudo_peripheral(&g, &mark, tag, comp[0], first_depth, &mut level, &mut order);
        if comp.len() <= LEAF_SIZE {
            // Reverse Cuthill–McKee from a pseudo-peripheral vertex.
            for &v in &comp {
                level[v] = u32::MAX;
            }
            rcm(&g, &mark, tag, root, &mut level, &mut order);
            for (k, &v) in order.iter().rev().enumerate() {
                perm[lo + k] = v;
            }
            continue;
        }
        // `order` and `level` hold the breadth-first search from `root`.
        if depth < 3 {
            // Too shallow to separate: order as a leaf.
            for (k, &v) in order.iter().rev().enumerate() {
                perm[lo + k] = v;
            }
            continue;
        }
        // Middle level by count.
        let mut count = alloc::vec![0usize; depth];
        for &v in &order {
            count[level[v] as usize] += 1;
        }
        let half = comp.len() / 2;
        let mut acc = 0;
        let mut mid = 1;
        for (l, &c) in count.iter().enumerate() {
            acc += c;
            if acc >= half {
                mid = l.clamp(1, depth - 2);
                break;
            }
        }
        let mid = mid as u32;
        let (mut side_a, mut side_b, mut sep) = (Vec::new(), Vec::new(), Vec::new());
        for &v in &order {
            let l = level[v];
            if l < mid {
                side_a.push(v);
            } else if l > mid {
                side_b.push(v);
            } else if g
                .nbrs(v)
                .iter()
                .any(|&u| mark[u] == tag && level[u] == mid + 1)
            {
                sep.push(v);
            } else {
                side_a.push(v);
            }
        }
        let (la, lb) = (side_a.len(), side_b.len());
        for (k, &v) in sep.iter().enumerate() {
            perm[lo + la + lb + k] = v;
        }
        stack.push((side_a, lo));
        stack.push((side_b, lo + la));
    }
    debug_assert!(perm.iter().all(|&p| p < n));
    perm
}

/// A pseudo-peripheral vertex of the piece `tag` (George and Liu's search: repeatedly the
/// farthest vertex of smallest degree, while the depth grows; at most four more sweeps), given
/// the breadth-first search from `start` already in `order` and `level` (depth
/// `start_depth`). Returns the vertex and its depth, with its breadth-first search left in
/// `order` and `level`.
fn pseudo_peripheral(
    g: &Graph,
    mark: &[u32],
    tag: u32,
    start: usize,
    start_depth: usize,
    level: &mut [u32],
    order: &mut Vec<usize>,
) -> (usize, usize) {
    let (mut root, mut depth) = (start, start_depth);
    for sweep in 1..=4 {
        // Farthest vertex of smallest degree.
        let last = level[*order.last().unwrap_or(&root)];
        let cand = order
            .iter()
            .copied()
            .filter(|&v| level[v] == last)
            .min_by_key(|&v| g.nbrs(v).len())
            .unwrap_or(root);
        for &v in order.iter() {
            level[v] = u32::MAX;
        }
        let d = bfs(g, mark, tag, cand, level, order);
        // Not deeper (or the last sweep): keep the sweep from `cand` (its order is what
        // the caller uses).
        if d <= depth || sweep == 4 {
            return (cand, d);
        }
        (root, depth) = (cand, d);
    }
    (root, depth)
}

/// Cuthill–McKee order (neighbours by increasing degree) from `root` into `order`.
fn rcm(g: &Graph, mark: &[u32], tag: u32, root: usize, level: &mut [u32], order: &mut Vec<usize>) {
    order.clear();
    order.push(root);
    level[root] = 0;
    let mut head = 0;
    let mut buf: Vec<usize> = Vec::new();
    while head < order.len() {
        let v = order[head];
        head += 1;
        buf.clear();
        for &u in g.nbrs(v) {
            if mark[u] == tag && level[u] == u32::MAX {
                level[u] = 0;
                buf.push(u);
            }
        }
        buf.sort_by_key(|&u| g.nbrs(u).len());
        order.extend_from_slice(&buf);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{cotan_laplacian, COTAN_DENOM_EPS};
    use crate::mesh::shapes::icosphere;

    #[test]
    fn is_a_permutation() {
        let m = icosphere(3);
        let l = cotan_laplacian(&m, COTAN_DENOM_EPS);
        let p = nested_dissection(&l);
        let mut seen = alloc::vec![false; p.len()];
        for &v in &p {
            assert!(!seen[v]);
            seen[v] = true;
        }
        assert!(seen.iter().all(|&s| s));
    }
}
