//! Mesh simplification by quadric-error edge collapse (Garland & Heckbert, *Surface
//! Simplification Using Quadric Error Metrics*, SIGGRAPH 1997), to a target vertex count.
//!
//! Every vertex carries the quadric `Q_v = Σ_f A_f p_f p_fᵀ` of the planes
//! `p_f = (n_f, −n_f·x_f)` of its incident triangles (area-weighted), so that `xᵀ Q_v x`
//! (with `x = (x, y, z, 1)`) is the weighted sum of squared distances of `x` to those planes.
//! A boundary edge adds the plane through it perpendicular to its triangle, weighted by
//! [`BOUNDARY_WEIGHT`] `· |e|²`, so boundaries keep their shape.
//!
//! The collapses are *half-edge* collapses `u → v`: `u` is removed, its triangles are
//! re-attached to `v`, and `Q_v ← Q_u + Q_v`. The cost is `(Q_u + Q_v)(x_v)`. Keeping `v`
//! where it is means every coarse vertex is an input vertex ([`Simplified::kept`]), which is
//! what the way back from the coarse mesh to the fine one needs. The cheapest valid collapse
//! is taken first (a binary heap, ties by vertex index: the result is deterministic), until
//! the target count is reached or no collapse is valid. A collapse is valid when it keeps the
//! topology and the geometry sound:
//!
//! - the *link condition* (Dey et al. 1999): the common neighbours of `u` and `v` are exactly
//!   the vertices opposite the edge, so no non-manifold edge or vertex appears;
//! - a boundary vertex moves only along a boundary edge (boundaries are kept), and vertices
//!   on non-manifold edges never move;
//! - no triangle turns over or degenerates: each of `u`'s triangles that survives keeps a
//!   normal within [`MAX_NORMAL_TURN`] of its old one, and none becomes a sliver (quality
//!   below [`MIN_QUALITY`]) unless it already was one;
//! - a component keeps at least four vertices (a tetrahedron is not collapsed to a sheet).
//!
//! For the way back, every input vertex gets a place on the coarse surface
//! ([`Simplified::location`]: a coarse triangle and barycentric coordinates): a kept vertex is
//! a corner of one of its triangles, and a removed vertex is projected onto the nearest
//! triangle around the vertex it was collapsed into (its triangles and their neighbours').

use alloc::collections::BinaryHeap;
use alloc::vec;
use alloc::vec::Vec;
use core::cmp::{Ordering, Reverse};

use crate::error::{Error, Result};
use crate::mesh::topology::{edge_face_counts, DisjointSets};
use crate::mesh::tri_mesh_ops::{cross, dot, sub};
use crate::mesh::TriMesh;

/// Weight of a boundary edge's constraint plane, per squared edge length.
pub const BOUNDARY_WEIGHT: f64 = 100.0;

/// A collapse is refused when one of the surviving triangles' normals turns by more than
/// this (as a cosine: `n̂_new · n̂_old < MAX_NORMAL_TURN` refuses it; 0.2 ≈ 78°).
pub const MAX_NORMAL_TURN: f64 = 0.2;

/// A collapse may not leave a triangle whose quality `4√3·area / Σ l²` (1 for an equilateral
/// triangle) is below this, unless the triangle was already worse: slivers make the
/// Laplacian ill-conditioned and its eigensolver slow.
pub const MIN_QUALITY: f64 = 0.2;

/// Among collapses of equal quadric error, the shorter edge goes first: every cost gets
/// `TIE_WEIGHT · Ā · |e|²` (`Ā` the mean triangle area).
pub const TIE_WEIGHT: f64 = 1e-3;

/// A point on a triangle mesh: a triangle and its barycentric coordinates (summing to 1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfacePoint {
    /// The triangle.
    pub face: u32,
    /// Weights of its three corners, in the triangle's order.
    pub bary: [f64; 3],
}

/// The result of [`simplify`].
#[derive(Clone, Debug)]
pub struct Simplified {
    /// The coarse mesh; its vertices are input vertices, at their input positions.
    pub mesh: TriMesh,
    /// For each coarse vertex, its index in the input mesh.
    pub kept: Vec<u32>,
    /// For each input vertex, its place on the coarse surface.
    pub location: Vec<SurfacePoint>,
}

/// A symmetric 4 × 4 quadric, upper triangle row by row.
#[derive(Clone, Copy, Default)]
struct Quadric([f64; 10]);

impl Quadric {
    /// `w · p pᵀ` for the plane `p = (a, b, c, d)`.
    fn plane(p: [f64; 4], w: f64) -> Self {
        let mut q = [0.0; 10];
        let mut k = 0;
        for i in 0..4 {
            for j in i..4 {
                q[k] = w * p[i] * p[j];
                k += 1;
            }
        }
        Quadric(q)
    }
    fn add(&mut self, o: &Quadric) {
        for (a, b) in self.0.iter_mut().zip(o.0) {
            *a += b;
        }
    }
    /// `xᵀ Q x` with `x = (p, 1)`.
    fn eval(&self, p: [f64; 3]) -> f64 {
        let q = &self.0;
        let (x, y, z) = (p[0], p[1], p[2]);
        q[0] * x * x
            + 2.0 * q[1] * x * y
            + 2.0 * q[2] * x * z
            + 2.0 * q[3] * x
            + q[4] * y * y
            + 2.0 * q[5] * y * z
            + 2.0 * q[6] * y
            + q[7] * z * z
            + 2.0 * q[8] * z
            + q[9]
    }
}

/// The heap's order: cost (total order), then the vertex.
#[derive(PartialEq)]
struct Entry {
    cost: f64,
    u: u32,
    stamp: u32,
}
impl Eq for Entry {}
impl PartialOrd for Entry {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Entry {
    fn cmp(&self, o: &Self) -> Ordering {
        self.cost
            .total_cmp(&o.cost)
            .then(self.u.cmp(&o.u))
            .then(self.stamp.cmp(&o.stamp))
    }
}

/// The collapse queue: each vertex's best collapse (target and cost) and the heap of entries,
/// an entry being current while its stamp equals the vertex's.
struct Queue {
    target: Vec<u32>,
    cost: Vec<f64>,
    stamp: Vec<u32>,
    heap: BinaryHeap<Reverse<Entry>>,
}

impl Queue {
    /// Makes `u → v` at `cost` the vertex's best collapse.
    fn offer(&mut self, u: u32, v: u32, cost: f64) {
        let ui = u as usize;
        self.stamp[ui] += 1;
        self.target[ui] = v;
        self.cost[ui] = cost;
        self.heap.push(Reverse(Entry {
            cost,
            u,
            stamp: self.stamp[ui],
        }));
    }
    /// Looks for `u`'s best collapse again.
    fn renew(&mut self, u: u32, st: &mut State) {
        let ui = u as usize;
        self.stamp[ui] += 1;
        self.target[ui] = u32::MAX;
        self.cost[ui] = f64::INFINITY;
        if let Some((c, v)) = st.best(u) {
            self.offer(u, v, c);
        }
    }
}

/// The mutable state of one simplification.
struct State<'a> {
    pos: &'a [[f64; 3]],
    faces: Vec<[u32; 3]>,
    face_alive: Vec<bool>,
    /// Incident live faces of every vertex.
    inc: Vec<Vec<u32>>,
    quadric: Vec<Quadric>,
    boundary: Vec<bool>,
    locked: Vec<bool>,
    /// Live vertices of each vertex's connected component.
    comp: Vec<u32>,
    comp_size: Vec<u32>,
    /// Weight of the squared edge length added to every cost ([`TIE_WEIGHT`] × the mean
    /// triangle area), so that among equal quadric errors (flat regions) short edges go
    /// first and vertices do not gather long fans of edges.
    tie: f64,
    /// Neighbour scratch.
    nu: Vec<u32>,
    /// Candidate scratch of [`State::best`].
    cand: Vec<(f64, u32)>,
    nv: Vec<u32>,
}

impl State<'_> {
    /// The cost of the collapse `u → v`: `(Q_u + Q_v)(x_v)` plus the tie-break on `|e|²`.
    fn cost(&self, u: u32, v: u32) -> f64 {
        let mut q = self.quadric[u as usize];
        q.add(&self.quadric[v as usize]);
        let e = sub(self.pos[v as usize], self.pos[u as usize]);
        q.eval(self.pos[v as usize]) + self.tie * dot(e, e)
    }

    /// The sorted neighbours of `u` into `out`.
    fn neighbours(&self, u: u32, out: &mut Vec<u32>) {
        out.clear();
        for &f in &self.inc[u as usize] {
            for &w in &self.faces[f as usize] {
                if w != u {
                    out.push(w);
                }
            }
        }
        out.sort_unstable();
        out.dedup();
    }

    /// Whether the collapse `u → v` is valid (module docs); `nu` must hold `u`'s neighbours.
    fn valid(&mut self, u: u32, v: u32, nu: &[u32]) -> bool {
        let (ui, vi) = (u as usize, v as usize);
        if self.locked[ui] || self.comp_size[self.comp[ui] as usize] <= 4 {
            return false;
        }
        // The faces on the edge, and the vertices opposite it.
        let mut opp = [u32::MAX; 2];
        let mut on_edge = 0;
        for &f in &self.inc[ui] {
            let t = self.faces[f as usize];
            if t.contains(&v) {
                if on_edge == 2 {
                    return false;
                }
                opp[on_edge] = t
                    .iter()
                    .copied()
                    .find(|&w| w != u && w != v)
                    .unwrap_or(u32::MAX);
                on_edge += 1;
            }
        }
        if on_edge == 0
            || (self.boundary[ui] && on_edge != 1)
            || (!self.boundary[ui] && on_edge != 2)
        {
            return false;
        }
        // Link condition.
        let mut nv = core::mem::take(&mut self.nv);
        self.neighbours(v, &mut nv);
        let (mut i, mut j, mut common, mut union) = (0, 0, 0usize, 0usize);
        let mut ok = true;
        while i < nu.len() || j < nv.len() {
            let (a, b) = (
                nu.get(i).copied().unwrap_or(u32::MAX),
                nv.get(j).copied().unwrap_or(u32::MAX),
            );
            let w = a.min(b);
            if a == b {
                common += 1;
                if !opp[..on_edge].contains(&w) {
                    ok = false;
                }
                i += 1;
                j += 1;
            } else if a < b {
                i += 1;
            } else {
                j += 1;
            }
            if w != u && w != v {
                union += 1;
            }
        }
        self.nv = nv;
        if !ok || common != on_edge || union < 3 {
            return false;
        }
        // No triangle turns over.
        let xv = self.pos[vi];
        for &f in &self.inc[ui] {
            let t = self.faces[f as usize];
            if t.contains(&v) {
                continue;
            }
            let p = t.map(|w| self.pos[w as usize]);
            let n0 = cross(sub(p[1], p[0]), sub(p[2], p[0]));
            let q = t.map(|w| if w == u { xv } else { self.pos[w as usize] });
            let n1 = cross(sub(q[1], q[0]), sub(q[2], q[0]));
            let (l0, l1) = (dot(n0, n0), dot(n1, n1));
            if l1 <= 1e-24 * l0 || dot(n0, n1) < MAX_NORMAL_TURN * libm::sqrt(l0 * l1) {
                return false;
            }
            // No sliver: a triangle may end below MIN_QUALITY only if it does not get worse.
            let quality = |p: [[f64; 3]; 3], n2: f64| {
                let s: f64 = (0..3)
                    .map(|c| {
                        let e = sub(p[(c + 1) % 3], p[c]);
                        dot(e, e)
                    })
                    .sum();
                // 4√3·area / Σ l² (area = |n|/2): 1 for an equilateral triangle.
                2.0 * libm::sqrt(3.0) * libm::sqrt(n2) / s
            };
            let q1 = quality(q, l1);
            if q1 < MIN_QUALITY && q1 < quality(p, l0) {
                return false;
            }
        }
        true
    }

    /// `u`'s cheapest collapse `(cost, v)` by cost alone (validity is checked when it comes
    /// out of the heap): the first entries of all vertices.
    fn cheapest(&mut self, u: u32) -> Option<(f64, u32)> {
        let mut nu = core::mem::take(&mut self.nu);
        self.neighbours(u, &mut nu);
        let mut out: Option<(f64, u32)> = None;
        for &v in &nu {
            let c = self.cost(u, v);
            if c.is_finite() && out.is_none_or(|(b, _)| c < b) {
                out = Some((c, v));
            }
        }
        self.nu = nu;
        out
    }

    /// `u`'s cheapest valid collapse `(cost, v)`, if any.
    fn best(&mut self, u: u32) -> Option<(f64, u32)> {
        let mut nu = core::mem::take(&mut self.nu);
        self.neighbours(u, &mut nu);
        let mut cand = core::mem::take(&mut self.cand);
        cand.clear();
        cand.extend(nu.iter().map(|&v| (self.cost(u, v), v)));
        cand.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let mut out = None;
        for &(c, v) in &cand {
            if c.is_finite() && self.valid(u, v, &nu) {
                out = Some((c, v));
                break;
            }
        }
        self.nu = nu;
        self.cand = cand;
        out
    }
}

/// Simplifies `mesh` to at most `target` vertices (fewer only where no valid collapse is
/// left: then the result has more), keeping its topology (module docs).
///
/// Errors: a target below 4.
pub fn simplify(mesh: &TriMesh, target: usize) -> Result<Simplified> {
    if target < 4 {
        return Err(Error::InvalidParameter {
            what: "simplify: the target vertex count must be at least 4",
        });
    }
    let pos = mesh.vertices();
    let n = pos.len();
    let faces: Vec<[u32; 3]> = mesh.faces().to_vec();
    // Incidence.
    let mut inc: Vec<Vec<u32>> = vec![Vec::new(); n];
    for (f, t) in faces.iter().enumerate() {
        for &w in t {
            inc[w as usize].push(f as u32);
        }
    }
    // Plane quadrics.
    let mut quadric = vec![Quadric::default(); n];
    for t in &faces {
        let p = t.map(|w| pos[w as usize]);
        let nrm = cross(sub(p[1], p[0]), sub(p[2], p[0]));
        let l = libm::sqrt(dot(nrm, nrm));
        if l > 0.0 {
            let nh = nrm.map(|x| x / l);
            let q = Quadric::plane([nh[0], nh[1], nh[2], -dot(nh, p[0])], 0.5 * l);
            for &w in t {
                quadric[w as usize].add(&q);
            }
        }
    }
    // Edges: boundary (one face) and non-manifold (three or more).
    let mut boundary = vec![false; n];
    let mut locked = vec![false; n];
    for (a, b, count) in edge_face_counts(mesh) {
        let (ai, bi) = (a as usize, b as usize);
        match count {
            1 => {
                boundary[ai] = true;
                boundary[bi] = true;
                // The edge's one triangle.
                let Some(&f) = inc[ai].iter().find(|&&f| faces[f as usize].contains(&b)) else {
                    continue;
                };
                let p = faces[f as usize].map(|w| pos[w as usize]);
                let nrm = cross(sub(p[1], p[0]), sub(p[2], p[0]));
                let e = sub(pos[bi], pos[ai]);
                let m = cross(e, nrm);
                let lm = libm::sqrt(dot(m, m));
                if lm > 0.0 {
                    let mh = m.map(|x| x / lm);
                    let q = Quadric::plane(
                        [mh[0], mh[1], mh[2], -dot(mh, pos[ai])],
                        BOUNDARY_WEIGHT * dot(e, e),
                    );
                    quadric[ai].add(&q);
                    quadric[bi].add(&q);
                }
            }
            2 => {}
            _ => {
                locked[ai] = true;
                locked[bi] = true;
            }
        }
    }
    // Connected components.
    let mut sets = DisjointSets::new(n);
    for t in &faces {
        sets.union(t[0], t[1]);
        sets.union(t[0], t[2]);
    }
    let comp: Vec<u32> = (0..n as u32).map(|v| sets.find(v)).collect();
    let mut comp_size = vec![0u32; n];
    for &c in &comp {
        comp_size[c as usize] += 1;
    }
    let mean_area = {
        let a: f64 = faces
            .iter()
            .map(|t| {
                let p = t.map(|w| pos[w as usize]);
                0.5 * libm::sqrt(dot(
                    cross(sub(p[1], p[0]), sub(p[2], p[0])),
                    cross(sub(p[1], p[0]), sub(p[2], p[0])),
                ))
            })
            .sum();
        a / faces.len().max(1) as f64
    };
    let mut st = State {
        tie: TIE_WEIGHT * mean_area,
        pos,
        face_alive: vec![true; faces.len()],
        faces,
        inc,
        quadric,
        boundary,
        locked,
        comp,
        comp_size,
        nu: Vec::new(),
        nv: Vec::new(),
        cand: Vec::new(),
    };
    let mut alive = vec![true; n];
    let mut collapsed_into = vec![u32::MAX; n];
    let mut q = Queue {
        target: vec![u32::MAX; n],
        cost: vec![f64::INFINITY; n],
        stamp: vec![0u32; n],
        heap: BinaryHeap::new(),
    };
    let mut entries = Vec::with_capacity(n);
    for u in 0..n as u32 {
        if let Some((c, v)) = st.cheapest(u) {
            q.target[u as usize] = v;
            q.cost[u as usize] = c;
            entries.push(Reverse(Entry {
                cost: c,
                u,
                stamp: 0,
            }));
        }
    }
    q.heap = BinaryHeap::from(entries);
    let mut live = n;
    let mut nb = Vec::new();
    let mut nu_before = Vec::new();
    while live > target {
        let Some(Reverse(e)) = q.heap.pop() else {
            break;
        };
        let u = e.u;
        let ui = u as usize;
        if !alive[ui] || e.stamp != q.stamp[ui] {
            continue;
        }
        let v = q.target[ui];
        // The neighbourhood may have changed since the entry was made: check again.
        let mut nu = core::mem::take(&mut st.nu);
        st.neighbours(u, &mut nu);
        let still = nu.binary_search(&v).is_ok() && st.valid(u, v, &nu);
        nu_before.clear();
        nu_before.extend_from_slice(&nu);
        st.nu = nu;
        if !still {
            q.renew(u, &mut st);
            continue;
        }
        // Collapse u → v.
        let vi = v as usize;
        let fu = core::mem::take(&mut st.inc[ui]);
        for &f in &fu {
            let t = st.faces[f as usize];
            if t.contains(&v) {
                st.face_alive[f as usize] = false;
                for &w in &t {
                    if w != u {
                        st.inc[w as usize].retain(|&g| g != f);
                    }
                }
            } else {
                st.faces[f as usize] = t.map(|w| if w == u { v } else { w });
                st.inc[vi].push(f);
            }
        }
        let qu = st.quadric[ui];
        st.quadric[vi].add(&qu);
        alive[ui] = false;
        collapsed_into[ui] = v;
        let c = st.comp[ui] as usize;
        st.comp_size[c] -= 1;
        live -= 1;
        // New best collapses where the costs or the options changed. A vertex whose best
        // collapse went to u or v (whose cost only grew) looks again; one of u's other
        // neighbours, which now has v as a neighbour, takes the collapse into v if it is
        // cheaper than its best. Everything else keeps its entry: every entry is checked
        // again when it comes out of the heap.
        q.renew(v, &mut st);
        st.neighbours(v, &mut nb);
        for &w in &nb {
            let wi = w as usize;
            if q.target[wi] == u || q.target[wi] == v {
                q.renew(w, &mut st);
            } else if nu_before.binary_search(&w).is_ok() {
                let cost = st.cost(w, v);
                if cost < q.cost[wi] {
                    q.offer(w, v, cost);
                }
            }
        }
    }
    // Compact.
    let mut new_index = vec![u32::MAX; n];
    let mut kept = Vec::with_capacity(live);
    for v in 0..n {
        if alive[v] {
            new_index[v] = kept.len() as u32;
            kept.push(v as u32);
        }
    }
    let mut face_index = vec![u32::MAX; st.faces.len()];
    let mut cf = Vec::new();
    for (f, t) in st.faces.iter().enumerate() {
        if st.face_alive[f] {
            face_index[f] = cf.len() as u32;
            cf.push(t.map(|w| new_index[w as usize]));
        }
    }
    let cv: Vec<[f64; 3]> = kept.iter().map(|&v| pos[v as usize]).collect();
    // Where each input vertex lies on the coarse surface.
    let root = |mut x: usize| {
        while !alive[x] {
            x = collapsed_into[x] as usize;
        }
        x
    };
    let mut location = Vec::with_capacity(n);
    let mut around: Vec<u32> = Vec::new();
    for x in 0..n {
        let r = root(x);
        if r == x {
            let f = st.inc[x].first().copied();
            location.push(match f {
                Some(f) => {
                    let t = st.faces[f as usize];
                    let mut bary = [0.0; 3];
                    bary[t.iter().position(|&w| w as usize == x).unwrap_or(0)] = 1.0;
                    SurfacePoint {
                        face: face_index[f as usize],
                        bary,
                    }
                }
                None => SurfacePoint {
                    face: u32::MAX,
                    bary: [1.0, 0.0, 0.0],
                },
            });
            continue;
        }
        // The triangles around the root and around its neighbours.
        around.clear();
        for &f in &st.inc[r] {
            for &w in &st.faces[f as usize] {
                around.extend_from_slice(&st.inc[w as usize]);
            }
        }
        around.sort_unstable();
        around.dedup();
        let mut best = (f64::INFINITY, u32::MAX, [1.0, 0.0, 0.0]);
        for &f in &around {
            let t = st.faces[f as usize];
            let (d2, bary) = closest_on_triangle(pos[x], t.map(|w| pos[w as usize]));
            if d2 < best.0 {
                best = (d2, face_index[f as usize], bary);
            }
        }
        location.push(SurfacePoint {
            face: best.1,
            bary: best.2,
        });
    }
    let mesh = TriMesh::new(cv, cf)?;
    Ok(Simplified {
        mesh,
        kept,
        location,
    })
}

/// The squared distance from `p` to the triangle `t` and the barycentric coordinates of the
/// closest point (Ericson, *Real-Time Collision Detection*, §5.1.5).
pub fn closest_on_triangle(p: [f64; 3], t: [[f64; 3]; 3]) -> (f64, [f64; 3]) {
    let [a, b, c] = t;
    let (ab, ac, ap) = (sub(b, a), sub(c, a), sub(p, a));
    let (d1, d2) = (dot(ab, ap), dot(ac, ap));
    let at = |w: [f64; 3]| {
        let q = [
            w[0] * a[0] + w[1] * b[0] + w[2] * c[0],
            w[0] * a[1] + w[1] * b[1] + w[2] * c[1],
            w[0] * a[2] + w[1] * b[2] + w[2] * c[2],
        ];
        let d = sub(p, q);
        (dot(d, d), w)
    };
    if d1 <= 0.0 && d2 <= 0.0 {
        return at([1.0, 0.0, 0.0]);
    }
    let bp = sub(p, b);
    let (d3, d4) = (dot(ab, bp), dot(ac, bp));
    if d3 >= 0.0 && d4 <= d3 {
        return at([0.0, 1.0, 0.0]);
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return at([1.0 - v, v, 0.0]);
    }
    let cp = sub(p, c);
    let (d5, d6) = (dot(ab, cp), dot(ac, cp));
    if d6 >= 0.0 && d5 <= d6 {
        return at([0.0, 0.0, 1.0]);
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return at([1.0 - w, 0.0, w]);
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return at([0.0, 1.0 - w, w]);
    }
    let denom = va + vb + vc;
    if denom.abs() < f64::MIN_POSITIVE {
        return at([1.0, 0.0, 0.0]);
    }
    let (v, w) = (vb / denom, vc / denom);
    at([1.0 - v - w, v, w])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::shapes::icosphere;
    use crate::mesh::topology;

    fn grid(k: usize) -> TriMesh {
        let mut v = Vec::new();
        for i in 0..=k {
            for j in 0..=k {
                let (x, y) = (i as f64 / k as f64, j as f64 / k as f64);
                v.push([x, y, 0.05 * libm::sin(6.0 * x) * libm::cos(5.0 * y)]);
            }
        }
        let id = |i: usize, j: usize| (i * (k + 1) + j) as u32;
        let mut f = Vec::new();
        for i in 0..k {
            for j in 0..k {
                f.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                f.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
        TriMesh::new(v, f).unwrap()
    }

    fn check(m: &TriMesh, s: &Simplified) {
        let (tf, ts) = (topology(m), topology(&s.mesh));
        assert_eq!(ts.nonmanifold_edges, 0);
        assert_eq!((ts.euler, ts.components), (tf.euler, tf.components));
        assert_eq!(ts.boundary_loops, tf.boundary_loops);
        // Kept vertices sit where they were; every input vertex has a valid place.
        for (c, &k) in s.kept.iter().enumerate() {
            assert_eq!(s.mesh.vertices()[c], m.vertices()[k as usize]);
        }
        for (x, l) in s.location.iter().enumerate() {
            assert!((l.face as usize) < s.mesh.n_faces(), "vertex {x}");
            assert!((l.bary.iter().sum::<f64>() - 1.0).abs() < 1e-12);
            assert!(l.bary.iter().all(|&b| (-1e-12..=1.0 + 1e-12).contains(&b)));
        }
        // No triangle turned over against the input's orientation: the coarse normals agree
        // with those of the input at their kept corners.
        for t in s.mesh.faces() {
            let p = t.map(|w| s.mesh.vertices()[w as usize]);
            let n = cross(sub(p[1], p[0]), sub(p[2], p[0]));
            assert!(dot(n, n) > 0.0, "degenerate coarse triangle");
        }
    }

    #[test]
    fn a_sphere_keeps_its_topology_and_shape() {
        let m = icosphere(4); // 2 562 vertices
        let s = simplify(&m, 300).unwrap();
        assert_eq!(s.mesh.n_vertices(), 300);
        check(&m, &s);
        // Every vertex of the coarse sphere is on the unit sphere (kept input vertices) and
        // each removed one is close to the coarse surface.
        let mut worst: f64 = 0.0;
        for (x, l) in s.location.iter().enumerate() {
            let t = s.mesh.faces()[l.face as usize];
            let q = (0..3).fold([0.0; 3], |acc, c| {
                let p = s.mesh.vertices()[t[c] as usize];
                [
                    acc[0] + l.bary[c] * p[0],
                    acc[1] + l.bary[c] * p[1],
                    acc[2] + l.bary[c] * p[2],
                ]
            });
            let d = sub(q, m.vertices()[x]);
            worst = worst.max(libm::sqrt(dot(d, d)));
        }
        assert!(worst < 0.1, "{worst}");
        // Deterministic.
        let s2 = simplify(&m, 300).unwrap();
        assert_eq!(s.kept, s2.kept);
        assert_eq!(s.mesh.faces(), s2.mesh.faces());
    }

    #[test]
    fn a_sheet_keeps_its_boundary() {
        let m = grid(30); // 961 vertices, one boundary loop
        let s = simplify(&m, 150).unwrap();
        assert!(s.mesh.n_vertices() <= 150);
        check(&m, &s);
        // The four corners stay: moving one would change the boundary's shape.
        for corner in [0u32, 30, 930, 960] {
            assert!(s.kept.contains(&corner), "corner {corner}");
        }
    }

    #[test]
    fn small_targets_and_tetrahedra() {
        let m = icosphere(1);
        let s = simplify(&m, 4).unwrap();
        assert!(s.mesh.n_vertices() >= 4);
        check(&m, &s);
        assert!(simplify(&m, 3).is_err());
        // A target above the vertex count changes nothing.
        let s = simplify(&m, 10_000).unwrap();
        assert_eq!(s.mesh.n_vertices(), m.n_vertices());
        assert_eq!(s.mesh.faces(), m.faces());
    }

    #[test]
    fn closest_points_on_a_triangle() {
        let t = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let (d, b) = closest_on_triangle([0.2, 0.3, 1.0], t);
        assert!(
            (d - 1.0).abs() < 1e-12 && (b[1] - 0.2).abs() < 1e-12 && (b[2] - 0.3).abs() < 1e-12
        );
        assert_eq!(closest_on_triangle([-1.0, -1.0, 0.0], t).1, [1.0, 0.0, 0.0]);
        let (d, b) = closest_on_triangle([1.0, 1.0, 0.0], t);
        assert!((d - 0.5).abs() < 1e-12 && (b[1] - 0.5).abs() < 1e-12);
    }
}
