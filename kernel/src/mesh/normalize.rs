//! Normalisation used by the method: centre at the area-weighted centroid, scale to unit
//! total area.
//!
//! With face areas `A_f` and face barycentres `b_f`, the centroid is
//! `c = Σ_f A_f b_f / Σ_f A_f` and every vertex becomes `(x − c) / sqrt(Σ_f A_f)`, so the
//! total area is 1 afterwards. (The DUO-FM data is shipped already centred and at unit
//! area, where this changes coordinates only at rounding level plus the small shift between
//! the vertex mean and the area centroid.)

use super::TriMesh;
use crate::error::{Error, Result};

/// The transform applied by [`normalize_unit_area`]: `x ↦ (x − centroid) · scale`.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Normalization {
    /// Area-weighted centroid of the input.
    pub centroid: [f64; 3],
    /// Scale factor `1 / sqrt(area)`.
    pub scale: f64,
}

/// Centres `mesh` at its area-weighted centroid and scales it to total area 1.
///
/// Fails with [`Error::Degenerate`] when the total area is zero or not finite.
pub fn normalize_unit_area(mesh: &mut TriMesh) -> Result<Normalization> {
    let mut c = [0.0f64; 3];
    let mut area = 0.0;
    for f in 0..mesh.n_faces() {
        let a = mesh.face_area(f);
        let p = mesh.face_points(f);
        for k in 0..3 {
            c[k] += a * (p[0][k] + p[1][k] + p[2][k]) / 3.0;
        }
        area += a;
    }
    if !(area > 0.0 && area.is_finite()) {
        return Err(Error::Degenerate {
            what: "normalisation (total area is zero or not finite)",
            index: 0,
        });
    }
    let centroid = c.map(|x| x / area);
    let scale = 1.0 / libm::sqrt(area);
    if !(centroid.iter().all(|x| x.is_finite()) && scale.is_finite()) {
        return Err(Error::NonFiniteResult {
            what: "normalisation transform",
        });
    }
    for p in mesh.vertices_mut() {
        for k in 0..3 {
            p[k] = (p[k] - centroid[k]) * scale;
        }
    }
    Ok(Normalization { centroid, scale })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_area_and_centred() {
        let v = alloc::vec![
            [1.0, 1.0, 1.0],
            [5.0, 1.0, 1.0],
            [1.0, 4.0, 1.0],
            [1.0, 1.0, 7.0]
        ];
        let f = alloc::vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]];
        let mut m = TriMesh::new(v, f).unwrap();
        normalize_unit_area(&mut m).unwrap();
        assert!((m.area() - 1.0).abs() < 1e-14);
        let mut c = [0.0; 3];
        for fi in 0..m.n_faces() {
            let a = m.face_area(fi);
            let p = m.face_points(fi);
            for k in 0..3 {
                c[k] += a * (p[0][k] + p[1][k] + p[2][k]) / 3.0;
            }
        }
        assert!(c.iter().all(|x| x.abs() < 1e-14));
    }
}
