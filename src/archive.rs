//! A mesh's whole precomputation as the bytes of the `.npz` contract of `duofm operators`
//! and `duofm spectrum` (array names in the README): the mesh, its operators
//! (`duofm_kernel::geometry::ShapeOperators`) and the Laplacian's and connection Laplacian's
//! smallest eigenpairs (`duofm_kernel::eigen`), computed on two threads.

use crate::load::Loaded;
use crate::npz_out::{csr, dense, ToNpy};
use duofm_kernel::eigen::{generalized_smallest_with, EigenPairs, SpectrumParams};
use duofm_kernel::geometry::ShapeOperators;
use duofm_kernel::io::npy::NpyData;
use duofm_kernel::io::npz::NpzWriter;
use duofm_kernel::scalar::Scalar;
use duofm_kernel::sparse::{Csr, LdltSymbolic};
use std::time::Instant;

/// Computes a loaded mesh's operators (and `k`/`kq` eigenpairs) as the bytes of the `.npz`
/// that `duofm spectrum` writes, with a one-line summary of sizes and stage timings
/// (`t0`: when the work began, reading included); `name` is used in messages, and with
/// `progress` a line on stderr announces each spectrum of a large mesh.
pub fn precompute_npz(
    l: &Loaded,
    name: &str,
    k: usize,
    kq: usize,
    t0: Instant,
    progress: bool,
) -> Result<(Vec<u8>, String), String> {
    let at = |e: duofm_kernel::Error| format!("{name}: {e}");
    let named = |e: String| format!("{name}: {e}");
    // The Laplacian spectrum (the longest job) needs only L and the mass: it starts on this
    // thread as soon as they exist, while a second thread computes the other operators and
    // the connection Laplacian's spectrum; this thread then writes the archive's operator
    // arrays while that spectrum finishes.
    // One LDLᴴ analysis serves both Laplacians (the connection Laplacian has L's pattern:
    // the edge graph and the diagonal; the solver checks the pattern's fingerprint and
    // makes its own otherwise). It depends on the pattern alone, so the second thread
    // makes it first, from the mesh's edges, while this one computes L and the mass.
    let n = l.mesh.n_vertices();
    // Meshes of this size take about a second or more per spectrum: say what is happening
    // (when the caller shows progress).
    let slow = progress && n > 4_000;
    // The Laplacian's refinement step comes after the connection Laplacian is done, so it
    // may use both threads.
    let pk = (k > 0).then(|| SpectrumParams {
        threads: 2,
        ..SpectrumParams::diffusionnet(k.min(n))
    });
    let pq = (kq > 0).then(|| SpectrumParams::connection(kq.min(n)));
    let spectra = n * (k.min(n) * 8 + kq.min(n) * 16) + (k + kq) * 8 + 4096;
    let want_analysis = k > 0 || kq > 0;
    // Whichever thread finishes its spectrum first writes the operator arrays (the real
    // spectrum is usually the longer one; on the largest meshes the connection spectrum
    // can be).
    let claimed = std::sync::atomic::AtomicBool::new(false);
    let claim = || !claimed.swap(true, std::sync::atomic::Ordering::AcqRel);
    let (w, real, t_ops, t_complex) = std::thread::scope(|sc| -> Result<_, String> {
        let l = &l;
        let claim = &claim;
        let (to_other, from_main) = std::sync::mpsc::sync_channel(1);
        let (to_main, from_other) = std::sync::mpsc::sync_channel(1);
        let (ops_to_main, ops_from_other) = std::sync::mpsc::sync_channel(1);
        let pq = &pq;
        let other = sc.spawn(move || -> Result<_, String> {
            let analysis = want_analysis.then(|| edge_analysis(&l.mesh).ok()).flatten();
            let _ = to_main.send(analysis.clone());
            // L and the mass (the channel closes if the main thread failed).
            let Ok((lap, mass)) = from_main.recv() else {
                return Ok(Other::Pairs(None));
            };
            let ops = ShapeOperators::compute_from(&l.mesh, lap, mass).map_err(at)?;
            let t_ops = t0.elapsed().as_secs_f64();
            let ops = std::sync::Arc::new(ops);
            // The main thread may write the operator arrays (it stops waiting if this
            // thread failed: the channel then closes).
            let _ = ops_to_main.send((std::sync::Arc::clone(&ops), t_ops));
            let complex = match pq.as_ref() {
                Some(p) => Some(
                    solve(
                        "connection Laplacian",
                        &ops.connection_laplacian,
                        &ops.mass_voronoi,
                        p,
                        analysis.as_ref(),
                        slow,
                    )
                    .map_err(named)?,
                ),
                None => None,
            };
            if !claim() {
                return Ok(Other::Pairs(complex));
            }
            let mut w = operator_arrays(l, &ops, spectra)?;
            let t_complex = add_connection_pairs(&mut w, n, complex)?;
            Ok(Other::Archive(w, t_complex))
        });
        let (lap, mass) = ShapeOperators::laplacian_and_mass(&l.mesh).map_err(at)?;
        let _ = to_other.send((lap.clone(), mass.clone()));
        let analysis = match from_other.recv().ok().flatten() {
            Some(sym) => Some(sym),
            None if want_analysis => Some(LdltSymbolic::new(&lap).map_err(at)?),
            None => None,
        };
        let real = pk
            .as_ref()
            .map(|p| solve("Laplacian", &lap, &mass, p, analysis.as_ref(), slow))
            .transpose()
            .map_err(named)?;
        let Ok((ops, t_ops)) = ops_from_other.recv() else {
            return Err(match other.join() {
                Ok(Err(e)) => e,
                _ => "operators: worker thread panicked".to_string(),
            });
        };
        // Room for the spectra too: appending them then never moves the archive.
        let mine = if claim() {
            Some(operator_arrays(l, &ops, spectra)?)
        } else {
            None
        };
        drop(ops);
        let other = other
            .join()
            .unwrap_or_else(|_| Err("operators: worker thread panicked".into()))?;
        // The connection spectrum goes into the archive first (the archive's array order).
        let (w, t_complex) = match (mine, other) {
            (_, Other::Archive(w, t)) => (w, t),
            (Some(mut w), Other::Pairs(complex)) => {
                let t = add_connection_pairs(&mut w, n, complex)?;
                (w, t)
            }
            (None, Other::Pairs(_)) => {
                return Err("operators: no thread wrote the operator arrays".into())
            }
        };
        Ok((w, real, t_ops, t_complex))
    })?;
    // Both threads are free now: the Laplacian's eigenvectors are checksummed on two.
    let mut w = w.with_threads(2);
    let mut stages: Vec<(&str, f64)> = vec![("read+operators", t_ops)];
    if let Some((e, t)) = real {
        add_pairs(&mut w, ["evals", "evecs"], n, e)?;
        stages.push(("spectrum", t));
    }
    if let Some(t) = t_complex {
        stages.push(("connection spectrum", t));
    }
    let bytes = w.finish();
    let mut detail: Vec<String> = stages
        .iter()
        .map(|(s, t)| format!("{s} {t:.3} s"))
        .collect();
    if let Some(mb) = peak_memory_mb() {
        detail.push(format!("peak memory {mb:.0} MB"));
    }
    let summary = format!(
        "{} vertices, {} faces (total {:.3} s: {})",
        n,
        l.mesh.n_faces(),
        t0.elapsed().as_secs_f64(),
        detail.join(", ")
    );
    Ok((bytes, summary))
}

/// Adds the connection spectrum (if computed) as `cevals`/`cevecs`; returns its time.
fn add_connection_pairs(
    w: &mut NpzWriter,
    n: usize,
    complex: Option<(EigenPairs<duofm_kernel::Complex64>, f64)>,
) -> Result<Option<f64>, String> {
    match complex {
        Some((e, t)) => {
            add_pairs(w, ["cevals", "cevecs"], n, e)?;
            Ok(Some(t))
        }
        None => Ok(None),
    }
}

/// What the second thread of [`precompute_npz`] hands back: the archive with the operator
/// arrays and the connection spectrum (when it finished first) or the connection pairs
/// alone.
enum Other {
    Archive(NpzWriter, Option<f64>),
    Pairs(Option<(EigenPairs<duofm_kernel::Complex64>, f64)>),
}

/// The LDLᴴ analysis of the pattern of a mesh's Laplacian (the edge graph and the
/// diagonal), made without the Laplacian's values.
fn edge_analysis(mesh: &duofm_kernel::mesh::TriMesh) -> duofm_kernel::Result<LdltSymbolic> {
    let n = mesh.n_vertices();
    let (indptr, indices) = duofm_kernel::geometry::graph_pattern(mesh);
    let ones = vec![1.0f64; indices.len()];
    LdltSymbolic::new(&duofm_kernel::sparse::Csr::from_parts(
        n, n, indptr, indices, ones,
    )?)
}

/// The archive with the mesh and its operators (every array but the spectra).
fn operator_arrays(l: &Loaded, ops: &ShapeOperators, extra: usize) -> Result<NpzWriter, String> {
    let n = l.mesh.n_vertices();
    let sparse = |nnz: usize, value: usize| nnz * (value + 8) + (n + 1) * 8;
    let bytes = n * (24 + 8 + 8 + 8 + 72)
        + l.mesh.n_faces() * 24
        + sparse(ops.laplacian.nnz(), 8)
        + sparse(ops.grad_x.nnz(), 8)
        + sparse(ops.grad_y.nnz(), 8)
        + sparse(ops.connection_laplacian.nnz(), 16)
        + sparse(ops.grad_complex.nnz(), 16)
        + 16 * 1024;
    let mut w = NpzWriter::with_capacity(bytes + extra);
    let flat = |v: &[[f64; 3]]| NpyData::F64(v.iter().flatten().copied().collect());
    dense(&mut w, "vertices", vec![n, 3], flat(l.mesh.vertices()))?;
    dense(
        &mut w,
        "faces",
        vec![l.mesh.n_faces(), 3],
        NpyData::I64(l.mesh.faces().iter().flatten().map(|&i| i as i64).collect()),
    )?;
    dense(
        &mut w,
        "vertex_map",
        vec![n],
        NpyData::I64(l.report.vertex_map.iter().map(|&i| i as i64).collect()),
    )?;
    if let Some(t) = &l.normalization {
        dense(
            &mut w,
            "normalization_centroid",
            vec![3],
            NpyData::F64(t.centroid.to_vec()),
        )?;
        dense(
            &mut w,
            "normalization_scale",
            vec![1],
            NpyData::F64(vec![t.scale]),
        )?;
    }
    dense(&mut w, "mass", vec![n], NpyData::F64(ops.mass.clone()))?;
    dense(
        &mut w,
        "mass_voronoi",
        vec![n],
        NpyData::F64(ops.mass_voronoi.clone()),
    )?;
    dense(
        &mut w,
        "frames",
        vec![n, 3, 3],
        NpyData::F64(ops.frames.iter().flatten().flatten().copied().collect()),
    )?;
    csr(&mut w, "L", &ops.laplacian)?;
    csr(&mut w, "gradX", &ops.grad_x)?;
    csr(&mut w, "gradY", &ops.grad_y)?;
    csr(&mut w, "Lconn", &ops.connection_laplacian)?;
    csr(&mut w, "gradC", &ops.grad_complex)?;
    Ok(w)
}

/// Peak resident memory of this process (Linux `VmHWM`), in MB.
fn peak_memory_mb() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

/// Computes `p.k` eigenpairs of `(a, mass)`; returns them with the time taken.
fn solve<T: Scalar<Real = f64>>(
    what: &str,
    a: &Csr<T>,
    mass: &[f64],
    p: &SpectrumParams,
    analysis: Option<&LdltSymbolic>,
    announce: bool,
) -> Result<(EigenPairs<T>, f64), String> {
    if announce {
        eprintln!(
            "duofm: {} {what} eigenpairs of a {}-vertex mesh...",
            p.k,
            mass.len()
        );
    }
    let t = Instant::now();
    let e = generalized_smallest_with(a, mass, p, analysis)
        .map_err(|e| format!("{what} spectrum: {e}"))?;
    Ok((e, t.elapsed().as_secs_f64()))
}

/// Adds eigenpairs to the archive as `names[0]` (eigenvalues, `k`) and `names[1]`
/// (eigenvectors, `n × k`).
fn add_pairs<T: ToNpy + Scalar<Real = f64>>(
    w: &mut NpzWriter,
    names: [&str; 2],
    n: usize,
    e: EigenPairs<T>,
) -> Result<(), String> {
    let k = e.values.len();
    dense(w, names[0], vec![k], NpyData::F64(e.values))?;
    dense(w, names[1], vec![n, k], T::wrap(e.vectors))?;
    Ok(())
}
