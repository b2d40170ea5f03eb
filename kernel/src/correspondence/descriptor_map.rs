//! A map between two shapes from descriptors alone, without a network: the classical
//! orientation-aware functional map (Ren, Poulenard, Wonka & Ovsjanikov 2018, "Continuous
//! and orientation-preserving correspondences via functional maps"), here in DUO-FM's
//! regularised solve.
//!
//! Each shape gets its WKS channels `fᵢ` (`descriptors::wks`) and their orientation fields
//! `wᵢ = ⟨n × ∇f̃ᵢ, ∇f̃ⱼ⟩` (`descriptors::orientation`). An orientation-preserving isometry
//! `T` keeps both, `fᵢ ∘ T = fᵢ` and `wᵢ ∘ T = wᵢ`, where a reflection keeps `fᵢ` and negates
//! `wᵢ`: so carrying `[f, w]` of the source to `[f, w]` of the target
//! (`fmap::pair_loss`, DUO-FM eq. 1 with the resolvent mask) singles out the map that keeps
//! left and right, which WKS alone cannot. The functional map becomes a vertex map by
//! nearest neighbours (`map_from_fmap`) and is refined by ZoomOut (Melzi et al. 2019).
//! With the fields negated on one side and a shape against itself, the same solve gives the
//! shape's reflective symmetry (`correspondence::symmetry`).
//!
//! WKS describes the intrinsic geometry only, so the map is good where the pair is close
//! to isometric and the shapes have distinct features, and it knows nothing of what a
//! network learned: the orientation repair (`matching`) uses it as a second candidate for a
//! network map that looks broken and keeps whichever map's health report is better.
//!
//! As for the symmetry, the outcome depends on how much the WKS channels are smoothed before
//! their gradients are taken, so the map is computed for each smoothing of
//! [`SymmetryParams`] and the one that looks most like an orientation-keeping, untorn map is
//! kept: the smallest `mirrored + 10·jumps` of its health report (`correspondence::health`).

use alloc::vec::Vec;

use crate::correspondence::symmetry::{SymmetryParams, JUMPS_WEIGHT};
use crate::correspondence::{map_from_fmap, map_health, zoomout};
use crate::descriptors::{orientation_descriptors, wks, OrientationParams, WksParams};
use crate::error::{Error, Result};
use crate::fmap::{pair_loss, FmapParams, PairShape};
use crate::io::shape_npz::ShapeData;

/// One shape as [`descriptor_candidate`] reads it: precomputation, map data, WKS (`n × d`).
pub(crate) type Side<'a> = (&'a ShapeData, &'a PairShape, &'a [f64]);

/// The map `a → b` whose functional map carries `[f, w]` of `a` to `[f, ±w]` of `b`
/// (`−` when `reflect`), refined by ZoomOut.
#[allow(clippy::too_many_arguments)]
pub(crate) fn descriptor_candidate(
    a: Side<'_>,
    b: Side<'_>,
    fm: &FmapParams,
    p: &SymmetryParams,
    d: usize,
    o: &OrientationParams,
    reflect: bool,
) -> Result<Vec<usize>> {
    let wa = orientation_descriptors(a.0, a.2, d, o)?;
    // A shape against itself (the symmetry) needs its fields once.
    let wb = if core::ptr::eq(a.0, b.0) {
        None
    } else {
        Some(orientation_descriptors(b.0, b.2, d, o)?)
    };
    let stack = |f: &[f64], w: &[f64], sign: f64| -> Vec<f64> {
        let mut x = Vec::with_capacity(2 * f.len());
        for (fr, wr) in f.chunks_exact(d).zip(w.chunks_exact(d)) {
            x.extend_from_slice(fr);
            x.extend(wr.iter().map(|v| sign * v));
        }
        x
    };
    let xa = stack(a.2, &wa, 1.0);
    let xb = stack(
        b.2,
        wb.as_deref().unwrap_or(&wa),
        if reflect { -1.0 } else { 1.0 },
    );
    let out = pair_loss(a.1, b.1, &xa, &xb, 2 * d, fm, None)?;
    let (na, ka, nb, kb) = (a.0.n(), a.0.evals.len(), b.0.n(), b.0.evals.len());
    let mut s = map_from_fmap(&a.0.evecs, na, ka, &b.0.evecs, nb, kb, &out.c, fm.k)?;
    let kz = p.k_zoomout.min(ka).min(kb);
    if kz > fm.k {
        zoomout(
            &a.0.evecs,
            na,
            ka,
            &a.0.mass,
            &b.0.evecs,
            nb,
            kb,
            &mut s,
            fm.k,
            kz,
            p.zoomout_step.max(1),
        )?;
    }
    Ok(s)
}

/// The orientation-preserving map `a → b` from descriptors alone (one target vertex per
/// source vertex; see the module docs), and its score `mirrored + 10·jumps` (smaller is
/// better). Each side is a shape's precomputation and its map-layer data for `fm`.
///
/// Fails with [`Error::InvalidParameter`] when a spectrum is shorter than the map's size.
pub fn descriptor_map(
    a: (&ShapeData, &PairShape),
    b: (&ShapeData, &PairShape),
    fm: &FmapParams,
    p: &SymmetryParams,
) -> Result<(Vec<usize>, f64)> {
    let fa = wks(&a.0.evals, &a.0.evecs, a.0.n(), &WksParams::default())?;
    let fb = wks(&b.0.evals, &b.0.evecs, b.0.n(), &WksParams::default())?;
    let d = fa.len() / a.0.n().max(1);
    let ld = a.0.evals.len().min(b.0.evals.len());
    let mut best: Option<(f64, Vec<usize>)> = None;
    for &k_smooth in &p.smoothings {
        let o = OrientationParams {
            k_smooth: k_smooth.min(ld),
            ..p.orientation
        };
        let t = descriptor_candidate((a.0, a.1, &fa), (b.0, b.1, &fb), fm, p, d, &o, false)?;
        let h = map_health(&a.0.vertices, &a.0.faces, &b.0.vertices, &b.0.faces, &t)?;
        let score = h.mirrored + JUMPS_WEIGHT * h.jumps;
        if best.as_ref().is_none_or(|b| score < b.0) {
            best = Some((score, t));
        }
    }
    best.map(|(s, t)| (t, s)).ok_or(Error::InvalidParameter {
        what: "descriptor map: no smoothing to try",
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::matching::match_params;
    use crate::mesh::normalize_unit_area;
    use crate::mesh::shapes::demo_pair;
    use crate::precompute::precompute;

    #[test]
    fn finds_the_pose_change_of_the_default_pair() {
        // The figure and its posed copy: the true map is the identity, and the figure has no
        // mirror symmetry for WKS to be fooled by, only near-symmetric limbs.
        let (mut a, mut b) = demo_pair(3);
        normalize_unit_area(&mut a).unwrap();
        normalize_unit_area(&mut b).unwrap();
        let fm = match_params();
        let side = |m: &crate::mesh::TriMesh| {
            let d = precompute(m, 128, 0).unwrap();
            let p = PairShape::new(&d.evecs, &d.evals, &d.mass, Vec::new(), &[], &fm).unwrap();
            (d, p)
        };
        let ((da, pa), (db, pb)) = (side(&a), side(&b));
        let (t, score) =
            descriptor_map((&da, &pa), (&db, &pb), &fm, &SymmetryParams::default()).unwrap();
        let v = b.vertices();
        let dist = |i: usize, j: usize| {
            libm::sqrt((0..3).map(|c| (v[i][c] - v[j][c]).powi(2)).sum::<f64>())
        };
        let edge = {
            let f = b.faces()[0];
            dist(f[0] as usize, f[1] as usize)
        };
        let close = (0..t.len()).filter(|&i| dist(t[i], i) < 2.0 * edge).count();
        assert!(
            close as f64 > 0.9 * t.len() as f64,
            "{close} of {}",
            t.len()
        );
        let h = map_health(&da.vertices, &da.faces, &db.vertices, &db.faces, &t).unwrap();
        assert!(h.mirrored < 0.1 && score < 0.2, "{h:?}, score {score}");
    }
}
