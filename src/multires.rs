//! The multi-resolution match: a mesh larger than the working resolution is simplified
//! (`duofm_kernel::mesh::simplify`, quadric-error edge collapse) and matched there, and the
//! map is brought back to every vertex of both full meshes.
//!
//! The way back: every fine source vertex `x` has a place on the coarse source surface, a
//! coarse triangle `(c₀, c₁, c₂)` and barycentric weights `(w₀, w₁, w₂)`. The coarse map sends
//! each corner to a coarse target vertex, which is a fine target vertex (the simplification
//! keeps input vertices), so `y = Σ w_i x_B(T(c_i))` is a point of the target's space near its
//! surface, and `x` is sent to the fine target vertex nearest to `y` (an exact 3-D k-d tree).
//! (A local search among the fine target vertices by the working bases carried to them did
//! worse on subdivided FAUST_r pairs: docs/experiments.md.)
//! Where the three corners' images are far apart (a seam of the coarse map), `y` falls near
//! one of them or between; the map then is as good as the coarse one there.

use duofm_kernel::correspondence::KdTree;
use duofm_kernel::mesh::{normalize_unit_area, simplify, Simplified, TriMesh};

/// The network's training resolution: meshes are matched at about this many vertices.
pub const WORKING_VERTICES: usize = 5000;

/// Meshes with up to this many times the working resolution are matched as they are.
pub const SIMPLIFY_ABOVE: usize = 10;

/// The simplification to match instead of `fine` (cleaned, unit area): `None` when it has at
/// most `SIMPLIFY_ABOVE × working` vertices (or `working` is 0), else its simplification to
/// `working` vertices with the coarse mesh rescaled to unit area, as the network expects (the
/// way back reads only its triangles, `kept` and `location`).
pub fn working_mesh(fine: &TriMesh, working: usize) -> Result<Option<Simplified>, String> {
    if working == 0 || fine.n_vertices() <= SIMPLIFY_ABOVE.saturating_mul(working) {
        return Ok(None);
    }
    let mut s = simplify(fine, working.max(4)).map_err(|e| format!("simplification: {e}"))?;
    normalize_unit_area(&mut s.mesh).map_err(|e| format!("simplification: {e}"))?;
    Ok(Some(s))
}

/// The fine map `T₁₂` (one fine target vertex per fine source vertex) from the map `t12`
/// between the working meshes (module docs). `sa`/`sb` are the simplifications, `None`
/// where a mesh was matched as it is.
pub fn lift(
    a: &TriMesh,
    sa: Option<&Simplified>,
    b: &TriMesh,
    sb: Option<&Simplified>,
    t12: &[usize],
) -> Result<Vec<usize>, String> {
    // The fine target vertex of each working target vertex.
    let fine_b = |c: usize| sb.map_or(c, |s| s.kept[c] as usize);
    let Some(sa) = sa else {
        // The source is matched as it is: each vertex's image is a fine target vertex.
        return Ok(t12.iter().map(|&c| fine_b(c)).collect());
    };
    let fa = sa.mesh.faces();
    let pts: Vec<f64> = b.vertices().iter().flatten().copied().collect();
    let tree = KdTree::new(&pts, 3).map_err(|e| e.to_string())?;
    let pb = b.vertices();
    let bad = || "simplification: a vertex without a place on the coarse surface".to_string();
    let mut queries = Vec::with_capacity(3 * a.n_vertices());
    for l in &sa.location {
        let (f, w) = (l.face, l.bary);
        let t = fa.get(f as usize).ok_or_else(bad)?;
        let mut y = [0.0; 3];
        for (c, &wc) in t.iter().zip(&w) {
            let p = pb[fine_b(t12[*c as usize])];
            for i in 0..3 {
                y[i] += wc * p[i];
            }
        }
        queries.extend_from_slice(&y);
    }
    let mut out = vec![0usize; a.n_vertices()];
    tree.nearest_all(&queries, &mut out)
        .map_err(|e| e.to_string())?;
    Ok(out)
}
