"""Shared fixtures: where the benchmark data and the `duofm` command-line tool are.

Tests that need the benchmark meshes read them from ``$DUOFM_DATA`` or ``../shared/data``
beside the checkout; without them they are skipped, except under ``CI=true``, where they
fail (the data must be there)."""

import os
import pathlib
import shutil
import subprocess

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
FIXTURES = pathlib.Path(__file__).resolve().parent / "fixtures"


def _data_dir() -> pathlib.Path:
    return pathlib.Path(os.environ.get("DUOFM_DATA", ROOT.parent / "shared" / "data"))


@pytest.fixture(scope="session")
def data_dir() -> pathlib.Path:
    d = _data_dir()
    if not (d / "FAUST_r" / "shapes_test").is_dir():
        if os.environ.get("CI") == "true":
            pytest.fail(f"benchmark data not found at {d} (set DUOFM_DATA)")
        pytest.skip(f"benchmark data not found at {d}")
    return d


@pytest.fixture(scope="session")
def duofm_bin() -> pathlib.Path:
    """The command-line tool: ``$DUOFM_BIN``, else target/release/duofm, built if missing."""
    env = os.environ.get("DUOFM_BIN")
    path = pathlib.Path(env) if env else ROOT / "target" / "release" / "duofm"
    if not path.exists():
        if shutil.which("cargo") is None:
            pytest.fail("no duofm binary and no cargo to build it (set DUOFM_BIN)")
        subprocess.run(
            ["cargo", "build", "--release", "--bin", "duofm"], cwd=ROOT, check=True
        )
    return path


@pytest.fixture(scope="session")
def demo_pair(tmp_path_factory, duofm_bin):
    """The bundled default pair (`duofm demo`'s meshes) and the map `duofm match` gives."""
    d = tmp_path_factory.mktemp("demo")
    subprocess.run(
        [str(duofm_bin), "demo", "--out-dir", str(d)],
        check=True,
        capture_output=True,
    )
    a, b = d / "demo_a.off", d / "demo_b.off"
    out = d / "cli_map.txt"
    subprocess.run(
        [str(duofm_bin), "match", str(a), str(b), "--out", str(out)],
        check=True,
        capture_output=True,
    )
    return a, b, np.loadtxt(out, dtype=np.int64)
