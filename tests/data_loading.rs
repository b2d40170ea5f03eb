//! Every benchmark mesh in the data folder loads with the counts and topology that
//! `shared/data/SOURCES.md` states, and every file in `robustness/` either loads and gives
//! finite, symmetric operators or is rejected with a clear message.

mod common;

use common::*;
use duofm_kernel::geometry::ShapeOperators;
use duofm_kernel::mesh::{clean, topology};
use std::path::Path;

fn files(dir: &Path, ext: &str) -> Vec<std::path::PathBuf> {
    let mut v: Vec<_> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().and_then(|e| e.to_str()) == Some(ext))
        .collect();
    v.sort();
    v
}

#[test]
fn benchmark_sets_load_with_the_documented_counts() {
    let Some(data) = data_dir() else { return };
    // FAUST_r: 80 + 20 closed genus-0 meshes, 4996–5004 vertices, 9988–10004 triangles.
    let train = files(&data.join("FAUST_r/shapes_train"), "off");
    let test = files(&data.join("FAUST_r/shapes_test"), "off");
    assert_eq!((train.len(), test.len()), (80, 20));
    for p in train.iter().chain(&test) {
        let m = read(p).mesh;
        let t = topology(&m);
        assert!((4996..=5004).contains(&m.n_vertices()), "{}", p.display());
        assert!((9988..=10004).contains(&m.n_faces()), "{}", p.display());
        assert_eq!(
            (t.boundary_edges, t.nonmanifold_edges, t.components, t.euler),
            (0, 0, 1, 2),
            "{}",
            p.display()
        );
        let vts = std::fs::read_to_string(
            data.join("FAUST_r/corres")
                .join(p.file_stem().unwrap())
                .with_extension("vts"),
        )
        .unwrap();
        let idx: Vec<usize> = vts.split_whitespace().map(|s| s.parse().unwrap()).collect();
        assert_eq!(idx.len(), 5000);
        assert!(idx.iter().all(|&i| (1..=m.n_vertices()).contains(&i)));
    }
    // TOSCA_r: 76 meshes, 4344–5002 vertices, 8684–10000 triangles, closed genus 0 except
    // victoria10 (20 boundary edges, Euler −1).
    let tosca = files(&data.join("TOSCA_r/off"), "off");
    assert_eq!(tosca.len(), 76);
    for p in &tosca {
        let m = read(p).mesh;
        let t = topology(&m);
        assert!((4344..=5002).contains(&m.n_vertices()), "{}", p.display());
        assert!((8684..=10000).contains(&m.n_faces()), "{}", p.display());
        if p.file_stem().unwrap() == "victoria10" {
            assert_eq!((t.boundary_edges, t.euler), (20, -1));
        } else {
            assert_eq!(
                (t.boundary_edges, t.nonmanifold_edges, t.euler),
                (0, 0, 2),
                "{}",
                p.display()
            );
        }
    }
    // Identity-ground-truth pairs and the pyFM examples.
    let cases: &[(&str, usize, usize, usize, i64)] = &[
        ("TOSCA_hires_pair/cat0.off", 27894, 55712, 76, 0),
        ("TOSCA_hires_pair/cat6.off", 27894, 55712, 76, 0),
        ("SCAPE_orig_pair/mesh002.off", 12500, 24998, 0, 1),
        ("SCAPE_orig_pair/mesh055.off", 12500, 24998, 0, 1),
        ("pyFM_examples/cat-00.off", 7207, 0, 0, 2),
        ("pyFM_examples/lion-00.off", 5000, 0, 0, 2),
    ];
    for &(rel, nv, nf, boundary, euler) in cases {
        let m = read(&data.join(rel)).mesh;
        let t = topology(&m);
        assert_eq!(m.n_vertices(), nv, "{rel}");
        if nf > 0 {
            assert_eq!(m.n_faces(), nf, "{rel}");
        }
        assert_eq!((t.boundary_edges, t.euler), (boundary, euler), "{rel}");
    }
}

/// `(file, vertices, triangles after fan triangulation, boundary edges, non-manifold edges,
/// components)` as measured in `shared/data/SOURCES.md` (`None`: not stated there).
type Row = (
    &'static str,
    usize,
    Option<usize>,
    Option<usize>,
    Option<usize>,
    Option<usize>,
);
const ROBUSTNESS: &[Row] = &[
    (
        "common3d/beetle.obj",
        1148,
        Some(2053),
        Some(296),
        Some(47),
        Some(2),
    ),
    ("common3d/cow.obj", 2903, Some(5804), Some(0), None, None),
    (
        "common3d/homer.obj",
        6002,
        Some(12000),
        Some(0),
        Some(0),
        Some(1),
    ),
    (
        "common3d/rocker-arm.obj",
        10044,
        Some(20088),
        Some(0),
        Some(0),
        Some(1),
    ),
    (
        "common3d/spot.obj",
        2930,
        Some(5856),
        Some(0),
        Some(0),
        Some(1),
    ),
    (
        "common3d/stanford-bunny.obj",
        35947,
        Some(69451),
        Some(223),
        None,
        None,
    ),
    (
        "common3d/suzanne.obj",
        507,
        Some(968),
        Some(42),
        None,
        Some(3),
    ),
    (
        "common3d/teapot.obj",
        3644,
        Some(6320),
        Some(1036),
        None,
        Some(4),
    ),
    (
        "common3d/woody.obj",
        694,
        Some(1267),
        Some(119),
        None,
        Some(1),
    ),
    (
        "libigl_tutorial/2triangles.off",
        4,
        Some(2),
        None,
        None,
        None,
    ),
    (
        "libigl_tutorial/3holes.off",
        3596,
        Some(7200),
        Some(0),
        None,
        None,
    ),
    (
        "libigl_tutorial/armadillo.obj",
        43243,
        Some(86482),
        Some(0),
        Some(0),
        Some(1),
    ),
    (
        "libigl_tutorial/bunny.off",
        3485,
        Some(6966),
        Some(0),
        None,
        None,
    ),
    (
        "libigl_tutorial/camelhead.off",
        11381,
        Some(22704),
        Some(56),
        None,
        None,
    ),
    ("libigl_tutorial/cube.off", 8, Some(12), Some(0), None, None),
    (
        "libigl_tutorial/decimated-knight.off",
        502,
        Some(1000),
        Some(0),
        None,
        None,
    ),
    (
        "libigl_tutorial/fertility.off",
        4494,
        Some(9000),
        Some(0),
        None,
        None,
    ),
    (
        "libigl_tutorial/grid.off",
        145,
        Some(256),
        Some(32),
        None,
        None,
    ),
    (
        "libigl_tutorial/halftunnel.off",
        831,
        Some(1568),
        Some(96),
        None,
        None,
    ),
    (
        "libigl_tutorial/lion.off",
        8356,
        Some(16674),
        Some(36),
        None,
        None,
    ),
    (
        "libigl_tutorial/planexy.off",
        25,
        Some(32),
        Some(16),
        None,
        None,
    ),
    (
        "libigl_tests/TinyTorus.obj",
        24,
        Some(48),
        Some(0),
        None,
        None,
    ),
    (
        "libigl_tests/annulus.obj",
        4985,
        Some(9724),
        Some(246),
        None,
        None,
    ),
    (
        "libigl_tests/cube_with_fold.ply",
        26,
        Some(48),
        Some(0),
        Some(0),
        None,
    ),
    (
        "libigl_tests/degenerated.obj",
        7,
        Some(24),
        None,
        Some(6),
        None,
    ),
    (
        "libigl_tests/hemisphere.obj",
        145,
        Some(256),
        Some(32),
        None,
        None,
    ),
    (
        "libigl_tests/sliver_tet.ply",
        5009,
        Some(4),
        None,
        None,
        None,
    ),
    ("libigl_tests/tet.obj", 4, Some(4), None, None, None),
    (
        "libigl_tests/two-boxes-bad-self-union.ply",
        486,
        Some(708),
        Some(240),
        None,
        Some(12),
    ),
];

#[test]
fn robustness_meshes_load_and_give_finite_symmetric_operators() {
    let Some(data) = data_dir() else { return };
    let root = data.join("robustness");
    let mut seen = 0;
    for sub in ["common3d", "libigl_tutorial", "libigl_tests"] {
        for entry in std::fs::read_dir(root.join(sub)).unwrap() {
            let p = entry.unwrap().path();
            let ext = p.extension().and_then(|e| e.to_str()).unwrap_or("");
            if !["obj", "off", "ply", "stl"].contains(&ext) {
                continue;
            }
            seen += 1;
            let rel = format!("{sub}/{}", p.file_name().unwrap().to_str().unwrap());
            let row = ROBUSTNESS.iter().find(|r| r.0 == rel);
            let read = read(&p);
            let t = topology(&read.mesh);
            if let Some(&(_, nv, nf, b, nm, c)) = row {
                assert_eq!(read.mesh.n_vertices(), nv, "{rel}: vertices");
                if let Some(nf) = nf {
                    assert_eq!(read.mesh.n_faces(), nf, "{rel}: triangles");
                }
                if let Some(b) = b {
                    assert_eq!(t.boundary_edges, b, "{rel}: boundary edges");
                }
                if let Some(nm) = nm {
                    assert_eq!(t.nonmanifold_edges, nm, "{rel}: non-manifold edges");
                }
                if let Some(c) = c {
                    assert_eq!(t.components, c, "{rel}: components");
                }
            }
            let (mesh, _) = clean(&read.mesh).unwrap_or_else(|e| panic!("{rel}: {e}"));
            let ops = ShapeOperators::compute(&mesh).unwrap_or_else(|e| panic!("{rel}: {e}"));
            assert_eq!(ops.laplacian.hermitian_defect(), 0.0, "{rel}");
            let scale = ops
                .connection_laplacian
                .data()
                .iter()
                .fold(0.0f64, |m, z| m.max(z.norm()));
            assert!(
                ops.connection_laplacian.hermitian_defect() <= 1e-14 * scale,
                "{rel}"
            );
            assert!(
                ops.mass.iter().all(|&m| m > 0.0),
                "{rel}: mass must be positive"
            );
            println!("{rel}: ok ({} vertices after clean-up)", mesh.n_vertices());
        }
    }
    assert_eq!(
        seen,
        ROBUSTNESS.len(),
        "every robustness mesh is listed in the table"
    );
}
