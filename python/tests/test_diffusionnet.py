"""`duofm.compute_operators` against DiffusionNet's own `compute_operators` on FAUST_r
shapes (the arrays stored by scripts/reference/make_diffusionnet_fixtures.py).

DiffusionNet stores its sparse matrices through float32 (`torch.FloatTensor` in
`sparse_np_to_torch`), so L, gradX and gradY agree to float32 rounding; the dense arrays,
computed in float64 on both sides, agree to 1e-10 (eigenvalues: relative, absolute near 0;
frames) and 1e-8 (eigenvectors up to sign, whose entries reach about 30). Two shapes are
checked in detail, all 20 FAUST_r test shapes in brief."""

import numpy as np
import pytest

import duofm

from conftest import FIXTURES

SHAPES = ["tr_reg_080", "tr_reg_091"]


def sparse_rows_close(ours, ref, name, rows):
    r = ours[rows]
    r.sort_indices()
    assert np.array_equal(r.indptr, ref[name + "_indptr"]), name
    assert np.array_equal(r.indices, ref[name + "_indices"]), name
    d = ref[name + "_data"]
    assert np.abs(r.data - d).max() <= 1.2e-7 * np.abs(d).max(), name


@pytest.mark.parametrize("name", SHAPES)
def test_compute_operators_reproduces_diffusionnet(data_dir, name):
    ref = dict(np.load(FIXTURES / f"diffusionnet_{name}.npz"))
    v, f = duofm.read_mesh(data_dir / "FAUST_r" / "shapes_test" / f"{name}.off")
    frames, mass, L, evals, evecs, gx, gy = duofm.compute_operators(v, f, 128)
    rows = ref["rows"]
    assert np.abs(frames[rows] - ref["frames"]).max() <= 1e-10
    assert np.abs(mass - ref["massvec"]).max() <= 1e-12 * ref["massvec"].max()
    assert np.all(np.abs(evals - ref["evals"]) <= np.maximum(1e-10 * ref["evals"], 1e-10))
    e = evecs[rows]
    sign = np.sign(np.sum(e * ref["evecs"], axis=0))
    assert np.abs(e * sign - ref["evecs"]).max() <= 1e-8
    for key, m in (("L", L), ("gradX", gx), ("gradY", gy)):
        sparse_rows_close(m, ref, key, rows)


def test_compute_operators_torch_in_torch_out(data_dir):
    torch = pytest.importorskip("torch")
    v, f = duofm.read_mesh(data_dir / "FAUST_r" / "shapes_test" / "tr_reg_080.off")
    out = duofm.compute_operators(torch.tensor(v, dtype=torch.float32), torch.tensor(f), 16)
    frames, mass, L, evals, evecs, gx, gy = out
    assert frames.shape == (v.shape[0], 3, 3) and frames.dtype == torch.float32
    assert L.is_sparse and L.dtype == torch.float32 and gx.is_sparse
    assert evals.shape == (16,) and evecs.shape == (v.shape[0], 16)


ALL = [f"tr_reg_{i:03d}" for i in range(80, 100)]


@pytest.mark.parametrize("name", ALL)
def test_compute_operators_on_every_faust_test_shape(data_dir, name):
    """All 20 FAUST_r test shapes, in brief: eigenvalues, total mass, frames and the leading
    eigenvectors at every 100th vertex, and L, gradX, gradY applied to a probe there."""
    with np.load(FIXTURES / "diffusionnet_all.npz") as z:
        ref = {k[len(name) + 1 :]: z[k] for k in z.files if k.startswith(name + "_")}
    v, f = duofm.read_mesh(data_dir / "FAUST_r" / "shapes_test" / f"{name}.off")
    frames, mass, L, evals, evecs, gx, gy = duofm.compute_operators(v, f, 128)
    rows = ref["rows"]
    assert np.all(np.abs(evals - ref["evals"]) <= np.maximum(1e-10 * ref["evals"], 1e-10))
    assert abs(mass.sum() - ref["mass_sum"][0]) <= 1e-12 * ref["mass_sum"][0]
    assert np.abs(frames[rows] - ref["frames"]).max() <= 1e-10
    e = evecs[rows, :16]
    sign = np.sign(np.sum(e * ref["evecs"], axis=0))
    assert np.abs(e * sign - ref["evecs"]).max() <= 1e-8
    p = np.sin(np.arange(v.shape[0], dtype=np.float64))
    for key, m in (("Lp", L), ("gxp", gx), ("gyp", gy)):
        got = (m @ p)[rows]
        assert np.abs(got - ref[key]).max() <= 1e-6 * np.abs(ref[key]).max(), key
