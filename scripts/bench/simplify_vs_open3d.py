#!/usr/bin/env python3
"""duofm's simplification against Open3D's quadric decimation, side by side.

Usage: python3 scripts/bench/simplify_vs_open3d.py TARGET MESH [MESH ...]

For each mesh: `cargo bench --bench simplify -- MESH TARGET OUT.off` (duofm, its own timer)
and Open3D's `simplify_quadric_decimation` to 2·TARGET triangles (timed here, after the
mesh is loaded), then the same error measure for both outputs: the distance from every input
vertex to the simplified surface (Open3D's RaycastingScene), mean and max, relative to the
input's bounding-box diagonal, and whether the output is still edge-manifold and keeps the
input's Euler characteristic. Needs open3d (open3d-cpu) and numpy; run from the repository
root after `cargo build --release`.
"""
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
import open3d as o3d


def surface_error(verts, mesh):
    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(o3d.t.geometry.TriangleMesh.from_legacy(mesh))
    d = scene.compute_distance(o3d.core.Tensor(verts.astype(np.float32))).numpy()
    return float(d.mean()), float(d.max())


def euler(mesh):
    v = len(mesh.vertices)
    f = np.asarray(mesh.triangles)
    e = np.unique(np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1), axis=0)
    return v - len(e) + len(f)


def main(target, meshes):
    print("| mesh | vertices | duofm time | Open3D time | duofm mean / max error | Open3D mean / max error | duofm manifold, Euler kept | Open3D manifold, Euler kept |")
    print("|---|---|---|---|---|---|---|---|")
    for path in meshes:
        m = o3d.io.read_triangle_mesh(path)
        verts = np.asarray(m.vertices)
        diag = float(np.linalg.norm(verts.max(0) - verts.min(0)))
        with tempfile.TemporaryDirectory() as tmp:
            out = os.path.join(tmp, "ours.off")
            r = subprocess.run(["cargo", "bench", "-q", "--bench", "simplify", "--", path, str(target), out],
                               capture_output=True, text=True, check=True)
            ours = json.loads(r.stdout.strip().splitlines()[-1])
            om = o3d.io.read_triangle_mesh(out)
        t = time.perf_counter()
        ref = m.simplify_quadric_decimation(target_number_of_triangles=2 * target)
        t_ref = time.perf_counter() - t
        e_ours = surface_error(verts, om)
        e_ref = surface_error(verts, ref)
        row = [os.path.basename(path), f"{len(verts)} → {len(om.vertices)} / {len(ref.vertices)}",
               f"{ours['simplify_s']:.2f} s", f"{t_ref:.2f} s",
               f"{e_ours[0] / diag:.2e} / {e_ours[1] / diag:.2e}", f"{e_ref[0] / diag:.2e} / {e_ref[1] / diag:.2e}",
               f"{om.is_edge_manifold()}, {euler(om) == euler(m)}", f"{ref.is_edge_manifold()}, {euler(ref) == euler(m)}"]
        print("| " + " | ".join(row) + " |", flush=True)


if __name__ == "__main__":
    main(int(sys.argv[1]), sys.argv[2:])
