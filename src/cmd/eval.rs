//! `duofm eval --shapes DIR --corres DIR [--pairs PAIRS.txt] [--model M] [--json]
//! [--no-zoomout] [--no-repair] [--adapt N]`: the benchmark score of digest §5 — for each pair, the mean geodesic error
//! over the `.vts` template points on the unit-area target, ×100, and the fraction of
//! template points sent to the mirror side (`.sym.vts`), then their means over pairs.
//! Without `--pairs`, all ordered pairs of the folder's shapes are evaluated.

use crate::cache::precomputed;
use crate::cmd::train::mesh_files;
use crate::progress;
use duofm::adapt::{adapt_pair, AdaptOptions};
use duofm::pipeline::{load_model, prepare, Prepared};
use duofm::report::Report;
use duofm_kernel::correspondence::{
    geodesic_errors, geodesic_matrix, mirror_fraction, parse_vts, DistanceMatrix, EdgeGraph,
};
use duofm_kernel::matching::{vertex_map_refined, Refinement};
use duofm_kernel::nn::Tape;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Options of `duofm eval`.
pub struct EvalArgs {
    pub shapes: PathBuf,
    pub corres: PathBuf,
    pub pairs: Option<PathBuf>,
    pub model: Option<PathBuf>,
    pub json: bool,
    pub refine: Refinement,
    pub adapt: Option<AdaptOptions>,
    pub cache: Option<PathBuf>,
}

fn read_vts(
    dir: &Path,
    name: &str,
    suffix: &str,
    p: &Prepared,
) -> Result<Option<Vec<usize>>, String> {
    let path = dir.join(format!("{name}{suffix}"));
    let Ok(bytes) = std::fs::read(&path) else {
        return Ok(None);
    };
    // `vertex_map[c]` is the file index of cleaned vertex `c`; a cache file edited by hand
    // may hold anything, so check it before indexing with it.
    let map = &p.data.vertex_map;
    if map.iter().any(|&v| v < 0 || v > u32::MAX as i64) {
        return Err(format!(
            "{}: the precomputation's vertex_map holds an invalid index (delete the cache entry)",
            path.display()
        ));
    }
    let nfile = if map.is_empty() {
        p.data.n()
    } else {
        map.iter().map(|&v| v as usize + 1).max().unwrap_or(0)
    };
    let v = parse_vts(&bytes, nfile).map_err(|e| format!("{}: {e}", path.display()))?;
    if map.is_empty() || map.iter().enumerate().all(|(i, &f)| f as usize == i) {
        return Ok(Some(v));
    }
    let mut inv = vec![usize::MAX; nfile];
    for (c, &f) in map.iter().enumerate() {
        inv[f as usize] = c;
    }
    v.iter()
        .map(|&f| {
            let c = inv[f];
            (c != usize::MAX).then_some(c).ok_or(format!(
                "{}: vertex {f} was removed by the clean-up",
                path.display()
            ))
        })
        .collect::<Result<Vec<_>, _>>()
        .map(Some)
}

/// Runs `duofm eval`.
pub fn eval(args: EvalArgs) -> Result<(), String> {
    let t0 = Instant::now();
    let net = load_model(args.model.as_deref())?;
    let files = mesh_files(&args.shapes)?;
    let by_name: HashMap<String, PathBuf> = files
        .iter()
        .filter_map(|f| Some((f.file_stem()?.to_str()?.to_string(), f.clone())))
        .collect();
    let pairs: Vec<(String, String)> = match &args.pairs {
        Some(p) => {
            let text = std::fs::read_to_string(p)
                .map_err(|e| format!("cannot read {}: {e}", p.display()))?;
            text.lines()
                .filter(|l| !l.trim().is_empty())
                .map(|l| {
                    let mut it = l.split_whitespace();
                    match (it.next(), it.next()) {
                        (Some(a), Some(b)) => Ok((a.to_string(), b.to_string())),
                        _ => Err(format!(
                            "{}: bad line `{l}` (want two shape names)",
                            p.display()
                        )),
                    }
                })
                .collect::<Result<_, _>>()?
        }
        None => {
            let mut names: Vec<&String> = by_name.keys().collect();
            names.sort();
            let mut v = Vec::new();
            for a in &names {
                for b in &names {
                    if a != b {
                        v.push(((*a).clone(), (*b).clone()));
                    }
                }
            }
            v
        }
    };
    let cache = crate::cache::resolve(args.cache.as_deref())?;
    crate::cache::announce(&cache);
    let mut prepared: HashMap<String, Prepared> = HashMap::new();
    let n_shapes = pairs
        .iter()
        .flat_map(|(a, b)| [a, b])
        .collect::<std::collections::HashSet<_>>()
        .len();
    // One tape for every shape: its buffers are reused from one to the next.
    let mut tape = Tape::with_threads(2);
    for (a, b) in &pairs {
        for nm in [a, b] {
            if prepared.contains_key(nm) {
                continue;
            }
            let f = by_name
                .get(nm)
                .ok_or(format!("{}: no mesh called {nm}", args.shapes.display()))?;
            let (d, _) = precomputed(f, &cache, 128, 0)?;
            let mut p = prepare(&net, d, &f.display().to_string(), &mut tape)?;
            // The adaptation's Q term needs the complex spectrum: once per shape.
            if args.adapt.is_some_and(|a| a.use_q)
                && duofm_kernel::adapt::is_closed_manifold(&p.data).map_err(|e| e.to_string())?
            {
                duofm_kernel::adapt::add_connection_spectrum(&mut p.data)
                    .map_err(|e| format!("{nm}: {e}"))?;
            }
            prepared.insert(nm.clone(), p);
            let ready = prepared.len();
            progress::update(ready, n_shapes, || format!("{ready} shapes ready"));
        }
    }
    progress::end();
    // Group by target so each target's geodesic matrix is computed once.
    let mut order: Vec<usize> = (0..pairs.len()).collect();
    order.sort_by(|&i, &j| pairs[i].1.cmp(&pairs[j].1));
    let mut rows = Vec::with_capacity(pairs.len());
    let mut current: Option<(String, Vec<f32>)> = None;
    let mut adapt_seconds = 0.0;
    for (done, &pi) in order.iter().enumerate() {
        let (a, b) = &pairs[pi];
        let (pa, pb) = (&prepared[a], &prepared[b]);
        if current.as_ref().map(|c| &c.0) != Some(b) {
            let g = EdgeGraph::new(&pb.data.vertices, &pb.data.faces)
                .map_err(|e| format!("{b}: {e}"))?;
            let n = pb.data.n();
            let mut m = vec![0.0f32; n * n];
            let src: Vec<usize> = (0..n).collect();
            geodesic_matrix(&mut m, &g, &src).map_err(|e| format!("{b}: {e}"))?;
            current = Some((b.clone(), m));
        }
        let dm = &current.as_ref().unwrap().1;
        let mut dist = DistanceMatrix::new(dm, pb.data.n()).map_err(|e| e.to_string())?;
        let adapted;
        let (pa, pb) = match &args.adapt {
            Some(ao) => {
                let (mut xa, mut xb) = (pa.clone(), pb.clone());
                let ad = adapt_pair(&net, &mut xa, &mut xb, ao, &mut |_, _| {})
                    .map_err(|e| format!("{a} → {b}: {e}"))?;
                adapt_seconds += ad.seconds;
                adapted = (xa, xb);
                (&adapted.0, &adapted.1)
            }
            None => (pa, pb),
        };
        let (t12, fmap, repair) = vertex_map_refined(pa, pb, net.config.c_out, args.refine)
            .map_err(|e| format!("{a} → {b}: {e}"))?;
        let report = Report::new(&pa.data, &pb.data, &t12, &fmap)?.with_repair(repair);
        let vts1 = read_vts(&args.corres, a, ".vts", pa)?
            .ok_or(format!("{}: no {a}.vts", args.corres.display()))?;
        let vts2 = read_vts(&args.corres, b, ".vts", pb)?
            .ok_or(format!("{}: no {b}.vts", args.corres.display()))?;
        let mut errs = vec![0.0; vts1.len()];
        // The precomputed shapes are unit-area, so sqrt(area) = 1.
        let mean = geodesic_errors(&mut errs, &t12, &vts1, &vts2, &mut dist, 1.0)
            .map_err(|e| format!("{a} → {b}: {e}"))?;
        let mirror = match read_vts(&args.corres, b, ".sym.vts", pb)? {
            Some(sym) => Some(
                mirror_fraction(&t12, &vts1, &vts2, &sym, &mut dist)
                    .map_err(|e| format!("{a} → {b}: {e}"))?
                    .fraction(),
            ),
            None => None,
        };
        rows.push((pi, 100.0 * mean, mirror, report));
        progress::update(done + 1, pairs.len(), || {
            format!("evaluated {}/{} pairs", done + 1, pairs.len())
        });
    }
    progress::end();
    rows.sort_by_key(|r| r.0);
    let mean_err = rows.iter().map(|r| r.1).sum::<f64>() / rows.len() as f64;
    let mirrors: Vec<f64> = rows.iter().filter_map(|r| r.2).collect();
    let mean_mirror =
        (!mirrors.is_empty()).then(|| mirrors.iter().sum::<f64>() / mirrors.len() as f64);
    let flagged = rows.iter().filter(|r| !r.3.ok()).count();
    let worst = rows.iter().map(|r| r.1).fold(0.0f64, f64::max);
    if args.json {
        let per: Vec<serde_json::Value> = rows
            .iter()
            .map(|(pi, e, m, r)| {
                let health: serde_json::Value =
                    serde_json::from_str(&r.to_json()).unwrap_or(serde_json::Value::Null);
                serde_json::json!({"source": pairs[*pi].0, "target": pairs[*pi].1, "error_x100": e, "mirror_fraction": m, "health": health})
            })
            .collect();
        let out = serde_json::json!({
            "pairs": per,
            "mean_error_x100": mean_err,
            "mean_mirror_fraction": mean_mirror,
            "n_pairs": rows.len(),
            "n_flagged": flagged,
            "worst_error_x100": worst,
            "zoomout": args.refine.zoomout,
            "repair": args.refine.repair,
            "adapt_steps": args.adapt.map(|a| a.steps).unwrap_or(0),
            "adapt_seconds": adapt_seconds,
        });
        println!(
            "{}",
            serde_json::to_string_pretty(&out).map_err(|e| e.to_string())?
        );
    } else {
        println!("source\ttarget\terror_x100\tmirror_fraction\thealth");
        for (pi, e, m, r) in &rows {
            let ms = m.map(|m| format!("{m:.4}")).unwrap_or_else(|| "-".into());
            let hs = if r.ok() { "ok" } else { "flagged" };
            println!("{}\t{}\t{e:.3}\t{ms}\t{hs}", pairs[*pi].0, pairs[*pi].1);
        }
        let ms = mean_mirror
            .map(|m| format!("{m:.4}"))
            .unwrap_or_else(|| "-".into());
        println!(
            "mean ({} pairs)\t\t{mean_err:.3}\t{ms}\t{flagged} flagged",
            rows.len()
        );
    }
    eprintln!(
        "duofm: evaluated {} pairs in {:.1} s",
        rows.len(),
        t0.elapsed().as_secs_f64()
    );
    Ok(())
}
