//! Orientation descriptors: scalar functions that change sign under a reflection.
//!
//! For two functions `f`, `h` on a surface with unit normal `n`, the scalar field
//! ```text
//! w(f, h) = ⟨n × ∇f, ∇h⟩ = ∂ₓf ∂ᵧh − ∂ᵧf ∂ₓh      (in any right-handed tangent frame)
//! ```
//! is the operator of Ren, Poulenard, Wonka & Ovsjanikov 2018 ("Continuous and
//! orientation-preserving correspondences via functional maps", BCICP), `g ↦ ⟨n × ∇f, ∇g⟩`,
//! applied to `h`. It is intrinsic and transforms as `w(f∘T, h∘T) = ± w(f, h)∘T` under an
//! isometry `T`, with `+` when `T` keeps the orientation and `−` when it reverses it. On a
//! bilaterally symmetric shape whose descriptors `f`, `h` are symmetric, `f` and `h` cannot
//! tell left from right but `w(f, h)` can: its sign differs between the two sides. Appended
//! to the descriptors of a functional-map solve, these fields make the mirrored map cost
//! what the descriptors of the correct one save.
//!
//! Here `f` and `h` are channels of the network's features, first smoothed by projecting
//! them on the first `k` Laplacian eigenfunctions (`f̃ = Φ Φᵀ M f`) so that their gradients
//! (DiffusionNet's per-vertex tangent gradients `G_x`, `G_y`, in the frame `(x, n × x)`) are
//! not dominated by noise. The channel pairs are `(i, i + s mod d)` for a fixed shift `s`,
//! the same on both shapes. The fields are scaled so that their mass-weighted root mean
//! square equals that of the features times `weight`: both are isometry invariant, so the
//! two shapes of a pair are scaled alike.

use alloc::vec;
use alloc::vec::Vec;

use crate::error::{Error, Result};
use crate::io::shape_npz::ShapeData;

/// Settings of [`orientation_descriptors`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrientationParams {
    /// Number of eigenfunctions the features are smoothed on.
    pub k_smooth: usize,
    /// Shift `s` of the channel pairs `(i, i + s mod d)`.
    pub shift: usize,
    /// Root mean square of the fields relative to the features'.
    pub weight: f64,
}

impl Default for OrientationParams {
    fn default() -> Self {
        OrientationParams {
            k_smooth: 30,
            shift: 1,
            weight: 1.0,
        }
    }
}

/// Mass-weighted root mean square of an `n × d` row-major block.
fn rms(x: &[f64], d: usize, mass: &[f64]) -> f64 {
    let area: f64 = mass.iter().sum();
    let s: f64 = x
        .chunks_exact(d)
        .zip(mass)
        .map(|(row, &m)| m * row.iter().map(|v| v * v).sum::<f64>())
        .sum();
    libm::sqrt(s / (area * d as f64).max(f64::MIN_POSITIVE))
}

/// The `d` orientation fields `w(f̃ᵢ, f̃ⱼ)`, `j = i + s mod d`, of the features `f`
/// (`n × d` row-major) on the precomputed shape `s` (its eigenvectors, at least
/// `p.k_smooth`, lumped mass and tangent gradients), as an `n × d` row-major block.
pub fn orientation_descriptors(
    s: &ShapeData,
    f: &[f64],
    d: usize,
    p: &OrientationParams,
) -> Result<Vec<f64>> {
    let (evecs, k_all, mass) = (&s.evecs, s.evals.len(), &s.mass);
    let (grad_x, grad_y) = (&s.grad_x, &s.grad_y);
    let n = mass.len();
    let k = p.k_smooth;
    if d == 0 || k == 0 || k > k_all || evecs.len() != n * k_all || f.len() != n * d {
        return Err(Error::InvalidParameter {
            what: "orientation descriptors: inconsistent sizes",
        });
    }
    if grad_x.nrows() != n || grad_x.ncols() != n || grad_y.nrows() != n || grad_y.ncols() != n {
        return Err(Error::InvalidParameter {
            what: "orientation descriptors: gradient operators of another size",
        });
    }
    // a = Φᵀ M f (k × d), then f̃ = Φ a (n × d).
    let mut a = vec![0.0f64; k * d];
    for ((phi, fr), &m) in evecs.chunks_exact(k_all).zip(f.chunks_exact(d)).zip(mass) {
        for (ar, &ph) in a.chunks_exact_mut(d).zip(&phi[..k]) {
            let w = m * ph;
            for (x, &y) in ar.iter_mut().zip(fr) {
                *x += w * y;
            }
        }
    }
    let mut smooth = vec![0.0f64; n * d];
    for (sr, phi) in smooth.chunks_exact_mut(d).zip(evecs.chunks_exact(k_all)) {
        for (ar, &ph) in a.chunks_exact(d).zip(&phi[..k]) {
            for (x, &y) in sr.iter_mut().zip(ar) {
                *x += ph * y;
            }
        }
    }
    let mut gx = vec![0.0f64; n * d];
    let mut gy = vec![0.0f64; n * d];
    grad_x.mul_dense(&smooth, d, &mut gx)?;
    grad_y.mul_dense(&smooth, d, &mut gy)?;
    let sh = p.shift % d;
    let mut w = smooth; // reuse the buffer
    for ((wr, xr), yr) in w
        .chunks_exact_mut(d)
        .zip(gx.chunks_exact(d))
        .zip(gy.chunks_exact(d))
    {
        for (i, wi) in wr.iter_mut().enumerate() {
            let j = (i + sh) % d;
            *wi = xr[i] * yr[j] - yr[i] * xr[j];
        }
    }
    let (rf, rw) = (rms(f, d, mass), rms(&w, d, mass));
    if rw > 0.0 {
        let scale = p.weight * rf / rw;
        w.iter_mut().for_each(|v| *v *= scale);
    }
    Ok(w)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::descriptors::{wks, WksParams};
    use crate::mesh::shapes::demo_blob;
    use crate::mesh::TriMesh;
    use crate::precompute::precompute;

    /// The mirror image `x → −x` with the windings reversed: the same surface, intrinsically,
    /// with the opposite orientation, vertex for vertex.
    fn mirrored(m: &TriMesh) -> TriMesh {
        let v = m.vertices().iter().map(|p| [-p[0], p[1], p[2]]).collect();
        let f = m.faces().iter().map(|f| [f[0], f[2], f[1]]).collect();
        TriMesh::new(v, f).unwrap()
    }

    #[test]
    fn fields_change_sign_with_the_orientation() {
        let m = demo_blob(2);
        let r = mirrored(&m);
        let p = OrientationParams::default();
        let mut fields = Vec::new();
        for mesh in [&m, &r] {
            let d = precompute(mesh, 40, 0).unwrap();
            let n = mesh.n_vertices();
            // WKS is intrinsic: the same on both, up to the eigensolver's rounding.
            let f = wks(&d.evals, &d.evecs, n, &WksParams::default()).unwrap();
            let w = orientation_descriptors(&d, &f, 128, &p).unwrap();
            fields.push(w);
        }
        let scale = fields[0].iter().map(|x| x * x).sum::<f64>().sqrt();
        let sum = fields[0]
            .iter()
            .zip(&fields[1])
            .map(|(a, b)| (a + b) * (a + b))
            .sum::<f64>()
            .sqrt();
        assert!(scale > 0.0);
        assert!(sum < 1e-6 * scale, "{sum} vs {scale}");
    }

    #[test]
    fn bad_sizes_are_errors() {
        let m = demo_blob(1);
        let d = precompute(&m, 20, 0).unwrap();
        let n = m.n_vertices();
        let f = vec![1.0; n * 3];
        let p = OrientationParams::default(); // k_smooth 30 > 20 eigenpairs
        assert!(orientation_descriptors(&d, &f, 3, &p).is_err());
    }
}
