//! `duofm match A B [--model M] --out MAP.txt [--color-out B_colored.ply] [--zoomout]
//! [--json]`.
//!
//! Every match comes with its health report (`crate::report`): printed on stderr, written
//! beside the map as `MAP.txt.health.json`, and part of `--json`'s output on stdout.
//!
//! Writes one 0-based vertex index of B's file per vertex of A's file, in A's file order,
//! whatever the clean-up changed inside (a vertex the clean-up dropped takes the match of
//! the nearest kept vertex). Boundaries, non-manifold edges and duplicate triangles are
//! fine: matching needs only the Laplacian basis, not the complex one.

use crate::load::{load, Loaded};
use crate::multires::{lift, working_mesh};
use crate::pipeline::{load_model, prepare, vertex_map, vertex_map_and_fmap, Prepared};
use crate::report::Report;
use duofm_kernel::io::write_ply;
use duofm_kernel::mesh::Simplified;
use duofm_kernel::precompute::precompute;
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

/// For each vertex of the input file, its cleaned index (dropped vertices take their
/// nearest kept vertex, by the file's coordinates).
pub fn file_to_clean(l: &Loaded) -> Vec<usize> {
    let nin = l.read.mesh.n_vertices();
    let inv = l.report.inverse_map(nin);
    let verts = l.read.mesh.vertices();
    let kept: Vec<usize> = (0..nin).filter(|&v| inv[v].is_some()).collect();
    (0..nin)
        .map(|v| match inv[v] {
            Some(c) => c as usize,
            None => {
                let p = verts[v];
                let best = kept
                    .iter()
                    .min_by(|&&a, &&b| {
                        let d = |q: [f64; 3]| (0..3).map(|i| (q[i] - p[i]).powi(2)).sum::<f64>();
                        d(verts[a]).total_cmp(&d(verts[b]))
                    })
                    .copied()
                    .unwrap_or(0);
                inv[best].map(|c| c as usize).unwrap_or(0)
            }
        })
        .collect()
}

/// A mesh read, cleaned and normalised, its working mesh (its simplification when it is
/// larger than the working resolution), and the working mesh prepared for matching.
struct Side {
    loaded: Loaded,
    simplified: Option<Simplified>,
    prepared: Prepared,
    seconds: f64,
}

/// Reads, cleans, normalises and (when it is large) simplifies one mesh.
fn load_working(path: &Path, working: usize) -> Result<(Loaded, Option<Simplified>), String> {
    let loaded = load(path, true)?;
    let simplified =
        working_mesh(&loaded.mesh, working).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok((loaded, simplified))
}

/// Both sides: reading and simplifying on two threads (natively; one after the other in a
/// browser, which has no threads here), then the spectra and the network one after the
/// other (each uses both threads).
fn prepared_pair(
    a: &Path,
    b: &Path,
    net: &duofm_kernel::nn::DiffusionNet<f32>,
    working: usize,
) -> Result<(Side, Side), String> {
    let t = Instant::now();
    #[cfg(not(target_arch = "wasm32"))]
    let (ra, rb) = std::thread::scope(|s| {
        let hb = s.spawn(|| load_working(b, working));
        let ra = load_working(a, working);
        (
            ra,
            hb.join()
                .unwrap_or_else(|_| Err("reader thread panicked".into())),
        )
    });
    #[cfg(target_arch = "wasm32")]
    let (ra, rb) = (load_working(a, working), load_working(b, working));
    let t_read = t.elapsed().as_secs_f64() / 2.0;
    // The read-and-simplify time is shared by both sides: each is given half of it.
    let finish = |path: &Path, (loaded, simplified): (Loaded, Option<Simplified>)| {
        let t = Instant::now();
        let name = path.display();
        let mesh = simplified.as_ref().map_or(&loaded.mesh, |s| &s.mesh);
        let d = precompute(mesh, 128, 0).map_err(|e| format!("{name}: {e}"))?;
        let prepared = prepare(net, d, &name.to_string())?;
        Ok::<Side, String>(Side {
            loaded,
            simplified,
            prepared,
            seconds: t_read + t.elapsed().as_secs_f64(),
        })
    };
    Ok((finish(a, ra?)?, finish(b, rb?)?))
}

/// The options of `duofm match` beside its two meshes and its output.
pub struct MatchOptions<'a> {
    /// Model weights (`None`: the shipped model).
    pub model: Option<&'a Path>,
    /// Where to write the target coloured by the source's colours.
    pub color_out: Option<&'a Path>,
    /// Refine with ZoomOut.
    pub refine: bool,
    /// Print the result and the health report as JSON on stdout.
    pub json: bool,
    /// The working resolution (`crate::multires`; 0: always the full meshes).
    pub working: usize,
}

/// A smooth colour of a mesh's coordinates (each axis of the bounding box to one channel).
pub fn coordinate_colors(v: &[[f64; 3]]) -> Vec<[u8; 3]> {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in v {
        for i in 0..3 {
            lo[i] = lo[i].min(p[i]);
            hi[i] = hi[i].max(p[i]);
        }
    }
    v.iter()
        .map(|p| {
            let mut c = [0u8; 3];
            for i in 0..3 {
                let t = if hi[i] > lo[i] {
                    (p[i] - lo[i]) / (hi[i] - lo[i])
                } else {
                    0.5
                };
                c[i] = (30.0 + 210.0 * t).round() as u8;
            }
            c
        })
        .collect()
}

/// Runs `duofm match`.
pub fn match_meshes(a: &Path, b: &Path, out: &Path, o: &MatchOptions) -> Result<(), String> {
    let t0 = Instant::now();
    let (color_out, refine, json) = (o.color_out, o.refine, o.json);
    let net = load_model(o.model)?;
    let (sa, sb) = prepared_pair(a, b, &net, o.working)?;
    let (la, pa, ta) = (&sa.loaded, &sa.prepared, sa.seconds);
    let (lb, pb, tb) = (&sb.loaded, &sb.prepared, sb.seconds);
    let t = Instant::now();
    let d = net.config.c_out;
    let (tc, fmap) = vertex_map_and_fmap(pa, pb, d, refine)?;
    let report = Report::new(&pa.data, &pb.data, &tc, &fmap)?;
    let t12 = lift(
        &la.mesh,
        sa.simplified.as_ref(),
        &lb.mesh,
        sb.simplified.as_ref(),
        &tc,
    )?;
    let tmap = t.elapsed().as_secs_f64();
    let fa = file_to_clean(la);
    let mut text = String::with_capacity(fa.len() * 6);
    for &c in &fa {
        let _ = writeln!(text, "{}", lb.report.vertex_map[t12[c]]);
    }
    std::fs::write(out, text).map_err(|e| format!("cannot write {}: {e}", out.display()))?;
    if let Some(co) = color_out {
        // B's vertices take the colour of the A vertex matched to them (the map B → A).
        let tc21 = vertex_map(pb, pa, d, refine)?;
        let t21 = lift(
            &lb.mesh,
            sb.simplified.as_ref(),
            &la.mesh,
            sa.simplified.as_ref(),
            &tc21,
        )?;
        let ca = coordinate_colors(la.mesh.vertices());
        let fb = file_to_clean(lb);
        let colors: Vec<[u8; 3]> = fb.iter().map(|&c| ca[t21[c]]).collect();
        let bytes = write_ply(&lb.read.mesh, Some(&colors)).map_err(|e| e.to_string())?;
        std::fs::write(co, bytes).map_err(|e| format!("cannot write {}: {e}", co.display()))?;
    }
    let health_path = {
        let mut p = out.as_os_str().to_owned();
        p.push(".health.json");
        std::path::PathBuf::from(p)
    };
    std::fs::write(&health_path, report.to_json() + "\n")
        .map_err(|e| format!("cannot write {}: {e}", health_path.display()))?;
    let total = t0.elapsed().as_secs_f64();
    eprintln!(
        "duofm: matched {} ({} vertices) -> {} ({} vertices){}: {} (total {total:.2} s: source {ta:.2} s, target {tb:.2} s, map {tmap:.2} s)",
        a.display(),
        la.read.mesh.n_vertices(),
        b.display(),
        lb.read.mesh.n_vertices(),
        if refine { " with ZoomOut" } else { "" },
        out.display(),
    );
    let (wa, wb) = (pa.data.n(), pb.data.n());
    if sa.simplified.is_some() || sb.simplified.is_some() {
        eprintln!(
            "duofm: matched at the working resolution ({wa} and {wb} vertices; simplified and lifted back)"
        );
    }
    eprintln!("duofm: health: {}", report.summary());
    for w in &report.warnings {
        eprintln!("duofm: warning: {w}");
    }
    if json {
        println!(
            "{{\"map\":{},\"source_vertices\":{},\"target_vertices\":{},\"working_vertices\":[{wa},{wb}],\"zoomout\":{refine},\"seconds\":{{\"total\":{total},\"source\":{ta},\"target\":{tb},\"map\":{tmap}}},\"health\":{}}}",
            crate::report::json_string(&out.display().to_string()),
            la.read.mesh.n_vertices(),
            lb.read.mesh.n_vertices(),
            report.to_json()
        );
    }
    Ok(())
}
