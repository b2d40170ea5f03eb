#!/usr/bin/env bash
# The Python package (python/): formatting and lints of its Rust side, then a fresh venv,
# `pip install ./python` (maturin builds the abi3 wheel), the example, and pytest
# (python/tests: the API, SciPy's eigsh and potpourri3d on FAUST_r shapes, DiffusionNet's
# compute_operators arrays from committed fixtures). `DUOFM_BIN` names the CLI binary the
# tests compare against (default: target/release/duofm, built if missing).
set -euo pipefail
cd "$(dirname "$0")/../.."
export CARGO_TERM_COLOR=never

cargo fmt --manifest-path python/Cargo.toml -- --check
VENV=$(mktemp -d)/venv
python3 -m venv "$VENV"
PYO3_PYTHON="$VENV/bin/python" cargo clippy --manifest-path python/Cargo.toml --release -- -D warnings
"$VENV/bin/pip" install -q numpy scipy potpourri3d pytest
"$VENV/bin/pip" install -q ./python
(cd "$(mktemp -d)" && "$VENV/bin/python" "$OLDPWD/python/examples/match_pair.py")
"$VENV/bin/python" -m pytest -q python/tests
