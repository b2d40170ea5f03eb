#!/usr/bin/env python3
"""pyFM's ZoomOut as the reference for `duofm_kernel::correspondence::zoomout`.

Reads the two generated shapes of tests/fixtures/nn/ (`shape_a.npz`: `duofm demo-mesh
--level 3`, 642 vertices; `shape_b.npz`: a smooth non-rigid deformation of it with the same
vertex order, so the true map is the identity), spoils the identity map (a quarter of the
source vertices sent to random target vertices, seeded), refines it with pyFM's
`zoomout_refine` and writes tests/fixtures/zoomout/reference.npz:

  t_init   (642,) int64   the spoiled map A → B (target vertex per source vertex)
  t_ref    (642,) int64   pyFM's refined map A → B
  k        (3,)   int64   k_init, k_final, step (duofm's `zoomout` arguments)

pyFM refines a map from its shape 2 to its shape 1 (`p2p_21`), so it runs with its shape 1
= B and shape 2 = A: `FM = p2p_to_FM(t_init, Φ_B[:, :k_init], Φ_A[:, :k_init], A2=M_A)`,
then `zoomout_refine(FM, Φ_B, Φ_A, nit, step, A2=M_A, return_p2p=True)` with the default
conversion (`FM_to_p2p(use_adj=False)`); its returned `p2p_21` is the map A → B.

Usage:  /work/pyref/bin/python scripts/reference/make_zoomout_fixture.py
Needs:  numpy scipy pyfmaps (PyPI; pyFM 1.x)
"""
import os

import numpy as np
import scipy.sparse as sp
from pyFM.refine.zoomout import zoomout_refine
from pyFM.spectral import p2p_to_FM

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
K_INIT, K_FINAL, STEP = 10, 40, 3


def main():
    a = np.load(os.path.join(ROOT, "tests", "fixtures", "nn", "shape_a.npz"))
    b = np.load(os.path.join(ROOT, "tests", "fixtures", "nn", "shape_b.npz"))
    pa, pb, ma = a["evecs"], b["evecs"], a["mass"]
    n = pa.shape[0]
    assert pb.shape[0] == n
    rng = np.random.default_rng(7)
    t_init = np.arange(n)
    bad = rng.choice(n, n // 4, replace=False)
    t_init[bad] = rng.integers(0, n, len(bad))
    a2 = sp.diags(ma)
    fm = p2p_to_FM(t_init, pb[:, :K_INIT], pa[:, :K_INIT], A2=a2)
    nit = (K_FINAL - K_INIT) // STEP
    assert K_INIT + nit * STEP == K_FINAL
    _, t_ref = zoomout_refine(fm, pb, pa, nit=nit, step=STEP, A2=a2, return_p2p=True)
    t_ref = np.asarray(t_ref, dtype=np.int64)
    print("identity share: init %.3f, refined %.3f" % ((t_init == np.arange(n)).mean(),
                                                       (t_ref == np.arange(n)).mean()))
    out = os.path.join(ROOT, "tests", "fixtures", "zoomout")
    os.makedirs(out, exist_ok=True)
    np.savez(os.path.join(out, "reference.npz"), t_init=t_init.astype(np.int64), t_ref=t_ref,
             k=np.array([K_INIT, K_FINAL, STEP], dtype=np.int64))


if __name__ == "__main__":
    main()
