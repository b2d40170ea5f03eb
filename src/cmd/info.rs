//! `duofm info MESH [--json]`.

use duofm::load::load;
use duofm_kernel::mesh::Topology;
use serde_json::{json, Value};
use std::path::Path;

fn topo_json(t: &Topology) -> Value {
    json!({
        "unreferenced_vertices": t.unreferenced_vertices,
        "edges": t.edges,
        "boundary_edges": t.boundary_edges,
        "boundary_loops": t.boundary_loops,
        "nonmanifold_edges": t.nonmanifold_edges,
        "components": t.components,
        "euler": t.euler,
        "area": t.area,
    })
}

/// Prints the mesh report. Top-level topology fields describe the mesh as read
/// (triangulated, unreferenced vertices excluded from the counts); `cleaned` describes
/// the mesh the operators see.
pub fn info(path: &Path, as_json: bool) -> Result<(), String> {
    let l = load(path, false)?;
    let m = &l.read.mesh;
    let raw = &l.raw_topology;
    let mut v = json!({
        "file": path.display().to_string(),
        "vertices": m.n_vertices(),
        "faces": m.n_faces(),
        "source_faces": l.read.source_faces,
        "polygons_triangulated": l.read.polygons,
        "has_colors": l.read.colors.is_some(),
    });
    let obj = v.as_object_mut().expect("object");
    if let Value::Object(t) = topo_json(raw) {
        obj.extend(t);
    }
    obj.insert(
        "cleanup".into(),
        json!({
            "removed_degenerate_faces": l.report.removed_degenerate_faces,
            "removed_duplicate_faces": l.report.removed_duplicate_faces,
            "removed_unreferenced_vertices": l.report.removed_unreferenced_vertices,
            "changed": !l.report.is_noop(),
        }),
    );
    let mut cleaned = topo_json(&l.topology);
    cleaned["vertices"] = json!(l.mesh.n_vertices());
    cleaned["faces"] = json!(l.mesh.n_faces());
    obj.insert("cleaned".into(), cleaned);
    if as_json {
        println!(
            "{}",
            serde_json::to_string_pretty(&v).map_err(|e| e.to_string())?
        );
    } else {
        println!("{}", path.display());
        println!(
            "  as read : {} vertices, {} triangles ({} faces in file, {} polygons triangulated)",
            m.n_vertices(),
            m.n_faces(),
            l.read.source_faces,
            l.read.polygons
        );
        println!(
            "  topology: {} edges, {} boundary edges in {} loops, {} non-manifold edges, {} components, Euler {}, area {:.6}",
            raw.edges, raw.boundary_edges, raw.boundary_loops, raw.nonmanifold_edges, raw.components, raw.euler, raw.area
        );
        let r = &l.report;
        if r.is_noop() {
            println!("  clean-up: nothing to change");
        } else {
            println!(
                "  clean-up: removed {} degenerate and {} duplicate faces, {} unreferenced vertices -> {} vertices, {} triangles",
                r.removed_degenerate_faces,
                r.removed_duplicate_faces,
                r.removed_unreferenced_vertices,
                l.mesh.n_vertices(),
                l.mesh.n_faces()
            );
        }
    }
    Ok(())
}
