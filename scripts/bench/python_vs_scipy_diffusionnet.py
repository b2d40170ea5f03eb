#!/usr/bin/env python3
"""duofm's Python package against SciPy's `eigsh` and DiffusionNet's `compute_operators`,
side by side in one Python process, on FAUST_r test shapes (5 000 vertices).

For each shape, the best of REPEAT (5) runs of:
  duofm.spectrum(V, F, k=128, kq=20)    the whole precomputation (operators, 128 real and
                                         20 complex eigenpairs), as `duofm spectrum`
  duofm.spectrum(V, F, k=128, kq=0)     the operators and the same 128 real pairs as eigsh
  duofm.compute_operators(V, F, 128)     the DiffusionNet drop-in
  scipy eigsh                            the 128 smallest of (L + 1e-8 I, M), sigma = 1e-8
                                         (DiffusionNet's call), on duofm's L and mass
  DiffusionNet compute_operators         from a checkout of nmwsharp/diffusion-net given on
                                         the command line (nothing of it is copied here),
                                         float64 torch tensors in

Usage:  python3 scripts/bench/python_vs_scipy_diffusionnet.py DIFFUSION_NET_CHECKOUT [DATA_DIR]
Needs:  the duofm package (pip install ./python), numpy scipy torch potpourri3d
        robust_laplacian scikit-learn
"""
import os
import platform
import sys
import time

import numpy as np
import scipy.sparse
import scipy.sparse.linalg
import torch

import duofm

SHAPES = ["tr_reg_080", "tr_reg_085", "tr_reg_090", "tr_reg_095", "tr_reg_099"]
REPEAT = 5


def best(f):
    t = []
    for _ in range(REPEAT):
        t0 = time.perf_counter()
        f()
        t.append(time.perf_counter() - t0)
    return min(t)


def main():
    sys.path.insert(0, os.path.join(sys.argv[1], "src"))
    from diffusion_net.geometry import compute_operators as dn_compute_operators

    here = os.path.dirname(os.path.abspath(__file__))
    data = sys.argv[2] if len(sys.argv) > 2 else os.path.join(here, "..", "..", "..", "shared", "data")
    print(f"# {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"Python {platform.python_version()}, numpy {np.__version__}, "
          f"scipy {scipy.__version__}, torch {torch.__version__}")
    print("| shape | duofm.spectrum (s) | duofm.spectrum, kq=0 (s) | duofm.compute_operators (s) "
          "| SciPy eigsh (s) | DiffusionNet compute_operators (s) | eigsh / spectrum "
          "| eigsh / spectrum kq=0 | DiffusionNet / drop-in |")
    print("|---|---|---|---|---|---|---|---|---|")
    r1, r0, r2 = [], [], []
    for name in SHAPES:
        v, f = duofm.read_mesh(os.path.join(data, "FAUST_r", "shapes_test", name + ".off"))
        n = v.shape[0]
        t_spec = best(lambda: duofm.spectrum(v, f, k=128, kq=20))
        t_spec0 = best(lambda: duofm.spectrum(v, f, k=128, kq=0))
        t_drop = best(lambda: duofm.compute_operators(v, f, 128))
        o = duofm.operators(v, f, normalize=False)
        a = (o["L"] + 1e-8 * scipy.sparse.identity(n)).tocsc()
        m = scipy.sparse.diags(o["mass"])
        t_eigsh = best(lambda: scipy.sparse.linalg.eigsh(a, k=128, M=m, sigma=1e-8))
        vt, ft = torch.tensor(v), torch.tensor(f)
        t_dn = best(lambda: dn_compute_operators(vt, ft, 128))
        r1.append(t_eigsh / t_spec)
        r0.append(t_eigsh / t_spec0)
        r2.append(t_dn / t_drop)
        print(f"| {name} ({n}) | {t_spec:.3f} | {t_spec0:.3f} | {t_drop:.3f} | {t_eigsh:.3f} "
              f"| {t_dn:.3f} | {r1[-1]:.2f}× | {r0[-1]:.2f}× | {r2[-1]:.2f}× |")
    print(f"\nratios: eigsh / duofm.spectrum {min(r1):.2f}–{max(r1):.2f}× (kq=0: "
          f"{min(r0):.2f}–{max(r0):.2f}×), DiffusionNet / duofm.compute_operators "
          f"{min(r2):.2f}–{max(r2):.2f}×")


if __name__ == "__main__":
    main()
