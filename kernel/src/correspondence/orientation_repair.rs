//! Repair of a map that is mirrored on part of the surface, with the target's symmetry.
//!
//! A vertex map `T₁₂` that sends a part of the source to the mirror side of the target
//! (a swapped pair of legs, a whole body turned left ↔ right) reverses the orientation of
//! that part's triangles (`health`). With the target's reflective symmetry `S₂`
//! ([`self_symmetry`](super::symmetry::self_symmetry)), the mirrored part is put back by
//! `T₁₂(x) ← S₂(T₁₂(x))`. Which part: every source vertex gets the area-weighted mean
//! orientation of its incident triangles' images, `o(x) ∈ [−1, 1]` (`+1` kept, `−1`
//! reversed, `0` collapsed); the nearest-neighbour noise of a good map reverses isolated
//! triangles, so `o` is smoothed by projecting it on the first `k_smooth` Laplacian
//! eigenfunctions, `õ = Φ Φᵀ M o`, and the vertices with `õ < 0` are the mirrored part.

use alloc::vec;
use alloc::vec::Vec;

use crate::correspondence::health::{image_orientation, vertex_normals};
use crate::error::{Error, Result};
use crate::mesh::tri_mesh_ops::{cross, dot, sub};

/// Per source vertex, the area-weighted mean orientation of its incident triangles'
/// images under `t12` (`+1` kept, `−1` reversed, `0` collapsed), the target's normals taken
/// from its windings as in `map_health`.
pub fn vertex_orientation(
    v1: &[[f64; 3]],
    f1: &[[usize; 3]],
    v2: &[[f64; 3]],
    f2: &[[usize; 3]],
    t12: &[usize],
) -> Result<Vec<f64>> {
    let (n1, n2) = (v1.len(), v2.len());
    if t12.len() != n1
        || t12.iter().any(|&j| j >= n2)
        || f1.iter().flatten().any(|&i| i >= n1)
        || f2.iter().flatten().any(|&i| i >= n2)
    {
        return Err(Error::InvalidParameter {
            what: "vertex orientation: a map or face index out of range",
        });
    }
    let normal = vertex_normals(v2, f2);
    let mut sum = vec![0.0f64; n1];
    let mut area = vec![0.0f64; n1];
    for f in f1 {
        let p = f.map(|i| v1[i]);
        let n = cross(sub(p[1], p[0]), sub(p[2], p[0]));
        let a = libm::sqrt(dot(n, n));
        let t = f.map(|i| t12[i]);
        let sign = image_orientation(t, t.map(|j| v2[j]), &normal);
        for &i in f {
            sum[i] += sign * a;
            area[i] += a;
        }
    }
    Ok(sum
        .iter()
        .zip(&area)
        .map(|(&s, &a)| if a > 0.0 { s / a } else { 0.0 })
        .collect())
}

/// `Φ[:, :k] Φ[:, :k]ᵀ M x`: the low-pass part of a function (`phi` is `n × ld`).
pub fn low_pass(phi: &[f64], ld: usize, mass: &[f64], x: &[f64], k: usize) -> Vec<f64> {
    let k = k.min(ld);
    let mut a = vec![0.0f64; k];
    for ((row, &m), &v) in phi.chunks_exact(ld).zip(mass).zip(x) {
        for (ai, &p) in a.iter_mut().zip(&row[..k]) {
            *ai += m * v * p;
        }
    }
    phi.chunks_exact(ld)
        .map(|row| row[..k].iter().zip(&a).map(|(p, c)| p * c).sum())
        .collect()
}

/// The mirrored part of `t12` put back with the target's symmetry `sym2`: returns the
/// repaired map and the number of source vertices changed. `o_smooth` is the smoothed
/// orientation `õ` (module docs).
pub fn repair_with_symmetry(
    t12: &[usize],
    o_smooth: &[f64],
    sym2: &[usize],
) -> Result<(Vec<usize>, usize)> {
    if o_smooth.len() != t12.len() || t12.iter().any(|&j| j >= sym2.len()) {
        return Err(Error::InvalidParameter {
            what: "orientation repair: map, orientation and symmetry disagree in size",
        });
    }
    let mut changed = 0;
    let t = t12
        .iter()
        .zip(o_smooth)
        .map(|(&j, &o)| {
            if o < 0.0 {
                changed += 1;
                sym2[j]
            } else {
                j
            }
        })
        .collect();
    Ok((t, changed))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::correspondence::map_health;
    use crate::mesh::normalize_unit_area;
    use crate::mesh::shapes::{mirror_vertices, symmetric_blob};
    use crate::precompute::precompute;

    fn parts(m: &crate::mesh::TriMesh) -> (Vec<[f64; 3]>, Vec<[usize; 3]>) {
        (
            m.vertices().to_vec(),
            m.faces().iter().map(|f| f.map(|i| i as usize)).collect(),
        )
    }

    #[test]
    fn identity_keeps_and_mirror_reverses_every_vertex() {
        let m = symmetric_blob(2);
        let (v, f) = parts(&m);
        let id: Vec<usize> = (0..v.len()).collect();
        let o = vertex_orientation(&v, &f, &v, &f, &id).unwrap();
        assert!(o.iter().all(|&x| x == 1.0));
        let mir = mirror_vertices(&m);
        let o = vertex_orientation(&v, &f, &v, &f, &mir).unwrap();
        assert!(o.iter().all(|&x| x == -1.0));
        assert!(vertex_orientation(&v, &f, &v, &f, &id[1..]).is_err());
    }

    #[test]
    fn a_half_mirrored_map_is_put_back() {
        let mut m = symmetric_blob(3);
        normalize_unit_area(&mut m).unwrap();
        let (v, f) = parts(&m);
        let mir = mirror_vertices(&m);
        // Identity on x ≥ 0.2 · max x, the mirror elsewhere: a map mirrored on most of
        // the left and a band of the right.
        let xmax = v.iter().map(|p| p[0]).fold(0.0, f64::max);
        let t: Vec<usize> = (0..v.len())
            .map(|i| if v[i][0] >= 0.2 * xmax { i } else { mir[i] })
            .collect();
        let before = map_health(&v, &f, &v, &f, &t).unwrap().mirrored;
        assert!(before > 0.4, "{before}");
        let data = precompute(&m, 40, 0).unwrap();
        let o = vertex_orientation(&v, &f, &v, &f, &t).unwrap();
        let smooth = low_pass(&data.evecs, 40, &data.mass, &o, 20);
        let (r, changed) = repair_with_symmetry(&t, &smooth, &mir).unwrap();
        assert!(changed > 0);
        let after = map_health(&v, &f, &v, &f, &r).unwrap().mirrored;
        assert!(after < 0.1 * before, "{before} → {after}");
        let right = r.iter().enumerate().filter(|&(i, &j)| i == j).count();
        assert!(
            right as f64 > 0.9 * v.len() as f64,
            "{right} of {}",
            v.len()
        );
    }

    #[test]
    fn low_pass_keeps_the_basis_and_removes_the_rest() {
        let m = symmetric_blob(2);
        let data = precompute(&m, 30, 0).unwrap();
        let n = m.n_vertices();
        let phi3: Vec<f64> = (0..n).map(|i| data.evecs[i * 30 + 3]).collect();
        let kept = low_pass(&data.evecs, 30, &data.mass, &phi3, 10);
        let removed = low_pass(&data.evecs, 30, &data.mass, &phi3, 3);
        for i in 0..n {
            assert!((kept[i] - phi3[i]).abs() < 1e-9);
            assert!(removed[i].abs() < 1e-9);
        }
    }
}
