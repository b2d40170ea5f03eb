//! Procedurally generated meshes: freely redistributable test and demo shapes.
//!
//! - [`icosphere`]: the unit sphere from a subdivided icosahedron
//!   (`10·4^k + 2` vertices, `20·4^k` faces, counter-clockwise seen from outside);
//! - [`demo_blob`]: an icosphere squashed to an ellipsoid (axes 1, 0.6, 0.4) and bent by
//!   smooth bumps placed so that the shape has no mirror symmetry, the project's bundled
//!   default mesh;
//! - [`demo_figure`]: an icosphere grown into an ellipsoidal body with five limbs of
//!   different lengths, placed so that the figure has no mirror symmetry;
//! - [`demo_pair`]: the figure and the same figure in another pose ([`demo_pose`]: each
//!   limb turned about a hinge at its base, as a joint bends), with the same connectivity:
//!   the bundled default pair, whose ground-truth map is the identity. Away from the
//!   joints the pose is a rigid motion of each limb, so the pair is nearly isometric, the
//!   deformation the method is built for;
//! - [`grid`]: a flat `nx × ny` grid of the unit square, split into triangles.

use super::TriMesh;
use alloc::vec::Vec;

/// The unit icosphere subdivided `level` times.
pub fn icosphere(level: u32) -> TriMesh {
    let t = (1.0 + libm::sqrt(5.0)) / 2.0;
    let mut v: Vec<[f64; 3]> = alloc::vec![
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ];
    let mut f: Vec<[u32; 3]> = alloc::vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..level {
        let mut mid: alloc::collections::BTreeMap<(u32, u32), u32> = Default::default();
        let mut nf = Vec::with_capacity(f.len() * 4);
        let mut midpoint = |a: u32, b: u32, v: &mut Vec<[f64; 3]>| {
            let key = (a.min(b), a.max(b));
            *mid.entry(key).or_insert_with(|| {
                let (p, q) = (v[a as usize], v[b as usize]);
                v.push([
                    (p[0] + q[0]) / 2.0,
                    (p[1] + q[1]) / 2.0,
                    (p[2] + q[2]) / 2.0,
                ]);
                (v.len() - 1) as u32
            })
        };
        for &[a, b, c] in &f {
            let ab = midpoint(a, b, &mut v);
            let bc = midpoint(b, c, &mut v);
            let ca = midpoint(c, a, &mut v);
            nf.extend_from_slice(&[[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        f = nf;
    }
    for p in &mut v {
        let l = libm::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
        *p = p.map(|x| x / l);
    }
    TriMesh::new(v, f).expect("icosphere is valid by construction")
}

/// A Gaussian bump on the unit sphere: centre direction, width, height (radial).
type Bump = ([f64; 3], f64, f64);

/// The icosphere at `level` with radial Gaussian `bumps`, scaled to semi-axes
/// `(1, 0.6, 0.4)`.
fn bumpy_ellipsoid(level: u32, bumps: &[Bump]) -> TriMesh {
    let (mut v, f) = icosphere(level).into_parts();
    for p in &mut v {
        let mut r = 1.0;
        for (c, width, height) in bumps {
            let n = libm::sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
            let d = [p[0] - c[0] / n, p[1] - c[1] / n, p[2] - c[2] / n];
            let d2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            r += height * libm::exp(-d2 / (width * width));
        }
        *p = [p[0] * r, 0.6 * p[1] * r, 0.4 * p[2] * r];
    }
    TriMesh::new(v, f).expect("bumpy ellipsoid is valid by construction")
}

/// The bundled default shape: an asymmetric bumpy ellipsoid (see the module docs).
pub fn demo_blob(level: u32) -> TriMesh {
    bumpy_ellipsoid(
        level,
        &[
            ([0.8, 0.5, 0.33], 0.35, 0.25),
            ([-0.6, -0.3, 0.75], 0.30, 0.18),
            ([0.1, -0.9, -0.4], 0.25, 0.22),
            ([-0.7, 0.7, -0.1], 0.40, -0.12),
        ],
    )
}

/// A bumpy ellipsoid whose only symmetry is the reflection `x → −x`: the icosphere (whose
/// vertex set that reflection maps to itself) scaled to semi-axes `(1, 0.6, 0.4)`, with two
/// mirrored bumps and one on the plane `x = 0`. For tests of orientation-aware code: it
/// has a left and a right that only the orientation tells apart.
pub fn symmetric_blob(level: u32) -> TriMesh {
    bumpy_ellipsoid(
        level,
        &[
            ([0.6, 0.5, 0.4], 0.35, 0.3),
            ([-0.6, 0.5, 0.4], 0.35, 0.3),
            ([0.0, -0.8, 0.5], 0.3, 0.25),
        ],
    )
}

/// For each vertex of a mesh symmetric under `x → −x` (as [`symmetric_blob`]), the vertex at
/// its mirror position (the nearest one; `O(n²)`, for tests).
pub fn mirror_vertices(mesh: &TriMesh) -> Vec<usize> {
    let v = mesh.vertices();
    v.iter()
        .map(|p| {
            let m = [-p[0], p[1], p[2]];
            let d = |q: &[f64; 3]| (0..3).map(|c| (q[c] - m[c]) * (q[c] - m[c])).sum::<f64>();
            (0..v.len())
                .min_by(|&i, &j| d(&v[i]).total_cmp(&d(&v[j])))
                .unwrap_or(0)
        })
        .collect()
}

/// A limb of [`demo_figure`]: a radial Gaussian spike of the unit sphere.
struct Limb {
    /// Direction of the limb on the unit sphere (normalised when used).
    dir: [f64; 3],
    /// Height of the spike (radial, in sphere radii).
    length: f64,
    /// Width of the spike (Euclidean distance on the unit sphere).
    width: f64,
    /// Hinge axis of [`demo_pose`] (its component along `dir` is removed when used).
    hinge: [f64; 3],
    /// Angle [`demo_pose`] turns the limb by, radians.
    angle: f64,
}

/// The five limbs of the default figure.
const LIMBS: [Limb; 5] = [
    Limb {
        dir: [1.0, 0.1, 0.2],
        length: 1.4,
        width: 0.33,
        hinge: [0.0, 0.0, 1.0],
        angle: 1.08,
    },
    Limb {
        dir: [-0.9, 0.2, -0.3],
        length: 1.1,
        width: 0.33,
        hinge: [0.0, 1.0, 0.0],
        angle: -0.84,
    },
    Limb {
        dir: [0.2, -1.0, 0.1],
        length: 0.9,
        width: 0.3,
        hinge: [1.0, 0.0, 0.0],
        angle: 0.96,
    },
    Limb {
        dir: [-0.2, 0.9, 0.5],
        length: 0.7,
        width: 0.3,
        hinge: [1.0, 0.0, 0.0],
        angle: -0.72,
    },
    Limb {
        dir: [0.3, 0.2, -1.0],
        length: 0.5,
        width: 0.3,
        hinge: [0.0, 1.0, 0.0],
        angle: 0.6,
    },
];

/// Semi-axes the default figure's body (and limbs) are scaled by.
const FIGURE_AXES: [f64; 3] = [1.0, 0.8, 0.65];
/// A limb's hinge sits on its axis at this multiple of the (scaled) unit sphere.
const HINGE_RADIUS: f64 = 1.15;
/// Length along the limb over which [`demo_pose`] blends from no turn to the full turn.
const JOINT_LENGTH: f64 = 0.6;
/// A point belongs to a limb when its sphere direction is within this many limb widths.
const LIMB_REACH: f64 = 2.2;

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn unit(a: [f64; 3]) -> [f64; 3] {
    let l = libm::sqrt(dot(a, a));
    a.map(|x| x / l)
}

fn dist2(a: [f64; 3], b: [f64; 3]) -> f64 {
    (0..3).map(|c| (a[c] - b[c]) * (a[c] - b[c])).sum()
}

/// The bundled default pair's first shape: the icosphere at `level` with each direction
/// `s` pushed out to radius `1 + Σ length·exp(−|s − dir|² / width²)` over the five limbs,
/// then scaled to the body's semi-axes `(1, 0.8, 0.65)`.
pub fn demo_figure(level: u32) -> TriMesh {
    let (mut v, f) = icosphere(level).into_parts();
    for p in &mut v {
        let r = 1.0
            + LIMBS
                .iter()
                .map(|l| l.length * libm::exp(-dist2(*p, unit(l.dir)) / (l.width * l.width)))
                .sum::<f64>();
        *p = [0, 1, 2].map(|c| p[c] * r * FIGURE_AXES[c]);
    }
    TriMesh::new(v, f).expect("the figure is valid by construction")
}

/// The pose change that makes the default pair's second shape from a point `p` of
/// [`demo_figure`] (libm throughout, so the bits are the same natively and in WebAssembly).
/// The point's sphere direction `s = unit(p / axes)` picks the limb it belongs to (the
/// nearest, within 2.2 widths; body points do not move). With `h` the limb's hinge point
/// (its direction scaled to the axes, at 1.15) and `u` the distance of `p` past the hinge
/// along the limb, `p` turns about the hinge axis through `h` by `angle · smoothstep(u / 0.6)`:
/// rigidly beyond the joint, blended across it.
pub fn demo_pose(p: [f64; 3]) -> [f64; 3] {
    let s = unit([0, 1, 2].map(|c| p[c] / FIGURE_AXES[c]));
    let Some(limb) = LIMBS
        .iter()
        .filter(|l| dist2(s, unit(l.dir)) < (LIMB_REACH * l.width) * (LIMB_REACH * l.width))
        .min_by(|a, b| dist2(s, unit(a.dir)).total_cmp(&dist2(s, unit(b.dir))))
    else {
        return p;
    };
    let c = unit(limb.dir);
    let scaled = [0, 1, 2].map(|k| c[k] * FIGURE_AXES[k]);
    let hinge = scaled.map(|x| x * HINGE_RADIUS);
    let along = unit(scaled);
    let q = [0, 1, 2].map(|k| p[k] - hinge[k]);
    let t = (dot(q, along) / JOINT_LENGTH).clamp(0.0, 1.0);
    let angle = limb.angle * t * t * (3.0 - 2.0 * t);
    let h = dot(limb.hinge, c);
    let a = unit([0, 1, 2].map(|k| limb.hinge[k] - h * c[k]));
    // Rodrigues: q cos θ + (a × q) sin θ + a (a·q)(1 − cos θ).
    let (sn, cs) = (libm::sin(angle), libm::cos(angle));
    let axq = [
        a[1] * q[2] - a[2] * q[1],
        a[2] * q[0] - a[0] * q[2],
        a[0] * q[1] - a[1] * q[0],
    ];
    let aq = dot(a, q);
    [0, 1, 2].map(|k| hinge[k] + q[k] * cs + axq[k] * sn + a[k] * aq * (1.0 - cs))
}

/// The bundled default pair: [`demo_figure`] and its [`demo_pose`]. Both share
/// connectivity and vertex order, so the ground-truth map is the identity.
pub fn demo_pair(level: u32) -> (TriMesh, TriMesh) {
    let a = demo_figure(level);
    let v: Vec<[f64; 3]> = a.vertices().iter().map(|&p| demo_pose(p)).collect();
    let b = TriMesh::new(v, a.faces().to_vec()).expect("same faces, finite vertices");
    (a, b)
}

/// A flat triangulated grid of `[0,1]²` with `nx × ny` cells (`(nx+1)(ny+1)` vertices),
/// each cell split along alternating diagonals.
pub fn grid(nx: usize, ny: usize) -> TriMesh {
    let mut v = Vec::with_capacity((nx + 1) * (ny + 1));
    for j in 0..=ny {
        for i in 0..=nx {
            v.push([i as f64 / nx as f64, j as f64 / ny as f64, 0.0]);
        }
    }
    let id = |i: usize, j: usize| (j * (nx + 1) + i) as u32;
    let mut f = Vec::with_capacity(2 * nx * ny);
    for j in 0..ny {
        for i in 0..nx {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            if (i + j) % 2 == 0 {
                f.push([a, b, c]);
                f.push([a, c, d]);
            } else {
                f.push([a, b, d]);
                f.push([b, c, d]);
            }
        }
    }
    TriMesh::new(v, f).expect("grid is valid by construction")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn edge_ratios(a: &TriMesh, b: &TriMesh) -> Vec<f64> {
        let len = |m: &TriMesh, i: u32, j: u32| {
            libm::sqrt(dist2(m.vertices()[i as usize], m.vertices()[j as usize]))
        };
        a.faces()
            .iter()
            .flat_map(|f| (0..3).map(move |e| (f[e], f[(e + 1) % 3])))
            .map(|(i, j)| len(b, i, j) / len(a, i, j))
            .collect()
    }

    #[test]
    fn the_default_pair_is_a_nearly_isometric_pose_change() {
        let (a, b) = demo_pair(4);
        assert_eq!(a.faces(), b.faces());
        assert_eq!(a.n_vertices(), 2562);
        let r = edge_ratios(&a, &b);
        let kept = r.iter().filter(|&&q| (0.9..1.1).contains(&q)).count();
        let rigid = r.iter().filter(|&&q| (q - 1.0).abs() < 1e-9).count();
        // Only the joints stretch: most edges keep their length, the body and the limbs'
        // far ends exactly.
        assert!(kept as f64 > 0.9 * r.len() as f64, "{kept} of {}", r.len());
        assert!(
            rigid as f64 > 0.6 * r.len() as f64,
            "{rigid} of {}",
            r.len()
        );
        // Yet the pose really changes: limb tips move by a good part of the figure's size.
        let moved = a
            .vertices()
            .iter()
            .zip(b.vertices())
            .map(|(p, q)| libm::sqrt(dist2(*p, *q)))
            .fold(0.0, f64::max);
        assert!(moved > 1.0, "largest displacement {moved}");
    }

    #[test]
    fn the_default_figure_has_no_mirror_symmetry() {
        // For every plane through the centroid along a coordinate axis and the limbs'
        // directions, the mirrored figure lies far from the figure.
        let m = demo_figure(3);
        let v = m.vertices();
        let n = v.len() as f64;
        let c = [0, 1, 2].map(|k| v.iter().map(|p| p[k]).sum::<f64>() / n);
        let mut normals: Vec<[f64; 3]> =
            alloc::vec![[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        normals.extend(LIMBS.iter().map(|l| unit(l.dir)));
        for nrm in normals {
            let gap = v
                .iter()
                .map(|p| {
                    let d = dot([0, 1, 2].map(|k| p[k] - c[k]), nrm);
                    let q = [0, 1, 2].map(|k| p[k] - 2.0 * d * nrm[k]);
                    v.iter().map(|r| dist2(q, *r)).fold(f64::INFINITY, f64::min)
                })
                .fold(0.0, f64::max);
            assert!(
                libm::sqrt(gap) > 0.3,
                "nearly symmetric about {nrm:?}: {gap}"
            );
        }
    }
}
