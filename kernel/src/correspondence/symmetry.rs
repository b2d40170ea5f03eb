//! A shape's intrinsic reflective self-symmetry, without landmarks or training.
//!
//! A reflective intrinsic symmetry `S` (left ↔ right of a person or an animal) is an
//! isometry that reverses the orientation. Any intrinsic descriptor — the WKS channels `fᵢ`
//! (`descriptors::wks`) — is invariant, `fᵢ ∘ S = fᵢ`, and every orientation field
//! `wᵢ = ⟨n × ∇f̃ᵢ, ∇f̃ⱼ⟩` of two of them (`descriptors::orientation`) changes sign,
//! `wᵢ ∘ S = −wᵢ`. So `S`'s functional map `D` solves the same regularised problem as a
//! pair's map (`fmap::pair_loss`, DUO-FM's eq. 1 with the resolvent mask, on the shape and
//! itself), with descriptors `[f, w]` on one side and `[f, −w]` on the other: the identity
//! fits the first half exactly and the second not at all, the symmetry fits both. The
//! vertex map comes from `D` by nearest neighbours (`map_from_fmap`) and is then refined
//! by ZoomOut on the shape and itself (Melzi et al. 2019). This is the classical idea of
//! Ovsjanikov, Sun & Guibas 2008 (symmetries act on the Laplacian eigenfunctions as signs)
//! with the sign pattern found by a least-squares solve instead of a search.
//!
//! The solve's outcome depends on how much the WKS channels are smoothed before their
//! gradients are taken (on a posed shape, the symmetry is only approximately an isometry and
//! one smoothing may land on a partly wrong map where another does not), so the map is
//! computed for several smoothings and the one that best looks like a reflection is kept:
//! the largest `mirrored − 10·jumps` of its own health report (`correspondence::health`; a
//! reflection reverses every triangle and tears nothing).
//!
//! A shape without such a symmetry still gets a map: the caller decides whether to trust
//! it (the orientation repair keeps a repaired map only when it is better).

use alloc::vec::Vec;

use crate::correspondence::descriptor_map::{best_candidate, Described};
use crate::descriptors::OrientationParams;
#[cfg(doc)]
use crate::error::Error;
use crate::error::Result;
use crate::fmap::FmapParams;

/// Weight of the torn edges against the reversed triangles when the candidates are compared.
pub const JUMPS_WEIGHT: f64 = 10.0;

/// Settings of [`self_symmetry`] (and of `correspondence::descriptor_map`, which shares
/// its solve).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SymmetryParams {
    /// The orientation fields (pairs of WKS channels and their weight; `k_smooth` is
    /// overridden by each of `smoothings`).
    pub orientation: OrientationParams,
    /// The smoothings tried (eigenfunctions the WKS channels are projected on).
    pub smoothings: [usize; 3],
    /// ZoomOut's final size (from the solve's `k`); at most the spectrum's.
    pub k_zoomout: usize,
    /// ZoomOut's step.
    pub zoomout_step: usize,
}

impl Default for SymmetryParams {
    fn default() -> Self {
        SymmetryParams {
            orientation: OrientationParams {
                k_smooth: 30,
                shift: 16,
                weight: 1.0,
            },
            smoothings: [20, 30, 50],
            k_zoomout: 100,
            zoomout_step: 10,
        }
    }
}

/// The vertex map of a shape's intrinsic reflective symmetry (`S(v)` for every vertex `v`;
/// see the module docs), from its precomputation, map-layer data for `fm` and WKS.
///
/// Fails with [`Error::InvalidParameter`] when the spectrum is shorter than the map's size or
/// the WKS or map data are another shape's.
pub fn self_symmetry(
    shape: Described<'_>,
    fm: &FmapParams,
    p: &SymmetryParams,
) -> Result<Vec<usize>> {
    best_candidate(shape, shape, fm, p, true).map(|(s, _)| s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::descriptors::shape_wks;
    use crate::fmap::PairShape;
    use crate::mesh::normalize_unit_area;
    use crate::mesh::shapes::{mirror_vertices, symmetric_blob};
    use crate::precompute::precompute;

    #[test]
    fn finds_the_reflection_of_a_symmetric_blob() {
        let mut m = symmetric_blob(3);
        normalize_unit_area(&mut m).unwrap();
        let mirror = mirror_vertices(&m);
        let data = precompute(&m, 128, 0).unwrap();
        let fm = crate::matching::match_params();
        let pair =
            PairShape::new(&data.evecs, &data.evals, &data.mass, Vec::new(), &[], &fm).unwrap();
        let f = shape_wks(&data).unwrap();
        let shape = Described {
            data: &data,
            pair: &pair,
            wks: &f,
        };
        let s = self_symmetry(shape, &fm, &SymmetryParams::default()).unwrap();
        // Within two edge lengths of the true mirror vertex, nearly everywhere; the identity
        // (what descriptors alone would give) is far from it off the plane x = 0.
        let v = m.vertices();
        let dist = |a: usize, b: usize| {
            let (p, q) = (v[a], v[b]);
            libm::sqrt((0..3).map(|c| (p[c] - q[c]) * (p[c] - q[c])).sum::<f64>())
        };
        let edge = {
            let f = m.faces()[0];
            dist(f[0] as usize, f[1] as usize)
        };
        let close = (0..v.len())
            .filter(|&i| dist(s[i], mirror[i]) < 2.0 * edge)
            .count();
        assert!(
            close as f64 > 0.9 * v.len() as f64,
            "{close} of {}",
            v.len()
        );
        let off_plane = (0..v.len()).filter(|&i| dist(i, mirror[i]) > 4.0 * edge);
        let fixed = off_plane.filter(|&i| dist(s[i], i) < 2.0 * edge).count();
        assert!(fixed < v.len() / 50, "{fixed} vertices map to themselves");
    }
}
