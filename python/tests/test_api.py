"""The package's verbs: reading, operators, spectra, features, matching, errors, the GIL."""

import threading

import numpy as np
import pytest
import scipy.sparse

import duofm

SPARSE = ["L", "gradX", "gradY", "Lconn", "gradC"]


def test_read_mesh_returns_arrays(demo_pair):
    v, f = duofm.read_mesh(demo_pair[0])
    assert v.dtype == np.float64 and v.shape == (2562, 3)
    assert f.dtype == np.int64 and f.shape == (5120, 3)
    assert f.min() == 0 and f.max() == 2561


def test_spectrum_has_the_npz_contract(demo_pair):
    v, f = duofm.read_mesh(demo_pair[0])
    s = duofm.spectrum(v, f, k=40, kq=10)
    n = v.shape[0]
    for name in SPARSE:
        assert isinstance(s[name], scipy.sparse.csr_matrix), name
        assert s[name].shape == (n, n)
    assert s["evals"].shape == (40,) and s["evecs"].shape == (n, 40)
    assert s["cevals"].shape == (10,) and s["cevecs"].shape == (n, 10)
    assert s["cevecs"].dtype == np.complex128 and s["gradC"].dtype == np.complex128
    assert s["frames"].shape == (n, 3, 3)
    # Unit area after normalisation: the lumped masses add up to 1.
    assert abs(s["mass"].sum() - 1.0) < 1e-6
    # Mass-orthonormal eigenvectors.
    g = s["evecs"].T @ (s["mass"][:, None] * s["evecs"])
    assert np.abs(g - np.eye(40)).max() < 1e-10
    o = duofm.operators(v, f, normalize=False)
    assert "evals" not in o and "normalization_scale" not in o
    assert np.allclose(o["vertices"], v)


def test_spectrum_equals_the_cli_archive(demo_pair, duofm_bin, tmp_path):
    import subprocess

    out = tmp_path / "a.npz"
    subprocess.run(
        [str(duofm_bin), "spectrum", str(demo_pair[0]), "--out", str(out)],
        check=True,
        capture_output=True,
    )
    with np.load(out) as z:
        cli = {k: z[k] for k in z.files}
    v, f = duofm.read_mesh(demo_pair[0])
    s = duofm.spectrum(v, f)
    for name in ["vertices", "mass", "frames", "evals", "evecs", "cevals", "cevecs"]:
        assert np.array_equal(s[name], cli[name]), name
    for name in SPARSE:
        assert np.array_equal(s[name].data, cli[name + "_data"]), name
        assert np.array_equal(s[name].indices, cli[name + "_indices"]), name


def test_match_equals_duofm_match(demo_pair):
    a, b, cli = demo_pair
    m = duofm.match(a, b)
    assert m.map.dtype == np.uint32
    assert np.array_equal(m.map.astype(np.int64), cli)
    for key in ["ok", "orientation_kept", "mirrored", "coverage", "stretch_median", "jumps"]:
        assert key in m.health
    assert m.working_vertices == (2562, 2562)
    # Arrays in give the same map as files in.
    m2 = duofm.match(duofm.read_mesh(a), duofm.read_mesh(b), model=duofm.Model.load())
    assert np.array_equal(m2.map, m.map)


def test_match_options_reach_the_pipeline(demo_pair, duofm_bin, tmp_path):
    import subprocess

    a, b, _ = demo_pair
    # The same adaptation as `duofm match --adapt 2`: the same map.
    out = tmp_path / "m.txt"
    subprocess.run(
        [str(duofm_bin), "match", str(a), str(b), "--out", str(out), "--adapt", "2"],
        check=True,
        capture_output=True,
    )
    cli = np.loadtxt(out, dtype=np.int64)
    m = duofm.match(a, b, adapt=2)
    assert np.array_equal(m.map.astype(np.int64), cli)
    # The network's map of the default pair is flagged: by default the repair replaces it,
    # and `repair=False, zoomout=False` hands it over as it is, with its warnings.
    fixed = duofm.match(a, b)
    assert fixed.health["repair"] is not None and fixed.health["repair"]["applied"]
    raw = duofm.match(a, b, repair=False, zoomout=False)
    assert raw.health["repair"] is None and not raw.health["ok"]
    assert not np.array_equal(raw.map, fixed.map)


def test_features_one_row_per_vertex(demo_pair):
    model = duofm.Model.load()
    assert model.channels == (128, 128)
    v, f = duofm.read_mesh(demo_pair[0])
    feats = model.features((v, f))
    assert feats.shape == (v.shape[0], 128) and feats.dtype == np.float32
    assert np.isfinite(feats).all() and feats.std() > 0


def test_errors_are_duofm_errors_with_the_message(tmp_path):
    with pytest.raises(duofm.DuofmError, match="cannot read"):
        duofm.read_mesh(tmp_path / "missing.off")
    bad = tmp_path / "bad.off"
    bad.write_text("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n")
    with pytest.raises(duofm.DuofmError, match="bad.off"):
        duofm.read_mesh(bad)
    v = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]])
    with pytest.raises(duofm.DuofmError, match="refers to vertex 5"):
        duofm.spectrum(v, np.array([[0, 1, 5]]))
    with pytest.raises(duofm.DuofmError, match="refers to vertex -1"):
        duofm.operators(v, np.array([[0, 1, -1]]))
    with pytest.raises(duofm.DuofmError, match="shape"):
        duofm.operators(v[:, :2], np.array([[0, 1, 2]]))
    with pytest.raises(duofm.DuofmError, match="non-finite|finite"):
        duofm.operators(np.array([[0.0, 0, 0], [1, np.nan, 0], [0, 1, 0]]), [[0, 1, 2]])
    # A tetrahedron has 4 eigenpairs: matching needs 50.
    tet_v = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]])
    tet_f = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    with pytest.raises(duofm.DuofmError, match="eigenpairs"):
        duofm.match((tet_v, tet_f), (tet_v, tet_f))
    with pytest.raises(duofm.DuofmError):
        duofm.Model.load(tmp_path / "missing.safetensors")
    assert issubclass(duofm.DuofmError, ValueError)


def test_the_gil_is_released_during_work(demo_pair):
    """While a spectrum is computed in another thread, this thread keeps running Python."""
    v, f = duofm.read_mesh(demo_pair[0])
    t = threading.Thread(target=duofm.spectrum, args=(v, f), kwargs={"k": 128, "kq": 20})
    ticks = 0
    t.start()
    while t.is_alive():
        ticks += 1
    t.join()
    # Holding the GIL for the whole call would leave this loop a handful of turns.
    assert ticks > 10_000, ticks
