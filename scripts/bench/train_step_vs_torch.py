#!/usr/bin/env python3
"""Side-by-side timing of DiffusionNet and of one DUO-FM training step: duofm against PyTorch
(CPU) doing the same computation, in one run on the same machine.

PyTorch runs the reference network of scripts/reference/make_nn_fixtures.py (digest §2,
the official architecture and state_dict names) in float32 with the same operators, and the
same map layers and loss (digest §4, float64 as ours), with torch.set_num_threads(2).
duofm runs `cargo bench --bench train_step` on the same two .npz files.

Rows (milliseconds, best of REPS):
  * eval forward of shape A;
  * forward + backward of A and B in training mode (dropout), no map layers — the step of
    the DiffusionNet issue;
  * a full training step: both networks, C and Q layers, loss, backward, Adam.

The machine is a shared VM whose speed drifts by ±15 % within minutes, so the two sides
run in ROUNDS interleaved rounds (the order alternates: PyTorch first in odd rounds,
duofm first in even ones); each round gives a ratio, and the table reports every round's
ratio and their median.

Usage:  python3 scripts/bench/train_step_vs_torch.py [A.off B.off] [--reps N] [--rounds R]
        [--model M] [--flush-denormal]   (defaults: 5 reps, 3 rounds)   (PyTorch with torch.set_flush_denormal(True); default off, as
        PyTorch's own default)
        (--model: both sides start from these weights, e.g. models/duofm-faust.safetensors,
        instead of a fresh initialisation)
        (default: FAUST_r tr_reg_000 and tr_reg_001 from ../shared/data; build first with
        `cargo build --release`)
Needs:  numpy scipy torch
"""
import importlib.util
import os
import re
import subprocess
import sys
import tempfile
import time

import numpy as np
import torch

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
DUOFM = os.path.join(ROOT, "target", "release", "duofm")

spec = importlib.util.spec_from_file_location(
    "ref", os.path.join(ROOT, "scripts", "reference", "make_nn_fixtures.py"))
ref = importlib.util.module_from_spec(spec)
spec.loader.exec_module(ref)


def best(f, reps):
    f()
    t = float("inf")
    for _ in range(reps):
        s = time.perf_counter()
        f()
        t = min(t, time.perf_counter() - s)
    return t * 1e3


def main():
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    reps = 5
    if "--reps" in sys.argv:
        reps = int(sys.argv[sys.argv.index("--reps") + 1])
        args = [a for a in args if a != str(reps)]
    rounds = 3
    if "--rounds" in sys.argv:
        rounds = int(sys.argv[sys.argv.index("--rounds") + 1])
        args = [a for a in args if a != str(rounds)]
    model = None
    if "--model" in sys.argv:
        model = os.path.abspath(sys.argv[sys.argv.index("--model") + 1])
        args = [a for a in args if os.path.abspath(a) != model]
    data = os.environ.get("DUOFM_DATA", os.path.join(ROOT, "..", "shared", "data"))
    meshes = args[:2] if len(args) >= 2 else [
        os.path.join(data, "FAUST_r", "shapes_train", "tr_reg_000.off"),
        os.path.join(data, "FAUST_r", "shapes_train", "tr_reg_001.off")]
    torch.set_num_threads(2)
    flush = "--flush-denormal" in sys.argv
    if flush:
        torch.set_flush_denormal(True)
    tmp = tempfile.mkdtemp()
    npz = []
    for i, m in enumerate(meshes):
        p = os.path.join(tmp, "s%d.npz" % i)
        subprocess.run([DUOFM, "spectrum", m, "--out", p], check=True,
                       stderr=subprocess.DEVNULL)
        npz.append(p)
    sa, sb = ref.load_shape(npz[0]), ref.load_shape(npz[1])
    oa, ob = ref.Ops(sa, torch.float32), ref.Ops(sb, torch.float32)
    xa = torch.tensor(ref.wks(sa["evals"], sa["evecs"])[0], dtype=torch.float32)
    xb = torch.tensor(ref.wks(sb["evals"], sb["evecs"])[0], dtype=torch.float32)
    torch.manual_seed(0)
    net = ref.DiffusionNet()
    if model:
        from safetensors.torch import load_file
        net.load_state_dict(load_file(model))
    fd = ref.FmapData(sa, sb)
    opt = torch.optim.Adam(net.parameters(), lr=1e-3, betas=(0.9, 0.99))
    ra = torch.full((xa.shape[0], 128), 1e-3)
    rb = torch.full((xb.shape[0], 128), 1e-3)

    def eval_fwd():
        net.eval()
        with torch.no_grad():
            net(xa, oa)

    def fb_both():
        net.train()
        net.zero_grad()
        loss = (net(xa, oa) * ra).sum() + (net(xb, ob) * rb).sum()
        loss.backward()

    def step():
        net.train()
        opt.zero_grad()
        out = ref.fmap_layers(net(xa, oa), net(xb, ob), fd)
        out["loss"].backward()
        opt.step()

    env = dict(os.environ)
    if model:
        env["DUOFM_MODEL"] = model
    labels = {
        "eval forward (A)": "eval forward (A), 2 threads",
        "fwd+bwd A and B, no map layers": "forward+backward (A and B, 2 threads, no map layers)",
        "full training step": "training step, 2 threads",
    }

    def run_torch():
        return {
            "eval forward (A)": best(eval_fwd, reps),
            "fwd+bwd A and B, no map layers": best(fb_both, reps),
            "full training step": best(step, reps),
        }

    def run_ours():
        bench = subprocess.run(
            ["cargo", "bench", "--quiet", "--bench", "train_step", "--", npz[0], npz[1],
             str(reps)],
            cwd=ROOT, check=True, capture_output=True, text=True, env=env).stdout
        print(bench, flush=True)
        out = {}
        for k, label in labels.items():
            m = re.search(re.escape(label) + r"\s+([0-9.]+) ms", bench)
            out[k] = float(m.group(1))
        return out

    results = []
    for r in range(rounds):
        if r % 2 == 0:
            theirs = run_torch()
            ours = run_ours()
        else:
            ours = run_ours()
            theirs = run_torch()
        results.append((ours, theirs))
        print("round %d: " % (r + 1) + "; ".join(
            "%s %.1f / %.1f ms (%.2f×)" % (k, ours[k], theirs[k], theirs[k] / ours[k])
            for k in labels), flush=True)

    print("torch %s, %d threads; shapes %d and %d vertices; weights: %s" % (
        torch.__version__, torch.get_num_threads(), xa.shape[0], xb.shape[0],
        model or "fresh initialisation") + ("; PyTorch flushes denormals" if flush else ""))
    print("| | " + " | ".join("round %d: duofm / PyTorch ms" % (r + 1) for r in range(rounds))
          + " | median speed-up |")
    print("|---|" + "---|" * rounds + "---|")
    for k in labels:
        cells = ["%.1f / %.1f (%.2f×)" % (o[k], t[k], t[k] / o[k]) for o, t in results]
        med = float(np.median([t[k] / o[k] for o, t in results]))
        print("| %s | %s | **%.2f×** |" % (k, " | ".join(cells), med))


if __name__ == "__main__":
    main()
