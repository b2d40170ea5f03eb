#!/usr/bin/env python3
"""Reference spectra from SciPy for duofm's eigensolver, on every closed mesh of the data.

For each mesh: the 128 smallest eigenvalues of DiffusionNet's problem
    scipy.sparse.linalg.eigsh(L + 1e-8 I, k=128, M=diag(mass), sigma=1e-8), clipped at 0,
with L = potpourri3d.cotan_laplacian(V, F, denom_eps=1e-10) and
mass = potpourri3d.vertex_areas(V, F) + 1e-8 * mean, and the 20 smallest of DUO-FM's complex
problem eigsh(Lconn, k=20, M=diag(mass_voronoi), sigma=0) with Lconn from
potpourri3d.MeshVectorHeatSolver(V, F, use_intrinsic_delaunay=False) and libigl's Voronoi
mass. Coordinates are used as stored (no normalisation). One file
tests/fixtures/spectra/spectra.npz holds `NAME__evals`, `NAME__cevals` for every mesh
(NAME = path under the data folder with '/' replaced by '__'), plus the wall time of each
scipy call (`NAME__time_real`, `NAME__time_complex`).

Usage:  python3 scripts/reference/make_spectrum_fixtures.py [DATA_DIR]
"""
import glob
import os
import sys
import time

import igl
import numpy as np
import potpourri3d as pp3d
import scipy.sparse as sp
import scipy.sparse.linalg as sla

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", ".."))


def closed_meshes(data):
    files = sorted(glob.glob(os.path.join(data, "FAUST_r", "shapes_*", "*.off")))
    files += sorted(glob.glob(os.path.join(data, "TOSCA_r", "off", "*.off")))
    files += [os.path.join(data, "pyFM_examples", f) for f in ("cat-00.off", "lion-00.off")]
    files += [os.path.join(data, "robustness", "libigl_tutorial", "armadillo.obj")]
    out = []
    for f in files:
        if os.path.basename(f) == "victoria10.off":  # has a boundary
            continue
        out.append(f)
    return out


def main():
    data = sys.argv[1] if len(sys.argv) > 1 else os.environ.get("DUOFM_DATA", os.path.join(ROOT, "..", "shared", "data"))
    res = {}
    for f in closed_meshes(data):
        name = os.path.relpath(f, data).replace("/", "__").rsplit(".", 1)[0]
        V, F = pp3d.read_mesh(f)
        V = np.asarray(V, dtype=np.float64)
        F = np.asarray(F, dtype=np.int64)
        n = V.shape[0]
        L = pp3d.cotan_laplacian(V, F, denom_eps=1e-10)
        m = pp3d.vertex_areas(V, F)
        m = m + 1e-8 * np.mean(m)
        t = time.time()
        w = sla.eigsh(L + 1e-8 * sp.identity(n), k=128, M=sp.diags(m), sigma=1e-8, return_eigenvectors=False)
        tr = time.time() - t
        res[name + "__evals"] = np.clip(np.sort(w), 0, None)
        res[name + "__time_real"] = np.array([tr])
        Lc = sp.csr_matrix(pp3d.MeshVectorHeatSolver(V, F, use_intrinsic_delaunay=False).get_connection_laplacian())
        mv = igl.massmatrix(V, F, igl.MASSMATRIX_TYPE_VORONOI).diagonal()
        t = time.time()
        wc = sla.eigsh(Lc, k=20, M=sp.diags(mv), sigma=0, which="LM", return_eigenvectors=False)
        tc = time.time() - t
        res[name + "__cevals"] = np.sort(wc.real)
        res[name + "__time_complex"] = np.array([tc])
        print(f"{name}: n={n} real {tr:.2f}s complex {tc:.2f}s", flush=True)
    os.makedirs(os.path.join(ROOT, "tests", "fixtures", "spectra"), exist_ok=True)
    np.savez(os.path.join(ROOT, "tests", "fixtures", "spectra", "spectra.npz"), **res)


if __name__ == "__main__":
    main()
