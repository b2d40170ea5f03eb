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

/// The mesh to match for `fine` (cleaned, unit area): itself when it has at most
/// `SIMPLIFY_ABOVE × working` vertices (or `working` is 0), else its simplification to
/// `working` vertices, rescaled to unit area, with the simplification kept for the way back.
pub fn working_mesh(
    fine: &TriMesh,
    working: usize,
) -> Result<(Option<TriMesh>, Option<Simplified>), String> {
    if working == 0 || fine.n_vertices() <= SIMPLIFY_ABOVE.saturating_mul(working) {
        return Ok((None, None));
    }
    let s = simplify(fine, working.max(4)).map_err(|e| format!("simplification: {e}"))?;
    let mut coarse = s.mesh.clone();
    normalize_unit_area(&mut coarse).map_err(|e| format!("simplification: {e}"))?;
    Ok((Some(coarse), Some(s)))
}

/// Every vertex of a mesh matched as it is, as a place on itself: a corner of one of its
/// triangles.
fn own_places(m: &TriMesh) -> Vec<(u32, [f64; 3])> {
    let mut loc = vec![(u32::MAX, [1.0, 0.0, 0.0]); m.n_vertices()];
    for (f, t) in m.faces().iter().enumerate() {
        for (c, &v) in t.iter().enumerate() {
            if loc[v as usize].0 == u32::MAX {
                let mut w = [0.0; 3];
                w[c] = 1.0;
                loc[v as usize] = (f as u32, w);
            }
        }
    }
    loc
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
    if sa.is_none() && sb.is_none() {
        return Ok(t12.to_vec());
    }
    let wa = sa.map_or(a, |s| &s.mesh);
    let loc_a: Vec<(u32, [f64; 3])> = match sa {
        Some(s) => s.location.iter().map(|l| (l.face, l.bary)).collect(),
        None => own_places(a),
    };
    let pts: Vec<f64> = b.vertices().iter().flatten().copied().collect();
    let tree = KdTree::new(&pts, 3).map_err(|e| e.to_string())?;
    let pb = b.vertices();
    let fa = wa.faces();
    let bad = || "simplification: a vertex without a place on the coarse surface".to_string();
    let mut queries = Vec::with_capacity(3 * a.n_vertices());
    for &(f, w) in &loc_a {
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
