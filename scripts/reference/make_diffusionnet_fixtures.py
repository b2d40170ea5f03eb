#!/usr/bin/env python3
"""Reference arrays of DiffusionNet's own `compute_operators`, for the Python package's
drop-in (`duofm.compute_operators`, checked by python/tests/test_diffusionnet.py).

Runs `diffusion_net.geometry.compute_operators(verts, faces, k_eig=128)` (DiffusionNet,
Sharp et al. 2022, from a checkout of https://github.com/nmwsharp/diffusion-net given on
the command line: nothing of it is copied here) on FAUST_r test shapes with float64 torch
tensors, and writes into python/tests/fixtures/:

  diffusionnet_NAME.npz for two shapes (tr_reg_080, tr_reg_091), in detail:
    massvec (n), evals (k)                 in full
    rows                                   every 50th vertex
    frames[rows] (r × 3 × 3), evecs[rows]  (r × k)
    L, gradX, gradY restricted to `rows`   as CSR pieces NAME_indptr, NAME_indices, NAME_data
  diffusionnet_all.npz for all 20 test shapes (tr_reg_080 … 099), in brief, per shape NAME:
    NAME_evals (k), NAME_mass_sum, NAME_rows (every 100th vertex), NAME_frames[rows],
    NAME_evecs[rows, :16], and the products with the probe p_i = sin(i)
    NAME_Lp, NAME_gxp, NAME_gyp at `rows`

Usage:  python3 scripts/reference/make_diffusionnet_fixtures.py DIFFUSION_NET_CHECKOUT [DATA_DIR]
Needs:  numpy scipy torch potpourri3d robust_laplacian scikit-learn
"""
import os
import sys

import numpy as np
import scipy.sparse  # noqa: F401  (DiffusionNet wants scipy imported before torch)
import torch

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", ".."))
OUT = os.path.join(ROOT, "python", "tests", "fixtures")
SHAPES = ["tr_reg_080", "tr_reg_091"]
ALL = [f"tr_reg_{i:03d}" for i in range(80, 100)]
K_EIG = 128
EVERY = 50


def read_off(path):
    with open(path) as f:
        tokens = f.read().split()
    assert tokens[0] == "OFF"
    nv, nf = int(tokens[1]), int(tokens[2])
    vals = tokens[4:]
    v = np.array(vals[: 3 * nv], dtype=np.float64).reshape(nv, 3)
    rest = np.array(vals[3 * nv :], dtype=np.int64).reshape(nf, 4)
    assert (rest[:, 0] == 3).all()
    return v, rest[:, 1:]


def rows_of(a, rows):
    c = a.coalesce()
    m = scipy.sparse.csr_matrix(
        (c.values().numpy(), (c.indices()[0].numpy(), c.indices()[1].numpy())), shape=tuple(c.shape)
    )
    return m[rows]


def main():
    checkout = sys.argv[1]
    data = sys.argv[2] if len(sys.argv) > 2 else os.path.join(ROOT, "..", "shared", "data")
    sys.path.insert(0, os.path.join(checkout, "src"))
    from diffusion_net.geometry import compute_operators

    os.makedirs(OUT, exist_ok=True)
    for name in SHAPES:
        v, f = read_off(os.path.join(data, "FAUST_r", "shapes_test", name + ".off"))
        frames, mass, L, evals, evecs, gx, gy = compute_operators(
            torch.tensor(v), torch.tensor(f), K_EIG
        )
        rows = np.arange(0, v.shape[0], EVERY)
        arrays = {
            "rows": rows,
            "massvec": mass.numpy(),
            "evals": evals.numpy(),
            "frames": frames.numpy()[rows],
            "evecs": evecs.numpy()[rows],
        }
        for key, m in (("L", L), ("gradX", gx), ("gradY", gy)):
            r = rows_of(m, rows)
            arrays[key + "_indptr"] = r.indptr
            arrays[key + "_indices"] = r.indices
            arrays[key + "_data"] = r.data
        path = os.path.join(OUT, "diffusionnet_" + name + ".npz")
        np.savez_compressed(path, **arrays)
        print(path, os.path.getsize(path), "bytes")
    brief = {}
    for name in ALL:
        v, f = read_off(os.path.join(data, "FAUST_r", "shapes_test", name + ".off"))
        frames, mass, L, evals, evecs, gx, gy = compute_operators(
            torch.tensor(v), torch.tensor(f), K_EIG
        )
        rows = np.arange(0, v.shape[0], 100)
        p = np.sin(np.arange(v.shape[0], dtype=np.float64))
        brief[name + "_evals"] = evals.numpy()
        brief[name + "_mass_sum"] = np.array([mass.numpy().sum()])
        brief[name + "_rows"] = rows
        brief[name + "_frames"] = frames.numpy()[rows]
        brief[name + "_evecs"] = evecs.numpy()[rows, :16]
        for key, m in (("Lp", L), ("gxp", gx), ("gyp", gy)):
            brief[name + "_" + key] = rows_of(m, rows) @ p
    path = os.path.join(OUT, "diffusionnet_all.npz")
    np.savez_compressed(path, **brief)
    print(path, os.path.getsize(path), "bytes")


if __name__ == "__main__":
    main()
