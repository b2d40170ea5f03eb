//! `duofm demo [--out-dir DIR] [--level 4] [--model M] [--no-zoomout] [--no-repair]`: the main job on the
//! bundled default pair. Writes the project's generated pair (`demo_a.off`, a five-limbed
//! figure, and `demo_b.off`, the same figure with its limbs turned at their joints, same
//! connectivity), matches A to B with the
//! shipped model (`map.txt`, one B index per A vertex), writes B coloured by A's colours
//! (`demo_b_colored.ply`), and scores the map against the known ground truth (the identity):
//! mean geodesic error on the unit-area target, ×100, as the benchmarks report it.

use crate::cmd::{match_meshes, MatchOptions};
use duofm_kernel::correspondence::{geodesic_errors, geodesic_matrix, DistanceMatrix, EdgeGraph};
use duofm_kernel::io::write_off;
use duofm_kernel::matching::Refinement;
use duofm_kernel::mesh::shapes::demo_pair;
use duofm_kernel::mesh::{clean, normalize_unit_area};
use std::path::Path;

/// Runs `duofm demo`.
pub fn demo(
    out_dir: &Path,
    level: u32,
    model: Option<&Path>,
    refine: Refinement,
) -> Result<(), String> {
    std::fs::create_dir_all(out_dir)
        .map_err(|e| format!("cannot create {}: {e}", out_dir.display()))?;
    let (a, b) = demo_pair(level);
    let (pa, pb) = (out_dir.join("demo_a.off"), out_dir.join("demo_b.off"));
    for (m, p) in [(&a, &pa), (&b, &pb)] {
        std::fs::write(p, write_off(m))
            .map_err(|e| format!("cannot write {}: {e}", p.display()))?;
    }
    let map = out_dir.join("map.txt");
    let colored = out_dir.join("demo_b_colored.ply");
    match_meshes(
        &pa,
        &pb,
        &map,
        &MatchOptions {
            model,
            color_out: Some(&colored),
            refine,
            adapt: None,
            json: false,
            working: duofm::multires::WORKING_VERTICES,
        },
    )?;
    let t12: Vec<usize> = std::fs::read_to_string(&map)
        .map_err(|e| e.to_string())?
        .lines()
        .map(|l| l.trim().parse::<usize>().map_err(|e| e.to_string()))
        .collect::<Result<_, _>>()?;
    // Score on the unit-area target (the pair is clean, so file and mesh indices agree).
    let (mut bt, _) = clean(&b).map_err(|e| e.to_string())?;
    normalize_unit_area(&mut bt).map_err(|e| e.to_string())?;
    let faces: Vec<[usize; 3]> = bt
        .faces()
        .iter()
        .map(|f| [f[0] as usize, f[1] as usize, f[2] as usize])
        .collect();
    let g = EdgeGraph::new(bt.vertices(), &faces).map_err(|e| e.to_string())?;
    let n = bt.n_vertices();
    let mut dm = vec![0.0f32; n * n];
    geodesic_matrix(&mut dm, &g, &(0..n).collect::<Vec<_>>()).map_err(|e| e.to_string())?;
    let id: Vec<usize> = (0..n).collect();
    let mut errs = vec![0.0; n];
    let mean = geodesic_errors(
        &mut errs,
        &t12,
        &id,
        &id,
        &mut DistanceMatrix::new(&dm, n).map_err(|e| e.to_string())?,
        1.0,
    )
    .map_err(|e| e.to_string())?;
    println!(
        "default pair ({n} vertices): mean geodesic error ×100 = {:.2} against the identity ground truth; files in {}",
        100.0 * mean,
        out_dir.display()
    );
    Ok(())
}
