//! `duofm match A B [--model M] --out MAP.txt [--color-out B_colored.ply] [--no-zoomout] [--no-repair]
//! [--json]`.
//!
//! Every match comes with its health report (`duofm::report`): printed on stderr, written
//! beside the map as `MAP.txt.health.json`, and part of `--json`'s output on stdout.
//!
//! Writes one 0-based vertex index of B's file per vertex of A's file, in A's file order,
//! whatever the clean-up changed inside (a vertex the clean-up dropped takes the match of
//! the nearest kept vertex). Boundaries, non-manifold edges and duplicate triangles are
//! fine: matching needs only the Laplacian basis, not the complex one.

use crate::progress;
use duofm::adapt::{adapt_pair, AdaptOptions};
use duofm::load::load;
use duofm::matcher::{coordinate_colors, match_sides_with, prepare_pair, Timed};
use duofm::pipeline::load_model;
use duofm_kernel::io::write_ply;
use duofm_kernel::matching::Refinement;
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

/// Both sides, each read, cleaned, simplified when large, precomputed and run through the
/// network on its own thread (`duofm::matcher::prepare_pair`).
fn prepared_pair(
    a: &Path,
    b: &Path,
    net: &duofm_kernel::nn::DiffusionNet<f32>,
    working: usize,
) -> Result<(Timed, Timed), String> {
    let (na, nb) = (a.display().to_string(), b.display().to_string());
    prepare_pair(|| load(a, true), || load(b, true), working, net, (&na, &nb))
}

/// The options of `duofm match` beside its two meshes and its output.
pub struct MatchOptions<'a> {
    /// Model weights (`None`: the shipped model).
    pub model: Option<&'a Path>,
    /// Where to write the target coloured by the source's colours.
    pub color_out: Option<&'a Path>,
    /// ZoomOut and the orientation repair.
    pub refine: Refinement,
    /// Adapt the network to the pair first.
    pub adapt: Option<AdaptOptions>,
    /// Print the result and the health report as JSON on stdout.
    pub json: bool,
    /// The working resolution (`duofm::multires`; 0: always the full meshes).
    pub working: usize,
}

/// Runs `duofm match`.
pub fn match_meshes(a: &Path, b: &Path, out: &Path, o: &MatchOptions) -> Result<(), String> {
    let t0 = Instant::now();
    let (color_out, refine, json) = (o.color_out, o.refine, o.json);
    let net = load_model(o.model)?;
    let ((mut sa, ta), (mut sb, tb)) = prepared_pair(a, b, &net, o.working)?;
    let mut adapt_json = String::from("null");
    if let Some(ao) = &o.adapt {
        let ad = adapt_pair(&net, &mut sa.prepared, &mut sb.prepared, ao, &mut |i, r| {
            progress::update(i, ao.steps, || {
                format!("adapting {i}/{} (loss {:.3})", ao.steps, r.loss)
            });
        })?;
        progress::end();
        eprintln!(
            "duofm: adapted in {:.2} s ({:.3} s a step{}, set-up {:.2} s); pair loss {:.3} -> {:.3}",
            ad.seconds,
            ad.seconds / ao.steps as f64,
            if ad.with_q { ", with the Q term" } else { ", without the Q term (a mesh is not a closed manifold)" },
            ad.setup_seconds,
            ad.loss.0,
            ad.loss.1
        );
        adapt_json = format!(
            "{{\"steps\":{},\"lr\":{},\"seed\":{},\"with_q\":{},\"loss_before\":{},\"loss_after\":{},\"seconds\":{},\"seconds_per_step\":{}}}",
            ao.steps,
            ao.lr,
            ao.seed,
            ad.with_q,
            ad.loss.0,
            ad.loss.1,
            ad.seconds,
            ad.seconds / ao.steps as f64
        );
    }
    let (la, lb) = (&sa.loaded, &sb.loaded);
    let t = Instant::now();
    let d = net.config.c_out;
    let m = match_sides_with(&sa, &sb, d, refine)?;
    let map = m.file_map(&sa, &sb);
    let report = m.report;
    let tmap = t.elapsed().as_secs_f64();
    let mut text = String::with_capacity(map.len() * 6);
    for &j in &map {
        let _ = writeln!(text, "{j}");
    }
    std::fs::write(out, text).map_err(|e| format!("cannot write {}: {e}", out.display()))?;
    if let Some(co) = color_out {
        // B's vertices take the colour of the A vertex matched to them (the map B → A).
        let t21 = match_sides_with(&sb, &sa, d, refine)?.clean;
        let ca = coordinate_colors(la.mesh.vertices());
        let fb = duofm::matcher::file_to_clean(lb);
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
    let (wa, wb) = (sa.prepared.data.n(), sb.prepared.data.n());
    // ZoomOut runs only up to the refinement limit (`matching::REFINE_MAX_VERTICES`).
    let zoomed = refine.zoomout && wa.max(wb) <= duofm_kernel::matching::REFINE_MAX_VERTICES;
    eprintln!(
        "duofm: matched {} ({} vertices) -> {} ({} vertices){}: {} (total {total:.2} s: source {ta:.2} s, target {tb:.2} s, map {tmap:.2} s)",
        a.display(),
        la.read.mesh.n_vertices(),
        b.display(),
        lb.read.mesh.n_vertices(),
        if zoomed { " with ZoomOut" } else { "" },
        out.display(),
    );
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
            "{{\"map\":{},\"source_vertices\":{},\"target_vertices\":{},\"working_vertices\":[{wa},{wb}],\"zoomout\":{},\"seconds\":{{\"total\":{total},\"source\":{ta},\"target\":{tb},\"map\":{tmap}}},\"health\":{},\"adapt\":{adapt_json}}}",
            duofm::report::json_string(&out.display().to_string()),
            la.read.mesh.n_vertices(),
            lb.read.mesh.n_vertices(),
            zoomed,
            report.to_json()
        );
    }
    Ok(())
}
