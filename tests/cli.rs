//! The `duofm` command line: `info`, `operators`, `demo-mesh`, and its error contract
//! (exit status 2 and a one-line message on bad input).

mod common;

use common::*;
use duofm_kernel::geometry::ShapeOperators;
use duofm_kernel::io::npz::read_npz;
use duofm_kernel::mesh::{clean, normalize_unit_area};
use duofm_kernel::sparse::Csr;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn duofm(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_duofm"))
        .args(args)
        .output()
        .expect("run duofm")
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("duofm-cli-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

fn demo(path: &Path) {
    let o = duofm(&["demo-mesh", "--out", path.to_str().unwrap(), "--level", "2"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn info_json_reports_counts_topology_and_cleanup() {
    let p = tmp("demo_info.off");
    demo(&p);
    let o = duofm(&["info", p.to_str().unwrap(), "--json"]);
    assert!(o.status.success());
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["vertices"], 162);
    assert_eq!(v["faces"], 320);
    assert_eq!(v["boundary_edges"], 0);
    assert_eq!(v["nonmanifold_edges"], 0);
    assert_eq!(v["components"], 1);
    assert_eq!(v["euler"], 2);
    assert!(v["area"].as_f64().unwrap() > 0.0);
    assert_eq!(v["cleanup"]["changed"], false);

    let Some(data) = data_dir() else { return };
    let p = data.join("robustness/libigl_tests/degenerated.obj");
    let o = duofm(&["info", p.to_str().unwrap(), "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(
        (v["vertices"].as_u64(), v["faces"].as_u64()),
        (Some(7), Some(24))
    );
    assert_eq!(v["nonmanifold_edges"], 6);
    assert_eq!(v["cleanup"]["removed_duplicate_faces"], 12);
    assert_eq!(v["cleaned"]["faces"], 12);
    let p = data.join("robustness/libigl_tests/sliver_tet.ply");
    let o = duofm(&["info", p.to_str().unwrap(), "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["vertices"], 5009);
    assert_eq!(v["unreferenced_vertices"], 5005);
    assert_eq!(v["cleanup"]["removed_unreferenced_vertices"], 5005);
}

fn csr_from(
    arrays: &std::collections::HashMap<String, duofm_kernel::io::npy::NpyArray>,
    name: &str,
) -> Csr<f64> {
    let ints = |k: &str| -> Vec<usize> {
        arrays[k]
            .to_i64()
            .unwrap()
            .iter()
            .map(|&x| x as usize)
            .collect()
    };
    let shape = ints(&format!("{name}_shape"));
    Csr::from_parts(
        shape[0],
        shape[1],
        ints(&format!("{name}_indptr")),
        ints(&format!("{name}_indices")),
        arrays[&format!("{name}_data")].to_f64().unwrap(),
    )
    .unwrap()
}

#[test]
fn operators_npz_has_the_contract_arrays() {
    let mesh = tmp("demo_ops.obj");
    demo(&mesh);
    let out = tmp("demo_ops.npz");
    let o = duofm(&[
        "operators",
        mesh.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let arrays: std::collections::HashMap<_, _> = read_npz(&std::fs::read(&out).unwrap())
        .unwrap()
        .into_iter()
        .collect();
    let n = 162;
    assert_eq!(arrays["vertices"].shape, vec![n, 3]);
    assert_eq!(arrays["faces"].shape, vec![320, 3]);
    assert!(matches!(
        arrays["faces"].data,
        duofm_kernel::io::npy::NpyData::I64(_)
    ));
    assert_eq!(arrays["mass"].shape, vec![n]);
    assert_eq!(arrays["mass_voronoi"].shape, vec![n]);
    assert_eq!(arrays["frames"].shape, vec![n, 3, 3]);
    for name in ["L", "gradX", "gradY", "Lconn", "gradC"] {
        for part in ["indptr", "indices", "data", "shape"] {
            assert!(
                arrays.contains_key(&format!("{name}_{part}")),
                "missing {name}_{part}"
            );
        }
        assert_eq!(
            arrays[&format!("{name}_shape")].to_i64().unwrap(),
            vec![n as i64, n as i64]
        );
    }
    assert!(matches!(
        arrays["Lconn_data"].data,
        duofm_kernel::io::npy::NpyData::C128(_)
    ));
    assert!(matches!(
        arrays["gradC_data"].data,
        duofm_kernel::io::npy::NpyData::C128(_)
    ));
    // Normalised: unit area; and the values are the kernel's.
    let v = arrays["vertices"].to_f64().unwrap();
    let m = duofm_kernel::io::read_obj(&std::fs::read(&mesh).unwrap(), &Default::default())
        .unwrap()
        .mesh;
    let (mut m, _) = clean(&m).unwrap();
    normalize_unit_area(&mut m).unwrap();
    let flat: Vec<f64> = m.vertices().iter().flatten().copied().collect();
    assert_eq!(v, flat);
    let ops = ShapeOperators::compute(&m).unwrap();
    assert_eq!(csr_from(&arrays, "L"), ops.laplacian);
    assert_eq!(csr_from(&arrays, "gradY"), ops.grad_y);
    assert_eq!(arrays["mass"].to_f64().unwrap(), ops.mass);
    let area: f64 = arrays["mass"].to_f64().unwrap().iter().sum();
    assert!((area - 1.0).abs() < 1e-6);

    let raw = tmp("demo_raw.npz");
    let o = duofm(&[
        "operators",
        mesh.to_str().unwrap(),
        "--out",
        raw.to_str().unwrap(),
        "--no-normalize",
    ]);
    assert!(o.status.success());
    let arrays: std::collections::HashMap<_, _> = read_npz(&std::fs::read(&raw).unwrap())
        .unwrap()
        .into_iter()
        .collect();
    let area: f64 = arrays["mass"].to_f64().unwrap().iter().sum();
    assert!(
        (area - 1.0).abs() > 0.1,
        "--no-normalize keeps the input scale"
    );
}

#[test]
fn bad_input_exits_2_with_one_line() {
    let cases: Vec<(String, Vec<u8>)> = vec![
        ("missing.off".into(), vec![]),
        ("garbage.off".into(), b"OFF\n3 1 0\n0 0 0\n1 0 zz\n".to_vec()),
        ("index.obj".into(), b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n".to_vec()),
        ("nan.off".into(), b"OFF\n3 1 0\n0 0 0\n1 0 nan\n0 1 0\n3 0 1 2\n".to_vec()),
        ("flat.off".into(), b"OFF\n3 1 0\n0 0 0\n1 0 0\n2 0 0\n3 0 1 2\n".to_vec()),
        ("huge.ply".into(), b"ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\nproperty float z\nend_header\n".to_vec()),
        ("binary.stl".into(), vec![0xFF; 300]),
        ("unknown.xyz".into(), b"1 2 3\n".to_vec()),
    ];
    for (name, bytes) in cases {
        let p = tmp(&name);
        if !bytes.is_empty() {
            std::fs::write(&p, &bytes).unwrap();
        } else {
            let _ = std::fs::remove_file(&p);
        }
        for args in [
            vec!["info", p.to_str().unwrap()],
            vec!["operators", p.to_str().unwrap(), "--out", "/dev/null"],
        ] {
            let o = duofm(&args);
            let err = String::from_utf8_lossy(&o.stderr);
            assert_eq!(o.status.code(), Some(2), "{name}: {err}");
            assert_eq!(
                err.trim_end().lines().count(),
                1,
                "{name}: one line, got {err:?}"
            );
            assert!(err.starts_with("duofm: error:"), "{name}: {err}");
        }
    }
}

#[test]
fn spectrum_npz_has_eigenpairs() {
    let mesh = tmp("demo_spec.off");
    demo(&mesh);
    let out = tmp("demo_spec.npz");
    let o = duofm(&[
        "spectrum",
        mesh.to_str().unwrap(),
        "--k",
        "30",
        "--kq",
        "10",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let arrays: std::collections::HashMap<_, _> = read_npz(&std::fs::read(&out).unwrap())
        .unwrap()
        .into_iter()
        .collect();
    let n = 162;
    assert_eq!(arrays["evals"].shape, vec![30]);
    assert_eq!(arrays["evecs"].shape, vec![n, 30]);
    assert_eq!(arrays["cevals"].shape, vec![10]);
    assert_eq!(arrays["cevecs"].shape, vec![n, 10]);
    assert!(matches!(
        arrays["cevecs"].data,
        duofm_kernel::io::npy::NpyData::C128(_)
    ));
    let ev = arrays["evals"].to_f64().unwrap();
    assert!(ev.windows(2).all(|w| w[0] <= w[1]) && ev[0] >= 0.0);
    // Φᵀ M Φ = I.
    let phi = arrays["evecs"].to_f64().unwrap();
    let m = arrays["mass"].to_f64().unwrap();
    for a in 0..30 {
        for b in 0..30 {
            let s: f64 = (0..n)
                .map(|i| phi[i * 30 + a] * m[i] * phi[i * 30 + b])
                .sum();
            assert!((s - if a == b { 1.0 } else { 0.0 }).abs() < 1e-10);
        }
    }
    // The operators are in the same file.
    assert!(arrays.contains_key("L_data") && arrays.contains_key("gradC_data"));
    let bad = duofm(&[
        "spectrum",
        mesh.to_str().unwrap(),
        "--k",
        "999",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(bad.status.success(), "k larger than n is capped at n");
}
