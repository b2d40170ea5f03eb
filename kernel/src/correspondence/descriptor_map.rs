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
//! [`SymmetryParams`] and the best is kept by its health report (`correspondence::health`):
//! here the one that looks most like an orientation-keeping, untorn map, the smallest
//! `mirrored + 10·jumps`; for the symmetry the one that looks most like a reflection, the
//! largest `mirrored − 10·jumps` ([`best_candidate`] does both).

use alloc::vec::Vec;

use crate::correspondence::symmetry::{SymmetryParams, JUMPS_WEIGHT};
use crate::correspondence::{map_from_fmap, map_health, zoomout};
use crate::descriptors::{orientation_descriptors, OrientationParams};
use crate::error::{Error, Result};
use crate::fmap::{pair_loss, FmapParams, PairShape};
use crate::io::shape_npz::ShapeData;

/// One shape as the descriptor solves read it: its precomputation, its map-layer data and
/// its WKS channels (`descriptors::wks` with the default settings, `n × d`), computed once
/// by the caller and shared by the symmetry and the descriptor map.
#[derive(Clone, Copy, Debug)]
pub struct Described<'a> {
    /// The precomputation (cleaned, unit-area mesh and its spectrum).
    pub data: &'a ShapeData,
    /// Map-layer data for the solve's [`FmapParams`].
    pub pair: &'a PairShape,
    /// WKS channels, `n × d` row-major.
    pub wks: &'a [f64],
}

impl Described<'_> {
    /// The WKS width `d`; fails unless the channels are `n × d` with `d ≥ 1` and the map
    /// data is this shape's.
    fn width(&self) -> Result<usize> {
        let n = self.data.n();
        if n == 0 || self.wks.is_empty() || !self.wks.len().is_multiple_of(n) || self.pair.n != n {
            return Err(Error::InvalidParameter {
                what: "descriptor map: WKS or map data of another size than the shape",
            });
        }
        Ok(self.wks.len() / n)
    }
}

/// The map `a → b` whose functional map carries `[f, w]` of `a` to `[f, ±w]` of `b`
/// (`−` when `reflect`), refined by ZoomOut, for one smoothing `o` of the fields.
fn candidate(
    a: Described<'_>,
    b: Described<'_>,
    fm: &FmapParams,
    p: &SymmetryParams,
    d: usize,
    o: &OrientationParams,
    reflect: bool,
) -> Result<Vec<usize>> {
    let wa = orientation_descriptors(a.data, a.wks, d, o)?;
    // A shape against itself (the symmetry) needs its fields once.
    let wb = if core::ptr::eq(a.data, b.data) {
        None
    } else {
        Some(orientation_descriptors(b.data, b.wks, d, o)?)
    };
    let stack = |f: &[f64], w: &[f64], sign: f64| -> Vec<f64> {
        let mut x = Vec::with_capacity(2 * f.len());
        for (fr, wr) in f.chunks_exact(d).zip(w.chunks_exact(d)) {
            x.extend_from_slice(fr);
            x.extend(wr.iter().map(|v| sign * v));
        }
        x
    };
    let xa = stack(a.wks, &wa, 1.0);
    let xb = stack(
        b.wks,
        wb.as_deref().unwrap_or(&wa),
        if reflect { -1.0 } else { 1.0 },
    );
    let out = pair_loss(a.pair, b.pair, &xa, &xb, 2 * d, fm, None)?;
    let (na, ka, nb, kb) = (
        a.data.n(),
        a.data.evals.len(),
        b.data.n(),
        b.data.evals.len(),
    );
    let mut s = map_from_fmap(&a.data.evecs, na, ka, &b.data.evecs, nb, kb, &out.c, fm.k)?;
    let kz = p.k_zoomout.min(ka).min(kb);
    if kz > fm.k {
        zoomout(
            &a.data.evecs,
            na,
            ka,
            &a.data.mass,
            &b.data.evecs,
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

/// The best of the maps `a → b` over the smoothings of `p` (see the module docs) and its
/// score, smaller being better: `mirrored + 10·jumps` of its health report, or, when
/// `reflect` (the symmetry: `[f, w]` carried to `[f, −w]`), `10·jumps − mirrored`.
pub(crate) fn best_candidate(
    a: Described<'_>,
    b: Described<'_>,
    fm: &FmapParams,
    p: &SymmetryParams,
    reflect: bool,
) -> Result<(Vec<usize>, f64)> {
    let d = a.width()?;
    if b.width()? != d {
        return Err(Error::InvalidParameter {
            what: "descriptor map: the two shapes' WKS widths differ",
        });
    }
    let ld = a.data.evals.len().min(b.data.evals.len());
    if ld < fm.k {
        return Err(Error::InvalidParameter {
            what: "descriptor map: fewer eigenpairs than the map's size",
        });
    }
    // The smoothings' maps are independent: the first on this thread, the others beside it
    // (each search still splits its queries in two), then compared in order, so the same
    // map is kept with one thread or several.
    let scored = |k_smooth: usize| -> Result<(Vec<usize>, f64)> {
        let o = OrientationParams {
            k_smooth: k_smooth.min(ld),
            ..p.orientation
        };
        let t = candidate(a, b, fm, p, d, &o, reflect)?;
        let h = map_health(
            &a.data.vertices,
            &a.data.faces,
            &b.data.vertices,
            &b.data.faces,
            &t,
        )?;
        let score = if reflect {
            JUMPS_WEIGHT * h.jumps - h.mirrored
        } else {
            h.mirrored + JUMPS_WEIGHT * h.jumps
        };
        Ok((t, score))
    };
    let [s0, s1, s2] = p.smoothings;
    let (r0, (r1, r2)) = crate::par::join(
        2,
        || scored(s0),
        || crate::par::join(2, || scored(s1), || scored(s2)),
    );
    let mut best: Option<(Vec<usize>, f64)> = None;
    for r in [r0, r1, r2] {
        let (t, score) = r?;
        if best.as_ref().is_none_or(|b| score < b.1) {
            best = Some((t, score));
        }
    }
    best.ok_or(Error::InvalidParameter {
        what: "descriptor map: no smoothing to try",
    })
}

/// The orientation-preserving map `a → b` from descriptors alone (one target vertex per
/// source vertex; see the module docs), and its score `mirrored + 10·jumps` (smaller is
/// better).
///
/// Fails with [`Error::InvalidParameter`] when a spectrum is shorter than the map's size or
/// a shape's WKS or map data do not fit it.
pub fn descriptor_map(
    a: Described<'_>,
    b: Described<'_>,
    fm: &FmapParams,
    p: &SymmetryParams,
) -> Result<(Vec<usize>, f64)> {
    best_candidate(a, b, fm, p, false)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::descriptors::shape_wks;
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
            let f = shape_wks(&d).unwrap();
            (d, p, f)
        };
        let ((da, pa, fa), (db, pb, fb)) = (side(&a), side(&b));
        let described = |data, pair, wks| Described { data, pair, wks };
        let (t, score) = descriptor_map(
            described(&da, &pa, &fa),
            described(&db, &pb, &fb),
            &fm,
            &SymmetryParams::default(),
        )
        .unwrap();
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
