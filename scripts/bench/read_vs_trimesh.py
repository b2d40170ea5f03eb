#!/usr/bin/env python3
"""Mesh file reading: duofm's readers (through the Python package, `duofm.read_mesh`) against
trimesh's (`trimesh.load(path, process=False)`), side by side in one process, on one large
mesh written in each format.

The mesh (an OFF given on the command line, e.g. a subdivided FAUST_r shape from
scripts/bench/subdivide.py) is written by trimesh as binary PLY, binary STL, OBJ and OFF into
a temporary folder; each reader then reads each file REPEAT times and the best time counts.
Both return NumPy vertex and face arrays. The STL is a triangle soup (three vertices per
triangle), as the format stores it; duofm welds it into shared vertices, trimesh with
`process=False` keeps the soup.

Usage:  python3 scripts/bench/read_vs_trimesh.py MESH.off
Needs:  the duofm package (pip install ./python), trimesh, numpy
"""
import os
import sys
import tempfile
import time

import numpy as np
import trimesh

import duofm

REPEAT = 3


def best(f):
    t = []
    for _ in range(REPEAT):
        t0 = time.perf_counter()
        out = f()
        t.append(time.perf_counter() - t0)
    return min(t), out


def main():
    v, f = duofm.read_mesh(sys.argv[1])
    mesh = trimesh.Trimesh(vertices=v, faces=f, process=False)
    print(f"# {len(v)} vertices, {len(f)} triangles; trimesh {trimesh.__version__}, numpy {np.__version__}")
    print("| format | file size | duofm.read_mesh | trimesh.load | duofm MB/s | trimesh / duofm (time) |")
    print("|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as d:
        for ext, kw in (("ply", {"encoding": "binary"}), ("stl", {}), ("obj", {}), ("off", {})):
            path = os.path.join(d, "mesh." + ext)
            mesh.export(path, **kw)
            size = os.path.getsize(path) / 1e6
            t_d, (vd, fd) = best(lambda: duofm.read_mesh(path))
            t_t, m = best(lambda: trimesh.load(path, process=False, force="mesh"))
            assert len(fd) == len(m.faces), (ext, len(fd), len(m.faces))
            print(f"| {ext.upper()} | {size:.0f} MB | {t_d:.3f} s | {t_t:.3f} s | {size / t_d:.0f} "
                  f"| {t_t / t_d:.1f}× |")


if __name__ == "__main__":
    main()
