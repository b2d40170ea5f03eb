//! Procedurally generated meshes: freely redistributable test and demo shapes.
//!
//! - [`icosphere`]: the unit sphere from a subdivided icosahedron
//!   (`10·4^k + 2` vertices, `20·4^k` faces, counter-clockwise seen from outside);
//! - [`demo_blob`]: an icosphere squashed to an ellipsoid (axes 1, 0.6, 0.4) and bent by
//!   smooth bumps placed so that the shape has no mirror symmetry, the project's bundled
//!   default mesh;
//! - [`demo_pair`]: the blob and a bent, twisted copy (same connectivity): the bundled
//!   default pair, whose ground-truth map is the identity;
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

/// Curvature of the default pair's bend (1 / radius, in the blob's units; long axis ≈ ±1.3).
pub const DEMO_BEND: f64 = 0.6;
/// Twist of the default pair about its long axis, radians per unit length.
pub const DEMO_TWIST: f64 = 0.5;

/// The smooth non-rigid deformation that makes the second shape of the default pair:
/// a twist about the `x` axis, then a bend of the `x` axis into an arc in the `x`–`y`
/// plane (libm throughout, so the bits are the same natively and in WebAssembly).
pub fn demo_deform(p: [f64; 3]) -> [f64; 3] {
    let [x, y, z] = p;
    let (s, c) = (libm::sin(DEMO_TWIST * x), libm::cos(DEMO_TWIST * x));
    let (y, z) = (c * y - s * z, s * y + c * z);
    let r = 1.0 / DEMO_BEND;
    let (s, c) = (libm::sin(DEMO_BEND * x), libm::cos(DEMO_BEND * x));
    [(r - y) * s, r - (r - y) * c, z]
}

/// The bundled default pair: the demo blob and its [`demo_deform`]ation. Both share
/// connectivity and vertex order, so the ground-truth map is the identity.
pub fn demo_pair(level: u32) -> (TriMesh, TriMesh) {
    let a = demo_blob(level);
    let v: Vec<[f64; 3]> = a.vertices().iter().map(|&p| demo_deform(p)).collect();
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
