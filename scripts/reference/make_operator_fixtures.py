#!/usr/bin/env python3
"""Reference values for duofm's mesh operators, from the Python ecosystem.

Writes one uncompressed .npz per mesh into tests/fixtures/operators/ (read by
tests/operators_parity.rs). References:
  * potpourri3d.cotan_laplacian(V, F, denom_eps=1e-10) and potpourri3d.vertex_areas,
    exactly as DiffusionNet calls them;
  * libigl massmatrix(V, F, MASSMATRIX_TYPE_VORONOI) for the Voronoi mass;
  * potpourri3d.MeshVectorHeatSolver(V, F, use_intrinsic_delaunay=False)
    .get_connection_laplacian() (geometry-central's vertexConnectionLaplacian) for the
    connection Laplacian: its generalized spectrum with the Voronoi mass (dense eigh on
    small meshes, eigsh k=20 on larger ones), plus frame-independent (gauge-invariant)
    quantities: the diagonal, |L_ij| and the per-face holonomy arg(-L_ij L_jk L_ki);
  * a NumPy transcription of DiffusionNet's geometry.py (normals, frames, build_grad) for
    gradX/gradY.
To keep fixtures small, values are stored on a subset of rows ("rows": all rows when
n <= 2000, else every 10th) and faces ("faces_sel": every 10th face, or all when small).

Probe vectors (recomputed identically in Rust):
  p1_i = x_i + 2 y_i^2 - 3 x_i z_i + 0.5
  p2_i = ((i * 2654435761) mod 2^32) / 2^32 - 0.5

Usage:  python3 scripts/reference/make_operator_fixtures.py [DATA_DIR]
Needs:  pip install numpy scipy potpourri3d libigl
"""
import os
import sys

import igl
import numpy as np
import potpourri3d as pp3d
import scipy.linalg
import scipy.sparse
import scipy.sparse.linalg

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", ".."))
OUT = os.path.join(ROOT, "tests", "fixtures", "operators")

# (fixture name, path under the data dir, compute the vector-heat reference?)
MESHES = [
    ("faust_tr_reg_000", "FAUST_r/shapes_train/tr_reg_000.off", True),
    ("tosca_cat0", "TOSCA_r/off/cat0.off", True),
    ("pyfm_lion", "pyFM_examples/lion-00.off", True),
    ("knight", "robustness/libigl_tutorial/decimated-knight.off", True),
    ("camelhead", "robustness/libigl_tutorial/camelhead.off", True),
    ("hemisphere", "robustness/libigl_tests/hemisphere.obj", True),
    ("tinytorus", "robustness/libigl_tests/TinyTorus.obj", True),
    ("beetle", "robustness/common3d/beetle.obj", False),  # non-manifold: no VHM
]


def probes(V):
    n = V.shape[0]
    p1 = V[:, 0] + 2 * V[:, 1] ** 2 - 3 * V[:, 0] * V[:, 2] + 0.5
    i = np.arange(n, dtype=np.uint64)
    p2 = ((i * np.uint64(2654435761)) % np.uint64(2**32)).astype(np.float64) / 2.0**32 - 0.5
    return np.stack([p1, p2], axis=1)


# ---- DiffusionNet geometry.py, transcribed to NumPy (float64) ----
def dn_normalize(x, eps=1e-6):
    return x / (np.linalg.norm(x, axis=-1, keepdims=True) + eps)


def dn_vertex_normals(V, F):
    raw = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    fn = dn_normalize(raw)
    vn = np.zeros_like(V)
    for c in range(3):
        np.add.at(vn, F[:, c], fn)
    return vn / np.linalg.norm(vn, axis=-1, keepdims=True)


def dn_frames(V, F):
    n = dn_vertex_normals(V, F)
    c1 = np.array([1.0, 0.0, 0.0])
    c2 = np.array([0.0, 1.0, 0.0])
    use1 = np.abs(n @ c1) < 0.9
    X = np.where(use1[:, None], c1[None, :], c2[None, :])
    X = X - n * np.sum(X * n, axis=-1, keepdims=True)
    X = dn_normalize(X)
    Y = np.cross(n, X)
    return np.stack([X, Y, n], axis=1)


def dn_grad(V, frames, L):
    coo = L.tocoo()
    rows, cols = coo.row, coo.col
    N = V.shape[0]
    out = [[] for _ in range(N)]
    for e in range(len(rows)):
        if rows[e] != cols[e]:
            out[rows[e]].append(cols[e])
    R, C, D = [], [], []
    for i in range(N):
        nb = out[i]
        E = np.array([[np.dot(V[j] - V[i], frames[i, 0]), np.dot(V[j] - V[i], frames[i, 1])] for j in nb])
        rhs = np.zeros((len(nb), len(nb) + 1))
        rhs[:, 0] = -1.0
        rhs[np.arange(len(nb)), np.arange(len(nb)) + 1] = 1.0
        inv = np.linalg.inv(E.T @ E + 1e-5 * np.identity(2)) @ E.T
        sol = inv @ rhs
        coef = sol[0, :] + 1j * sol[1, :]
        for k, g in enumerate([i] + nb):
            R.append(i)
            C.append(g)
            D.append(coef[k])
    G = scipy.sparse.coo_matrix((D, (R, C)), shape=(N, N)).tocsr()
    return G.real, G.imag


def main():
    data = sys.argv[1] if len(sys.argv) > 1 else os.environ.get("DUOFM_DATA", os.path.join(ROOT, "..", "shared", "data"))
    os.makedirs(OUT, exist_ok=True)
    for name, rel, vhm in MESHES:
        V, F = pp3d.read_mesh(os.path.join(data, rel))
        V = np.asarray(V, dtype=np.float64)
        F = np.asarray(F, dtype=np.int64)
        n, nf = V.shape[0], F.shape[0]
        rows = np.arange(n) if n <= 2000 else np.arange(0, n, 10)
        fsel = np.arange(nf) if nf <= 4000 else np.arange(0, nf, 10)
        P = probes(V)
        L = pp3d.cotan_laplacian(V, F, denom_eps=1e-10).tocsr()
        areas = pp3d.vertex_areas(V, F)
        Mv = igl.massmatrix(V, F, igl.MASSMATRIX_TYPE_VORONOI).diagonal()
        frames = dn_frames(V, F)
        gX, gY = dn_grad(V, frames, L)
        out = dict(
            n_vertices=np.array([n]), n_faces=np.array([nf]), vertex_sum=V.sum(axis=0),
            rows=rows.astype(np.int64), faces_sel=fsel.astype(np.int64),
            L_diag=L.diagonal()[rows], L_probe=(L @ P)[rows], areas=areas[rows],
            mass_voronoi=Mv[rows], frames=frames[rows],
            gradX_probe=(gX @ P)[rows], gradY_probe=(gY @ P)[rows],
        )
        if vhm:
            solver = pp3d.MeshVectorHeatSolver(V, F, use_intrinsic_delaunay=False)
            Lc = scipy.sparse.csr_matrix(solver.get_connection_laplacian())
            herm = abs(Lc - Lc.getH()).max()
            assert herm < 1e-12, herm
            fa = F[fsel]
            lij = np.asarray(Lc[fa[:, 0], fa[:, 1]]).ravel()
            ljk = np.asarray(Lc[fa[:, 1], fa[:, 2]]).ravel()
            lki = np.asarray(Lc[fa[:, 2], fa[:, 0]]).ravel()
            out.update(
                Lconn_diag=Lc.diagonal().real[rows],
                Lconn_face_abs=np.stack([abs(lij), abs(ljk), abs(lki)], axis=1),
                Lconn_face_holonomy=np.angle(-lij * ljk * lki),
            )
            if n <= 600:
                w = scipy.linalg.eigh(Lc.toarray(), np.diag(Mv), eigvals_only=True)
                out["Lconn_evals_voronoi"] = w[: min(40, n)]
            else:
                w = scipy.sparse.linalg.eigsh(Lc, k=20, M=scipy.sparse.diags(Mv), sigma=-1e-6, which="LM", return_eigenvectors=False)
                out["Lconn_evals_voronoi"] = np.sort(w.real)
        np.savez(os.path.join(OUT, name + ".npz"), **out)
        size = os.path.getsize(os.path.join(OUT, name + ".npz"))
        print(f"{name}: n={n} f={nf} -> {size/1024:.0f} KiB", flush=True)


if __name__ == "__main__":
    main()
