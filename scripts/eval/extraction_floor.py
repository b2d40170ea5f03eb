#!/usr/bin/env python3
"""The error floor of DUO-FM's test-time map extraction on FAUST_r: the geodesic error of
the vertex map extracted, exactly as `duofm eval` extracts it, from the *ground-truth*
functional map instead of the network's.

DUO-FM's protocol (digest §4e) turns the 50 × 50 map `C` into a vertex map by a nearest
neighbour of `Φ1[x, :50]` among the rows of `Φ2[:, :50] C`; that conversion loses
accuracy by itself, whatever `C` is. Here `C` is the ground-truth map of the digest's
supervised loss, `C_gt = pinv(Φ2[vts2, :50]) Φ1[vts1, :50]` (least squares over the
template points), and the error is measured as `duofm eval` measures it: exact Dijkstra on
the edge graph of the unit-area target, mean over the `.vts` template points, ×100.

With `--eval-json FILE` (the output of `duofm eval --json` on the same pairs) it prints the
model's error beside the floor for every pair and in the mean.

Usage:  python3 scripts/eval/extraction_floor.py [--k 50] [--eval-json FILE] [--pairs N]
        (--pairs N: every (380/N)-th ordered pair of the 20 test shapes; default all 380)
Needs:  numpy scipy; a release build (`cargo build --release`) for `duofm spectrum`
"""
import json
import os
import subprocess
import sys
import tempfile

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import cKDTree

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
DUOFM = os.path.join(ROOT, "target", "release", "duofm")


def arg(name, default):
    if name in sys.argv:
        return sys.argv[sys.argv.index(name) + 1]
    return default


def edge_graph(v, f):
    """Symmetric sparse graph of the mesh edges with Euclidean lengths (each edge once)."""
    e = np.vstack([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    e = np.unique(np.sort(e, axis=1), axis=0)
    w = np.linalg.norm(v[e[:, 0]] - v[e[:, 1]], axis=1)
    n = len(v)
    return coo_matrix((np.r_[w, w], (np.r_[e[:, 0], e[:, 1]], np.r_[e[:, 1], e[:, 0]])),
                      shape=(n, n)).tocsr()


def main():
    k = int(arg("--k", "50"))
    npairs = int(arg("--pairs", "380"))
    model = {}
    ej = arg("--eval-json", None)
    if ej:
        for p in json.load(open(ej))["pairs"]:
            model[(p["source"], p["target"])] = p["error_x100"]
    data = os.environ.get("DUOFM_DATA", os.path.join(ROOT, "..", "shared", "data"))
    shapes = os.path.join(data, "FAUST_r", "shapes_test")
    corres = os.path.join(data, "FAUST_r", "corres")
    names = ["tr_reg_%03d" % i for i in range(80, 100)]
    pairs = [(a, b) for a in names for b in names if a != b]
    pick = set(pairs[i] for i in np.linspace(0, len(pairs) - 1, npairs).astype(int))
    tmp = tempfile.mkdtemp()
    sh = {}
    for nm in names:
        out = os.path.join(tmp, nm + ".npz")
        subprocess.run([DUOFM, "spectrum", os.path.join(shapes, nm + ".off"), "--out", out],
                       check=True, capture_output=True)
        z = np.load(out)
        vm = z["vertex_map"]
        # The FAUST_r meshes need no clean-up: the precomputation keeps the file's vertices.
        assert len(vm) == len(z["vertices"]) and (vm == np.arange(len(vm))).all(), nm
        vts = np.loadtxt(os.path.join(corres, nm + ".vts"), dtype=int) - 1
        sh[nm] = dict(v=z["vertices"], f=z["faces"], phi=z["evecs"][:, :k], vts=vts)
    rows = []
    print("| source | target | floor: ground-truth C ×100 | model ×100 |")
    print("|---|---|---|---|")
    for tgt in names:
        s2 = sh[tgt]
        # The precomputation's vertices are centred and scaled to unit area.
        src = np.unique(s2["vts"])
        dist = dijkstra(edge_graph(s2["v"], s2["f"]), indices=src)
        row = np.full(len(s2["v"]), -1)
        row[src] = np.arange(len(src))
        for s in names:
            if s == tgt or (s, tgt) not in pick:
                continue
            s1 = sh[s]
            c, *_ = np.linalg.lstsq(s2["phi"][s2["vts"]], s1["phi"][s1["vts"]], rcond=None)
            t12 = cKDTree(s2["phi"] @ c).query(s1["phi"])[1]
            err = 100 * dist[row[s2["vts"]], t12[s1["vts"]]].mean()
            m = model.get((s, tgt))
            rows.append((err, m))
            print("| %s | %s | %.3f | %s |" % (s, tgt, err, "%.3f" % m if m is not None else "-"))
            sys.stdout.flush()
    fl = np.array([r[0] for r in rows])
    print("mean over %d pairs: floor %.3f" % (len(rows), fl.mean()), end="")
    if model:
        mo = np.array([r[1] for r in rows])
        print(", model %.3f; the model is within 0.1 of the floor on %d pairs, below it on %d"
              % (mo.mean(), (mo < fl + 0.1).sum(), (mo < fl).sum()))
    else:
        print()


if __name__ == "__main__":
    main()
