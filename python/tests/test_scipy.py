"""`duofm.spectrum` and `duofm.operators` against SciPy and potpourri3d on FAUST_r shapes,
to the command line's tolerances (tests/spectrum_parity.rs): eigenvalues to 1e-8 relative
(1e-10 absolute near 0), residuals ‖Aφ − λMφ‖ / ‖λMφ‖ ≤ 1e-8 and max |ΦᴴMΦ − I| ≤ 1e-10."""

import numpy as np
import pytest
import scipy.sparse
import scipy.sparse.linalg

import duofm

SHAPES = [f"tr_reg_{i:03d}" for i in range(80, 100)]  # the 20 FAUST_r test shapes
EPS = 1e-8  # DiffusionNet's shift: eigenpairs of (L + 1e-8 I, M)


def check_pairs(a, m, vals, vecs, ref):
    assert np.all(np.abs(vals - ref) <= np.maximum(1e-8 * np.abs(ref), 1e-10)), np.max(
        np.abs(vals - ref) / np.maximum(np.abs(ref), 1e-2)
    )
    mv = m @ vecs
    scale = np.maximum(np.abs(vals), 1e-3 * np.abs(vals).max())
    res = np.linalg.norm(a @ vecs - mv * vals, axis=0) / (scale * np.linalg.norm(mv, axis=0))
    assert res.max() <= 1e-8, res.max()
    g = vecs.conj().T @ mv
    assert np.abs(g - np.eye(len(vals))).max() <= 1e-10


@pytest.mark.parametrize("name", SHAPES)
def test_spectrum_matches_scipy_eigsh(data_dir, name):
    v, f = duofm.read_mesh(data_dir / "FAUST_r" / "shapes_test" / f"{name}.off")
    s = duofm.spectrum(v, f, k=128, kq=20)
    n = v.shape[0]
    a = (s["L"] + EPS * scipy.sparse.identity(n)).tocsc()
    m = scipy.sparse.diags(s["mass"])
    ref = scipy.sparse.linalg.eigsh(a, k=128, M=m, sigma=EPS, return_eigenvectors=False)
    check_pairs(a, m, s["evals"], s["evecs"], np.sort(ref))
    ac = s["Lconn"].tocsc()
    mc = scipy.sparse.diags(s["mass_voronoi"]).astype(np.complex128)
    refc = scipy.sparse.linalg.eigsh(ac, k=20, M=mc, sigma=-1e-8, return_eigenvectors=False)
    check_pairs(ac, mc, s["cevals"], s["cevecs"], np.sort(refc.real))


@pytest.mark.parametrize("name", SHAPES)
def test_operators_match_potpourri3d(data_dir, name):
    pp3d = pytest.importorskip("potpourri3d")
    v, f = duofm.read_mesh(data_dir / "FAUST_r" / "shapes_test" / f"{name}.off")
    o = duofm.operators(v, f, normalize=False)
    ref_l = pp3d.cotan_laplacian(v, f, denom_eps=1e-10)
    assert abs(o["L"] - ref_l).max() <= 1e-12 * abs(ref_l).max()
    areas = pp3d.vertex_areas(v, f)
    ref_m = areas + EPS * areas.mean()
    assert np.abs(o["mass"] - ref_m).max() <= 1e-14 * ref_m.max()
