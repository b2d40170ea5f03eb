#!/usr/bin/env python3
"""Side-by-side timing and peak memory: `duofm spectrum` against SciPy's eigsh.

For each mesh, in one run on the same machine:
  * ours:  `duofm spectrum MESH --k 128 --kq 20 --no-normalize` (operators, 128 real and
           20 complex eigenpairs; the per-stage times come from its own report);
  * scipy: `eigsh(L + 1e-8 I, k=128, M=diag(mass), sigma=1e-8)` on the very matrices our
           .npz holds (DiffusionNet's call), in a fresh Python process;
and the peak resident memory of each process (Linux VmHWM, read by the process itself;
the SciPy figure includes the interpreter, NumPy and SciPy, measured separately as
`baseline`).
Meshes: FAUST_r tr_reg_000 (5k), the same subdivided once (20k), the armadillo (43k) and
the armadillo subdivided once (173k). Prints a Markdown table.

Each side runs --repeat times (default 5) on meshes under 50 000 vertices, alternating
ours and SciPy's, and the table gives the median time of each (single runs on this
machine swing by up to 1.5x); the larger meshes run once.

With --pairs=N only the 5k shape runs, N alternating pairs (ours, then SciPy on the
archive just written), and the script prints each pair's ratio and their median, range and
share at 3x or more (single sets of five swing with SciPy's bimodal timing on shared
machines; the issue's criterion is read from this median).

Usage:  python3 scripts/bench/spectrum_vs_scipy.py [--quick] [--repeat=N] [--pairs=N] [DATA_DIR]
        (build first: cargo build --release; --quick skips the two subdivided meshes)
Needs:  numpy scipy
"""
import os
import re
import subprocess
import sys
import tempfile
import time

import numpy as np

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
DUOFM = os.path.join(ROOT, "target", "release", "duofm")

SCIPY_CHILD = r"""
import sys, time, numpy as np, scipy.sparse as sp, scipy.sparse.linalg as sla
z = np.load(sys.argv[1])
if sys.argv[2] == "baseline":
    hwm = [l for l in open("/proc/self/status") if l.startswith("VmHWM:")][0].split()[1]
    print(0.0, int(hwm) / 1024.0); sys.exit(0)
L = sp.csr_matrix((z["L_data"], z["L_indices"], z["L_indptr"]), shape=tuple(z["L_shape"]))
m = z["mass"]; n = L.shape[0]
t = time.time()
w = sla.eigsh(L + 1e-8 * sp.identity(n), k=128, M=sp.diags(m), sigma=1e-8)
dt = time.time() - t
hwm = [l for l in open("/proc/self/status") if l.startswith("VmHWM:")][0].split()[1]
print(dt, int(hwm) / 1024.0)
"""


def read_mesh(path):
    if path.endswith(".obj"):
        V, F = [], []
        for line in open(path):
            p = line.split()
            if not p:
                continue
            if p[0] == "v":
                V.append([float(x) for x in p[1:4]])
            elif p[0] == "f":
                F.append([int(x.split("/")[0]) - 1 for x in p[1:4]])
        return np.array(V), np.array(F)
    toks = open(path).read().split()
    assert toks[0] == "OFF"
    nv, nf = int(toks[1]), int(toks[2])
    V = np.array(toks[4:4 + 3 * nv], dtype=float).reshape(nv, 3)
    F = np.array(toks[4 + 3 * nv:4 + 3 * nv + 4 * nf], dtype=int).reshape(nf, 4)[:, 1:]
    return V, F


def subdivide(V, F):
    """Midpoint (1-to-4) subdivision, new vertices on the flat triangles."""
    E = np.sort(np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1)
    uniq, inv = np.unique(E, axis=0, return_inverse=True)
    inv = inv.ravel()
    mid = len(V) + np.arange(len(uniq))
    Vn = np.vstack([V, 0.5 * (V[uniq[:, 0]] + V[uniq[:, 1]])])
    nf = len(F)
    ab, bc, ca = mid[inv[:nf]], mid[inv[nf:2 * nf]], mid[inv[2 * nf:]]
    a, b, c = F[:, 0], F[:, 1], F[:, 2]
    Fn = np.vstack([np.stack([a, ab, ca], 1), np.stack([b, bc, ab], 1), np.stack([c, ca, bc], 1), np.stack([ab, bc, ca], 1)])
    return Vn, Fn


def write_off(path, V, F):
    with open(path, "w") as f:
        f.write(f"OFF\n{len(V)} {len(F)} 0\n")
        np.savetxt(f, V, fmt="%.17g")
        np.savetxt(f, np.hstack([np.full((len(F), 1), 3), F]), fmt="%d")


def run(cmd):
    t = time.time()
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    out, err = p.communicate()
    if p.returncode != 0:
        raise RuntimeError(f"{cmd} failed: {err}")
    return out, err, time.time() - t


def ours_once(path, npz):
    """One `duofm spectrum` run: (vertices, (total, operators, real, complex, peak MB))."""
    _, err, _ = run([DUOFM, "spectrum", path, "--k", "128", "--kq", "20", "--no-normalize", "--out", npz])
    m = re.search(r"(\d+) vertices.*total ([\d.]+) s: read\+operators ([\d.]+) s, spectrum ([\d.]+) s, connection spectrum ([\d.]+) s, peak memory ([\d.]+) MB", err)
    return int(m.group(1)), tuple(map(float, m.groups()[1:]))


def paired(path, tmp, child, count):
    """`count` alternating pairs on one mesh; prints the per-pair ratios and their summary."""
    npz = os.path.join(tmp, "pair.npz")
    pairs = []
    for i in range(count):
        _, o = ours_once(path, npz)
        out, _, _ = run([sys.executable, child, npz, "eigsh"])
        t = float(out.split()[0])
        pairs.append((o[0], t))
        print(f"pair {i + 1}: ours {o[0]:.3f} s, scipy {t:.3f} s, ratio {t / o[0]:.2f}x", flush=True)
    ratios = sorted(t / o for o, t in pairs)
    med = lambda v: float(np.median(v))
    mo, ms = med([o for o, _ in pairs]), med([t for _, t in pairs])
    at3 = sum(r >= 3.0 for r in ratios)
    print()
    print(f"{count} pairs: ours median {mo:.3f} s ({min(o for o, _ in pairs):.3f}-{max(o for o, _ in pairs):.3f}), "
          f"scipy median {ms:.3f} s ({min(t for _, t in pairs):.3f}-{max(t for _, t in pairs):.3f}); "
          f"per-pair ratio median {med(ratios):.2f}x ({ratios[0]:.2f}-{ratios[-1]:.2f}x), "
          f"ratio of medians {ms / mo:.2f}x, {at3} of {count} pairs at 3x or more")


def main():
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    pairs = next((int(a.split("=", 1)[1]) for a in sys.argv[1:] if a.startswith("--pairs=")), 0)
    quick = "--quick" in sys.argv
    repeat = next((int(a.split("=", 1)[1]) for a in sys.argv[1:] if a.startswith("--repeat=")), 5)
    data = args[0] if args else os.environ.get("DUOFM_DATA", os.path.join(ROOT, "..", "shared", "data"))
    tmp = tempfile.mkdtemp()
    faust = os.path.join(data, "FAUST_r", "shapes_train", "tr_reg_000.off")
    arma = os.path.join(data, "robustness", "libigl_tutorial", "armadillo.obj")
    child = os.path.join(tmp, "scipy_child.py")
    open(child, "w").write(SCIPY_CHILD)
    if pairs > 0:
        paired(faust, tmp, child, pairs)
        return
    meshes = [("FAUST_r tr_reg_000", faust)]
    if not quick:
        V, F = subdivide(*read_mesh(faust))
        write_off(os.path.join(tmp, "faust_x4.off"), V, F)
        meshes.append(("FAUST_r subdivided", os.path.join(tmp, "faust_x4.off")))
    meshes.append(("armadillo", arma))
    if not quick:
        V, F = subdivide(*read_mesh(arma))
        write_off(os.path.join(tmp, "arma_x4.off"), V, F)
        meshes.append(("armadillo subdivided", os.path.join(tmp, "arma_x4.off")))
    rows = []
    for label, path in meshes:
        npz = os.path.join(tmp, "out.npz")
        ours, theirs = [], []
        reps = 1
        while len(ours) < reps:
            n, o = ours_once(path, npz)
            ours.append(o)
            out, _, _ = run([sys.executable, child, npz, "eigsh"])
            theirs.append(tuple(map(float, out.split())))
            reps = repeat if n < 50_000 else 1
        # Medians per column (each run's own peak memory is the same to a few MB).
        total, ops, real, cplx, mem = (float(np.median([r[i] for r in ours])) for i in range(5))
        st, smem = (float(np.median([r[i] for r in theirs])) for i in range(2))
        out, _, _ = run([sys.executable, child, npz, "baseline"])
        base = float(out.split()[1])
        rows.append((label, n, ops, real, cplx, total, mem, st, smem, base))
        runs = ", ".join(f"{o[0]:.3f}/{t[0]:.3f}" for o, t in zip(ours, theirs))
        print(f"{label}: n={n} ours total {total:.3f}s (ops {ops:.3f}, real {real:.3f}, complex {cplx:.3f}), peak {mem:.0f} MB | scipy eigsh {st:.3f}s, peak {smem:.0f} MB (baseline {base:.0f} MB); medians of {len(ours)} (ours/scipy per run: {runs})", flush=True)
    print()
    print()
    print(f"(medians of {repeat} alternating runs per side below 50 000 vertices, one run above)")
    print("| mesh | vertices | ours: operators | ours: 128 real | ours: 20 complex | ours: total | ours: peak MB | scipy eigsh 128 real | scipy peak MB (baseline) | scipy / ours total | scipy / ours real |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for label, n, ops, real, cplx, total, mem, st, smem, base in rows:
        print(f"| {label} | {n} | {ops:.3f} s | {real:.3f} s | {cplx:.3f} s | {total:.3f} s | {mem:.0f} | {st:.3f} s | {smem:.0f} ({base:.0f}) | {st / total:.2f}× | {st / real:.2f}× |")


if __name__ == "__main__":
    main()
