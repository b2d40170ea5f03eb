#!/usr/bin/env python3
"""Scores maps between subdivided (or full-resolution) meshes against ground truth given on
the original vertices, as `duofm eval` scores the originals.

Usage:
  python3 scripts/eval/score_fine_maps.py vts ORIG_B.off FINE_B.off MAP.txt A.vts B.vts
  python3 scripts/eval/score_fine_maps.py identity B.off MAP.txt [STRIDE]

`vts`: the map (one FINE_B vertex per line, for every vertex of the fine source) is read at the
template points `A.vts` (1-based original source vertices, which keep their indices in the
fine source) and compared with `B.vts` on the target. The error of a template point is the
exact Dijkstra distance on ORIG_B's edge graph from the true vertex to the image, over
sqrt(area of ORIG_B), ×100: `duofm eval`'s metric. An image that is not an original vertex
(FINE_B appends new vertices after the original ones) is reached through the nearer of its
three nearest original vertices plus the straight segment to it.

`identity`: source and target share their vertices (TOSCA_hires_pair); every STRIDE-th vertex
(default 10) is a template point, with the Dijkstra distance on B's own edge graph.

Prints `mean worst n` (×100). Needs numpy and scipy.
"""
import sys

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import cKDTree


def read_off(path):
    tok = open(path).read().split()
    nv, nf = int(tok[1]), int(tok[2])
    v = np.array(tok[4:4 + 3 * nv], dtype=float).reshape(nv, 3)
    f = np.array(tok[4 + 3 * nv:4 + 3 * nv + 4 * nf], dtype=np.int64).reshape(nf, 4)[:, 1:]
    return v, f


def graph(v, f):
    e = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    e = np.unique(np.sort(e, axis=1), axis=0)
    w = np.linalg.norm(v[e[:, 0]] - v[e[:, 1]], axis=1)
    n = len(v)
    return coo_matrix((np.r_[w, w], (np.r_[e[:, 0], e[:, 1]], np.r_[e[:, 1], e[:, 0]])), shape=(n, n)).tocsr()


def area(v, f):
    return 0.5 * np.linalg.norm(np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]]), axis=1).sum()


def read_ints(path):
    return np.array([int(l) for l in open(path) if l.strip()], dtype=np.int64)


def score(v, f, truth, image_dist):
    g = graph(v, f)
    sources, inv = np.unique(truth, return_inverse=True)
    d = dijkstra(g, indices=sources)
    err = image_dist(d, inv) / np.sqrt(area(v, f))
    print(f"{100 * err.mean():.4f} {100 * err.max():.4f} {len(err)}")


def main(a):
    if a[0] == "vts":
        vb, fb = read_off(a[1])
        vfine, _ = read_off(a[2])
        m = read_ints(a[3])
        vts1, vts2 = read_ints(a[4]) - 1, read_ints(a[5]) - 1
        img = m[vts1]
        n0 = len(vb)
        near_d, near_i = cKDTree(vb).query(vfine[img], k=3)

        def image_dist(d, inv):
            rows = d[inv]
            direct = rows[np.arange(len(img)), np.minimum(img, n0 - 1)]
            via = (rows[np.arange(len(img))[:, None], near_i] + near_d).min(axis=1)
            return np.where(img < n0, direct, via)

        score(vb, fb, vts2, image_dist)
    else:
        vb, fb = read_off(a[1])
        m = read_ints(a[2])
        stride = int(a[3]) if len(a) > 3 else 10
        pts = np.arange(0, len(vb), stride)
        score(vb, fb, pts, lambda d, inv: d[inv, m[pts]])


if __name__ == "__main__":
    main(sys.argv[1:])
