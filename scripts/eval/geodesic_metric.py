#!/usr/bin/env python3
"""How much the evaluation's geodesic distance (exact Dijkstra on the edge graph, as the
issue and ULRSSM prescribe) overstates the polyhedral geodesic distance the original
MATLAB evaluation measured (`geodesics_to_all`), on real maps of the shipped model.

For a sample of FAUST_r test pairs it runs `duofm match A B` and scores the map twice on
the unit-area target: the mean over the `.vts` template points of (a) the Dijkstra
distance between matched and true vertex (what `duofm eval` reports) and (b) the length of
the shortest path on the surface (potpourri3d's edge-flip geodesic, exact polyhedral
geodesics). Prints both ×100 per pair and their ratio.

Usage:  python3 scripts/eval/geodesic_metric.py [--pairs N] [--model M]
Needs:  numpy scipy potpourri3d; a release build (`cargo build --release`)
"""
import os
import subprocess
import sys
import tempfile

import numpy as np
import potpourri3d as pp3d
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
DUOFM = os.path.join(ROOT, "target", "release", "duofm")


def read_off(path):
    with open(path) as f:
        tok = f.read().split()
    assert tok[0] == "OFF"
    nv, nf = int(tok[1]), int(tok[2])
    v = np.array(tok[4:4 + 3 * nv], dtype=float).reshape(nv, 3)
    f = np.array(tok[4 + 3 * nv:4 + 3 * nv + 4 * nf], dtype=int).reshape(nf, 4)[:, 1:]
    return v, f


def unit_area(v, f):
    a = 0.5 * np.linalg.norm(np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]]), axis=1).sum()
    return v / np.sqrt(a)


def main():
    npairs = 8
    if "--pairs" in sys.argv:
        npairs = int(sys.argv[sys.argv.index("--pairs") + 1])
    model = []
    if "--model" in sys.argv:
        model = ["--model", sys.argv[sys.argv.index("--model") + 1]]
    data = os.environ.get("DUOFM_DATA", os.path.join(ROOT, "..", "shared", "data"))
    shapes = os.path.join(data, "FAUST_r", "shapes_test")
    corres = os.path.join(data, "FAUST_r", "corres")
    names = ["tr_reg_%03d" % i for i in range(80, 100)]
    pairs = [(a, b) for a in names for b in names if a != b]
    pick = [pairs[i] for i in np.linspace(0, len(pairs) - 1, npairs).astype(int)]
    tmp = tempfile.mkdtemp()
    tot_d, tot_g = [], []
    print("| pair | Dijkstra ×100 (duofm eval's metric) | surface geodesic ×100 | ratio |")
    print("|---|---|---|---|")
    for a, b in pick:
        out = os.path.join(tmp, "map.txt")
        subprocess.run([DUOFM, "match", os.path.join(shapes, a + ".off"),
                        os.path.join(shapes, b + ".off"), "--out", out] + model,
                       check=True, stderr=subprocess.DEVNULL)
        m = np.loadtxt(out, dtype=int)
        v, f = read_off(os.path.join(shapes, b + ".off"))
        v = unit_area(v, f)
        va = np.loadtxt(os.path.join(corres, a + ".vts"), dtype=int) - 1
        vb = np.loadtxt(os.path.join(corres, b + ".vts"), dtype=int) - 1
        true, got = vb, m[va]
        # Dijkstra on the edge graph.
        e = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
        # Each interior edge appears in two triangles: keep it once (a sparse matrix
        # built with duplicates would sum their weights).
        e = np.unique(np.sort(e, axis=1), axis=0)
        w = np.linalg.norm(v[e[:, 0]] - v[e[:, 1]], axis=1)
        g = coo_matrix((np.concatenate([w, w]), (np.concatenate([e[:, 0], e[:, 1]]),
                        np.concatenate([e[:, 1], e[:, 0]]))), shape=(len(v), len(v))).tocsr()
        src = np.unique(true)
        dist = dijkstra(g, indices=src)
        row = {s: i for i, s in enumerate(src)}
        dd = np.array([dist[row[t], q] for t, q in zip(true, got)])
        # Shortest paths on the surface.
        solver = pp3d.EdgeFlipGeodesicSolver(v, f)
        cache = {}
        gg = np.zeros(len(true))
        for k, (t, q) in enumerate(zip(true, got)):
            if t == q:
                continue
            key = (min(t, q), max(t, q))
            if key not in cache:
                p = solver.find_geodesic_path(int(t), int(q))
                cache[key] = np.linalg.norm(np.diff(p, axis=0), axis=1).sum()
            gg[k] = cache[key]
        tot_d.append(dd.mean())
        tot_g.append(gg.mean())
        print("| %s → %s | %.3f | %.3f | %.3f |" % (a, b, 100 * dd.mean(), 100 * gg.mean(),
                                                   dd.mean() / gg.mean()))
    d, s = 100 * np.mean(tot_d), 100 * np.mean(tot_g)
    print("| **mean of %d pairs** | **%.3f** | **%.3f** | **%.3f** |" % (len(pick), d, s, d / s))


if __name__ == "__main__":
    main()
