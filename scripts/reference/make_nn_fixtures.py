#!/usr/bin/env python3
"""PyTorch / NumPy reference values for duofm's DiffusionNet, WKS and functional-map layers.

Written from the equations of the DUO-FM digest (sections 2, 3, 4a, 4b, 4c); no code is taken
from another project. Regenerates everything under tests/fixtures/nn/:

  shape_a.npz        `duofm spectrum --k 128 --kq 20` of `duofm demo-mesh --level 3`
  shape_b.npz        the same for a smooth non-rigid deformation of shape A (see `deform`)
  model.safetensors  DiffusionNet state_dict (float32), torch.manual_seed(0) default init,
                     then diffusion times overwritten with U[0.001, 0.05]
  reference.npz      WKS, network outputs, gradients, C / Q maps and the loss

Conventions (mirror these in Rust):
  * Every array is C-ordered (row-major). Linear weights use PyTorch's (out, in) layout:
    y = x W^T + b, with x of shape (n, in).
  * WKS is computed in NumPy float64 from the float64 `evals`/`evecs` of the shape npz.
  * The network runs in float32. Its operators (evecs, mass, evals, gradX, gradY) are the
    float64 arrays of the shape npz cast to float32 (gradX/gradY as torch sparse COO).
    Its input is the float64 WKS cast to float32.
  * The functional-map part (A, B, D, C, S, AQ, BQ, DQ, Q, losses) runs in float64 /
    complex128 (`fmap_dtype` = 64): the float32 features are cast to float64, and Phi,
    mass, evals, cevals, cevecs and gradC are the float64 / complex128 arrays of the npz.
  * Shape 1 (source) = shape A, shape 2 (target) = shape B.
  * Per-row solves: X[i,:] = R[i,:] (H + lam diag(D[i,:]))^{-1}, with H = A A^H and
    R = B A^H (A^H = A^T for the real map).
  * Gradients are w.r.t. real parameters, so no complex (Wirtinger) convention arises.

Usage:  /work/pyref/bin/python scripts/reference/make_nn_fixtures.py PATH/TO/duofm
"""
import copy
import os
import subprocess
import sys
import tempfile

import numpy as np
import scipy.sparse as sp
import torch
import torch.nn as nn
from safetensors.torch import save_file

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", ".."))
OUT = os.path.join(ROOT, "tests", "fixtures", "nn")

K_EIG = 128      # Laplacian eigenpairs used by DiffusionNet and WKS
K_Q = 20         # connection-Laplacian eigenpairs
NUM_E = 128      # WKS energies
K_C = 50         # size of the scalar functional map
LAMBDA = 100.0   # regularization weight of both map solves
GAMMA = 0.5      # resolvent-mask exponent
WIDTH = 128
N_BLOCK = 4
PROBE_SEED = 1   # np.random.default_rng(PROBE_SEED).standard_normal((n, 128)).astype(float32)
TIME_RANGE = (0.001, 0.05)


# --------------------------------------------------------------------------------------------
# Meshes


def read_off(path):
    with open(path) as f:
        toks = f.read().split()
    assert toks[0] == "OFF"
    nv, nf = int(toks[1]), int(toks[2])
    p = 4
    V = np.array(toks[p:p + 3 * nv], dtype=np.float64).reshape(nv, 3)
    p += 3 * nv
    F = []
    for _ in range(nf):
        k = int(toks[p])
        assert k == 3
        F.append([int(t) for t in toks[p + 1:p + 4]])
        p += 4
    return V, np.array(F, dtype=np.int64)


def write_off(path, V, F):
    with open(path, "w") as f:
        f.write("OFF\n%d %d 0\n" % (len(V), len(F)))
        for v in V:
            f.write("%.17g %.17g %.17g\n" % tuple(v))
        for t in F:
            f.write("3 %d %d %d\n" % tuple(t))


def deform(V):
    """Smooth, orientation-preserving, non-rigid map of R^3 (fixed numbers).

    anisotropic scale, then a twist about the x axis (angle 0.9 x), then a bend
    z += 0.35 x^2 - 0.2 y^2 (a shear: Jacobian determinant 1)."""
    x = 1.2 * V[:, 0]
    y = 0.85 * V[:, 1]
    z = 1.1 * V[:, 2]
    th = 0.9 * x
    c, s = np.cos(th), np.sin(th)
    y, z = c * y - s * z, s * y + c * z
    z = z + 0.35 * x ** 2 - 0.2 * y ** 2
    return np.stack([x, y, z], axis=1)


def csr(z, name):
    return sp.csr_matrix(
        (z[name + "_data"], z[name + "_indices"], z[name + "_indptr"]),
        shape=tuple(int(s) for s in z[name + "_shape"]),
    )


def load_shape(path):
    z = np.load(path)
    s = {k: z[k] for k in ("evals", "evecs", "mass", "cevals", "cevecs", "vertices", "faces")}
    for g in ("gradX", "gradY", "gradC"):
        s[g] = csr(z, g)
    assert s["evecs"].shape[1] == K_EIG and s["cevecs"].shape[1] == K_Q
    return s


# --------------------------------------------------------------------------------------------
# WKS (digest section 3), NumPy float64


def wks(evals, evecs, num_e=NUM_E):
    abs_ev = np.sort(np.abs(evals))
    e_min = np.log(abs_ev[1])                 # second-smallest |lambda|
    e_max = np.log(abs_ev[K_EIG - 1])         # |lambda| at sorted index 127 (the largest)
    sigma = 7.0 * (e_max - e_min) / num_e
    e_min += 2.0 * sigma
    e_max -= 2.0 * sigma
    energies = np.linspace(e_min, e_max, num_e)
    keep = np.abs(evals) > 1e-5                # drop eigenpairs with |lambda| <= 1e-5
    lam = np.abs(evals[keep])
    phi = evecs[:, keep]
    g = np.exp(-((energies[:, None] - np.log(lam)[None, :]) ** 2) / (2.0 * sigma ** 2))  # (t, k)
    out = (phi ** 2) @ g.T                     # (n, t)
    out = out / g.sum(axis=1)[None, :]
    return out, energies, sigma


# --------------------------------------------------------------------------------------------
# DiffusionNet (digest section 2)


class Ops:
    """Per-shape operators of the network, in one dtype."""

    def __init__(self, s, dtype):
        self.evecs = torch.tensor(s["evecs"], dtype=dtype)
        self.mass = torch.tensor(s["mass"], dtype=dtype)
        self.evals = torch.tensor(s["evals"], dtype=dtype)
        self.gradX = self._sparse(s["gradX"], dtype)
        self.gradY = self._sparse(s["gradY"], dtype)

    @staticmethod
    def _sparse(m, dtype):
        m = m.tocoo()
        idx = torch.tensor(np.vstack([m.row, m.col]), dtype=torch.int64)
        return torch.sparse_coo_tensor(idx, torch.tensor(m.data, dtype=dtype), m.shape,
                                       check_invariants=True).coalesce()


class LearnedTimeDiffusion(nn.Module):
    def __init__(self, c):
        super().__init__()
        self.diffusion_time = nn.Parameter(torch.zeros(c))

    def forward(self, x, ops):
        with torch.no_grad():
            self.diffusion_time.data = torch.clamp(self.diffusion_time, min=1e-8)
        spec = ops.evecs.T @ (ops.mass[:, None] * x)                       # (k, c)
        decay = torch.exp(-ops.evals[:, None] * self.diffusion_time[None, :])
        return ops.evecs @ (decay * spec)                                  # (n, c)


class SpatialGradientFeatures(nn.Module):
    def __init__(self, c):
        super().__init__()
        self.A_re = nn.Linear(c, c, bias=False)
        self.A_im = nn.Linear(c, c, bias=False)

    def forward(self, gx, gy):
        b_re = self.A_re(gx) - self.A_im(gy)
        b_im = self.A_re(gy) + self.A_im(gx)
        return torch.tanh(gx * b_re + gy * b_im)


class MiniMLP(nn.Sequential):
    def __init__(self, dims, dropout=True):
        super().__init__()
        for i in range(len(dims) - 1):
            if dropout and i > 0:
                self.add_module("miniMLP_mlp_dropout_%03d" % i, nn.Dropout(0.5))
            self.add_module("miniMLP_mlp_layer_%03d" % i, nn.Linear(dims[i], dims[i + 1]))
            if i + 2 < len(dims):
                self.add_module("miniMLP_mlp_act_%03d" % i, nn.ReLU())


class DiffusionNetBlock(nn.Module):
    def __init__(self, c):
        super().__init__()
        self.diffusion = LearnedTimeDiffusion(c)
        self.gradient_features = SpatialGradientFeatures(c)
        self.mlp = MiniMLP([3 * c, c, c, c])

    def forward(self, x, ops):
        xd = self.diffusion(x, ops)
        gx = torch.sparse.mm(ops.gradX, xd)
        gy = torch.sparse.mm(ops.gradY, xd)
        gf = self.gradient_features(gx, gy)
        h = torch.cat([x, xd, gf], dim=-1)
        return self.mlp(h) + x


class DiffusionNet(nn.Module):
    def __init__(self, c_in=128, c_out=128, width=WIDTH, n_block=N_BLOCK):
        super().__init__()
        self.first_lin = nn.Linear(c_in, width)
        self.last_lin = nn.Linear(width, c_out)
        self.n_block = n_block
        for i in range(n_block):
            self.add_module("block_%d" % i, DiffusionNetBlock(width))

    def forward(self, x, ops):
        x = self.first_lin(x)
        for i in range(self.n_block):
            x = getattr(self, "block_%d" % i)(x, ops)
        return self.last_lin(x)


def expected_keys():
    keys = ["first_lin.weight", "first_lin.bias", "last_lin.weight", "last_lin.bias"]
    for i in range(N_BLOCK):
        p = "block_%d." % i
        keys += [p + "diffusion.diffusion_time",
                 p + "gradient_features.A_re.weight", p + "gradient_features.A_im.weight"]
        for j in range(3):
            keys += [p + "mlp.miniMLP_mlp_layer_%03d.weight" % j,
                     p + "mlp.miniMLP_mlp_layer_%03d.bias" % j]
    return keys


# --------------------------------------------------------------------------------------------
# Functional-map layers (digest 4a, 4b, 4c), float64 / complex128


def resolvent_mask(ev1, ev2, gamma=GAMMA):
    """D[i, j] = |1/(mu2_i - 1j) - 1/(mu1_j - 1j)|^2, rows = shape 2, columns = shape 1,
    mu = (lambda / s)^gamma with s = max over both spectra (NumPy float64)."""
    s = max(ev1.max(), ev2.max())
    m1 = (ev1 / s) ** gamma
    m2 = (ev2 / s) ** gamma
    re = m2[:, None] / (m2[:, None] ** 2 + 1) - m1[None, :] / (m1[None, :] ** 2 + 1)
    im = 1.0 / (m2[:, None] ** 2 + 1) - 1.0 / (m1[None, :] ** 2 + 1)
    return re ** 2 + im ** 2


def regularized_solve(A, B, D, lam=LAMBDA):
    """X[i,:] = (B A^H)[i,:] (A A^H + lam diag(D[i,:]))^{-1}; A, B (k, d); D (k2, k1) real."""
    AAh = A @ A.mH
    BAh = B @ A.mH
    systems = AAh[None, :, :] + lam * torch.diag_embed(D.to(A.dtype))      # (k2, k1, k1)
    rows = torch.linalg.solve(systems, BAh[:, None, :], left=False)       # (k2, 1, k1)
    return rows[:, 0, :]


def sq_norm(X):
    if X.is_complex():
        X = torch.view_as_real(X)
    return (X ** 2).sum()


class FmapData:
    """The constant (non-learned) inputs of the map layers for a shape pair."""

    def __init__(self, s1, s2, dtype=torch.float64):
        cdtype = torch.complex128
        self.phi1 = torch.tensor(s1["evecs"][:, :K_C], dtype=dtype)
        self.phi2 = torch.tensor(s2["evecs"][:, :K_C], dtype=dtype)
        self.m1 = torch.tensor(s1["mass"], dtype=dtype)
        self.m2 = torch.tensor(s2["mass"], dtype=dtype)
        self.D_np = resolvent_mask(s1["evals"][:K_C], s2["evals"][:K_C])
        self.DQ_np = resolvent_mask(s1["cevals"][:K_Q], s2["cevals"][:K_Q])
        self.D = torch.tensor(self.D_np, dtype=dtype)
        self.DQ = torch.tensor(self.DQ_np, dtype=dtype)
        self.S1_np = spectral_gradient(s1)
        self.S2_np = spectral_gradient(s2)
        self.S1 = torch.tensor(self.S1_np, dtype=cdtype)
        self.S2 = torch.tensor(self.S2_np, dtype=cdtype)


def spectral_gradient(s):
    """S = pinv(Psi) G_c (K_Q x n, complex128): unweighted Moore-Penrose pseudo-inverse."""
    P = np.linalg.pinv(s["cevecs"])                                       # (K_Q, n)
    return np.asarray(s["gradC"].T.dot(P.T)).T                            # P @ G_c


def fmap_layers(F1, F2, fd):
    F1 = F1.to(torch.float64)
    F2 = F2.to(torch.float64)
    A = fd.phi1.T @ (fd.m1[:, None] * F1)
    B = fd.phi2.T @ (fd.m2[:, None] * F2)
    C = regularized_solve(A, B, fd.D)
    AQ = fd.S1 @ F1.to(torch.complex128)
    BQ = fd.S2 @ F2.to(torch.complex128)
    Q = regularized_solve(AQ, BQ, fd.DQ)
    I_c = torch.eye(K_C, dtype=torch.float64)
    I_q = torch.eye(K_Q, dtype=torch.complex128)
    loss_C = sq_norm(C @ C.T - I_c)
    loss_Q = sq_norm(Q @ Q.mH - I_q)
    return dict(A=A, B=B, C=C, AQ=AQ, BQ=BQ, Q=Q, loss_C=loss_C, loss_Q=loss_Q,
                loss=loss_C + loss_Q)


def loop_solve_np(A, B, D, lam=LAMBDA):
    """Independent NumPy row loop, for the self-check."""
    H = A @ A.conj().T
    R = B @ A.conj().T
    X = np.zeros((B.shape[0], A.shape[0]), dtype=np.result_type(A, B))
    for i in range(B.shape[0]):
        Mi = H + lam * np.diag(D[i])
        X[i] = np.linalg.solve(Mi.T, R[i])                                # x Mi = r
    return X


# --------------------------------------------------------------------------------------------


def run(cmd):
    print("+", " ".join(cmd), flush=True)
    subprocess.run(cmd, check=True)


def make_shapes(duofm, tmp):
    a_off = os.path.join(tmp, "a.off")
    b_off = os.path.join(tmp, "b.off")
    run([duofm, "demo-mesh", "--level", "3", "--out", a_off])
    V, F = read_off(a_off)
    write_off(b_off, deform(V), F)
    os.makedirs(OUT, exist_ok=True)
    for off, name in ((a_off, "shape_a.npz"), (b_off, "shape_b.npz")):
        run([duofm, "spectrum", off, "--out", os.path.join(OUT, name),
             "--k", str(K_EIG), "--kq", str(K_Q)])


def grads_of(net):
    return {n: p.grad.detach().clone() for n, p in net.named_parameters()}


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    duofm = os.path.abspath(sys.argv[1])
    torch.set_num_threads(1)

    with tempfile.TemporaryDirectory() as tmp:
        make_shapes(duofm, tmp)
    sa = load_shape(os.path.join(OUT, "shape_a.npz"))
    sb = load_shape(os.path.join(OUT, "shape_b.npz"))
    n_a, n_b = len(sa["mass"]), len(sb["mass"])
    print("shape A: n=%d, shape B: n=%d" % (n_a, n_b))

    # ---- WKS
    wks_a, en_a, sig_a = wks(sa["evals"], sa["evecs"])
    wks_b, en_b, sig_b = wks(sb["evals"], sb["evecs"])

    # ---- network
    torch.manual_seed(0)
    net = DiffusionNet()
    with torch.no_grad():
        lo, hi = TIME_RANGE
        for i in range(N_BLOCK):
            t = getattr(net, "block_%d" % i).diffusion.diffusion_time
            t.copy_(lo + (hi - lo) * torch.rand(t.shape))
    sd = net.state_dict()
    assert list(sd.keys()) == expected_keys(), list(sd.keys())
    n_params = sum(p.numel() for p in net.parameters())
    print("parameter count:", n_params)
    assert n_params == 493824
    save_file({k: v.detach().contiguous() for k, v in sd.items()},
              os.path.join(OUT, "model.safetensors"))
    net.eval()

    ops_a = Ops(sa, torch.float32)
    ops_b = Ops(sb, torch.float32)
    x_a = torch.tensor(wks_a.astype(np.float32))
    x_b = torch.tensor(wks_b.astype(np.float32))

    ref = {"wks_a": wks_a, "wks_b": wks_b,
           "wks_energies_a": en_a, "wks_energies_b": en_b,
           "wks_sigma_a": np.float64(sig_a), "wks_sigma_b": np.float64(sig_b)}

    # features and probe gradients (float32)
    probe = np.random.default_rng(PROBE_SEED).standard_normal((n_a, 128)).astype(np.float32)
    net.zero_grad()
    xa = x_a.clone().requires_grad_(True)
    fa = net(xa, ops_a)
    (fa * torch.tensor(probe)).sum().backward()
    ref["features_a"] = fa.detach().numpy()
    ref["probe_a"] = probe
    for k, g in grads_of(net).items():
        ref["grad_probe." + k] = g.numpy()
    ref["grad_probe.input"] = xa.grad.numpy()
    with torch.no_grad():
        ref["features_b"] = net(x_b, ops_b).numpy()

    # map layers + loss (float64 / complex128) and its gradients w.r.t. the f32 net
    fd = FmapData(sa, sb)
    net.zero_grad()
    fa = net(x_a, ops_a)
    fb = net(x_b, ops_b)
    assert np.array_equal(fa.detach().numpy(), ref["features_a"])
    out = fmap_layers(fa, fb, fd)
    out["loss"].backward()
    for k, g in grads_of(net).items():
        ref["grad_loss." + k] = g.numpy()
    for k in ("A", "B", "C", "AQ", "BQ", "Q"):
        ref[k] = out[k].detach().resolve_conj().numpy()
    for k in ("loss_C", "loss_Q", "loss"):
        ref[k] = np.float64(out[k].item())
    ref["D"] = fd.D_np
    ref["DQ"] = fd.DQ_np
    ref["S_a"] = fd.S1_np
    ref["S_b"] = fd.S2_np
    ref["fmap_dtype"] = np.int64(64)
    ref["fmap_lambda"] = np.float64(LAMBDA)
    ref["fmap_gamma"] = np.float64(GAMMA)
    print("loss_C = %.10g  loss_Q = %.10g  loss = %.10g" % (ref["loss_C"], ref["loss_Q"], ref["loss"]))

    # ---- self-checks
    # (1) the batched solves against an independent row loop
    eC = np.abs(loop_solve_np(ref["A"], ref["B"], ref["D"]) - ref["C"]).max()
    eQ = np.abs(loop_solve_np(ref["AQ"], ref["BQ"], ref["DQ"]) - ref["Q"]).max()
    print("row-loop check: max|dC| = %.3g (|C|max %.3g), max|dQ| = %.3g (|Q|max %.3g)"
          % (eC, np.abs(ref["C"]).max(), eQ, np.abs(ref["Q"]).max()))
    # (2) mask identity D = |1/(mu2 - i) - 1/(mu1 - i)|^2
    s = max(sa["evals"][:K_C].max(), sb["evals"][:K_C].max())
    m1 = (sa["evals"][:K_C] / s) ** GAMMA
    m2 = (sb["evals"][:K_C] / s) ** GAMMA
    Dc = np.abs(1 / (m2[:, None] - 1j) - 1 / (m1[None, :] - 1j)) ** 2
    print("mask identity check: %.3g" % np.abs(Dc - ref["D"]).max())
    # (3) the gradient of a constant function is 0, so S·1 = 0
    print("S·1 max: %.3g" % np.abs(ref["S_a"].sum(axis=1)).max())
    # (4) finite differences of `loss` in float64 against float64 autograd
    fd_check(net, sa, sb, x_a, x_b, fd, ref)

    np.savez(os.path.join(OUT, "reference.npz"), **ref)
    for f in sorted(os.listdir(OUT)):
        print("%-20s %9d bytes" % (f, os.path.getsize(os.path.join(OUT, f))))


def fd_check(net, sa, sb, x_a, x_b, fd, ref):
    """Finite differences of `loss` with the network and the map layers in float64, against
    float64 autograd; then how far the float32 network's outputs and gradients are from the
    float64 ones (a guide for Rust tolerances). The loss is only piecewise smooth (ReLU), so a
    large step can cross a kink: several steps are shown."""
    net64 = copy.deepcopy(net).double()
    o_a = Ops(sa, torch.float64)
    o_b = Ops(sb, torch.float64)
    xa = torch.tensor(ref["wks_a"])
    xb = torch.tensor(ref["wks_b"])

    def loss():
        return fmap_layers(net64(xa, o_a), net64(xb, o_b), fd)["loss"]

    net64.zero_grad()
    l64 = loss()
    l64.backward()
    params = dict(net64.named_parameters())
    rng = np.random.default_rng(7)
    picks = ["block_1.diffusion.diffusion_time", "block_2.gradient_features.A_im.weight",
             "first_lin.weight"]
    print("finite differences of loss (float64 net + fmap), central:")
    for name in picks:
        p = params[name]
        idx = tuple(int(rng.integers(0, d)) for d in p.shape)
        g_auto = p.grad[idx].item()
        p0 = p[idx].item()
        print("  %s%s = %.6g: autograd64 % .9e, float32-net grad_loss % .6e"
              % (name, list(idx), p0, g_auto, ref["grad_loss." + name][idx]))
        for h in (1e-4, 1e-5, 1e-6):
            with torch.no_grad():
                p[idx] = p0 + h
                lp = loss().item()
                p[idx] = p0 - h
                lm = loss().item()
                p[idx] = p0
            g_fd = (lp - lm) / (2 * h)
            print("      h=%.0e  fd64 % .9e  rel.err %.2e" % (h, g_fd, abs(g_auto - g_fd) / abs(g_fd)))

    with torch.no_grad():
        f64a = net64(xa, o_a).numpy()
    rel = lambda a, b: np.linalg.norm(a - b) / np.linalg.norm(b)
    print("float32 vs float64 pipeline: features_a rel %.2e, loss rel %.2e"
          % (rel(ref["features_a"], f64a), abs(ref["loss"] - l64.item()) / l64.item()))
    worst = max((rel(ref["grad_loss." + k], p.grad.numpy()), k) for k, p in params.items())
    print("  grad_loss worst per-parameter relative Frobenius error: %.2e (%s)" % worst)


if __name__ == "__main__":
    main()
