#!/usr/bin/env python3
"""Checks that a `duofm operators` .npz is readable by NumPy/SciPy and self-consistent.

Usage: python3 scripts/check_npz.py FILE.npz [FILE.npz ...]
Exits non-zero (with a message) on the first problem.
"""
import sys

import numpy as np
import scipy.sparse as sp


def csr(z, name):
    shape = tuple(int(x) for x in z[name + "_shape"])
    return sp.csr_matrix((z[name + "_data"], z[name + "_indices"], z[name + "_indptr"]), shape=shape)


def check(path):
    z = np.load(path)
    n = z["vertices"].shape[0]
    assert z["vertices"].shape == (n, 3) and z["vertices"].dtype == np.float64
    assert z["faces"].ndim == 2 and z["faces"].shape[1] == 3 and z["faces"].dtype == np.int64
    assert z["faces"].min() >= 0 and z["faces"].max() < n
    assert z["mass"].shape == (n,) and z["mass_voronoi"].shape == (n,)
    assert z["frames"].shape == (n, 3, 3)
    L = csr(z, "L")
    assert L.shape == (n, n) and abs(L - L.T).max() == 0.0, "L symmetric"
    assert abs(L @ np.ones(n)).max() <= 1e-10 * abs(L).max(), "L·1 = 0"
    for g in ("gradX", "gradY"):
        G = csr(z, g)
        assert abs(G @ np.ones(n)).max() <= 1e-8 * abs(G).max(), g + "·1 = 0"
    Lc = csr(z, "Lconn")
    assert Lc.dtype == np.complex128
    assert abs(Lc - Lc.getH()).max() <= 1e-14 * abs(Lc).max(), "Lconn Hermitian"
    Gc = csr(z, "gradC")
    assert Gc.dtype == np.complex128 and Gc.shape == (n, n)
    # Frames are orthonormal.
    F = z["frames"]
    eye = np.einsum("nij,nkj->nik", F, F)
    assert abs(eye - np.eye(3)[None]).max() < 1e-5
    extra = ""
    if "evals" in z:
        ev, Phi, m = z["evals"], z["evecs"], z["mass"]
        k = len(ev)
        assert Phi.shape == (n, k) and np.all(np.diff(ev) >= 0) and ev[0] >= 0
        G = Phi.T @ (m[:, None] * Phi)
        assert abs(G - np.eye(k)).max() < 1e-10, "evecs M-orthonormal"
        R = (L + 1e-8 * sp.identity(n)) @ Phi - (m[:, None] * Phi) * ev[None, :]
        floor = 1e-3 * ev.max()
        res = np.linalg.norm(R, axis=0) / (np.linalg.norm(m[:, None] * Phi, axis=0) * np.maximum(ev, floor))
        assert res.max() < 1e-8, f"residual {res.max()}"
        extra += f", {k} eigenpairs (residual {res.max():.1e})"
    if "cevals" in z:
        cv, Psi, mv = z["cevals"], z["cevecs"], z["mass_voronoi"]
        assert Psi.dtype == np.complex128 and Psi.shape == (n, len(cv))
        G = Psi.conj().T @ (mv[:, None] * Psi)
        assert abs(G - np.eye(len(cv))).max() < 1e-10, "cevecs M-orthonormal"
        extra += f", {len(cv)} complex eigenpairs"
    print(f"{path}: ok (n={n}, nnz(L)={L.nnz}, nnz(Lconn)={Lc.nnz}{extra})")


if __name__ == "__main__":
    for p in sys.argv[1:]:
        check(p)
