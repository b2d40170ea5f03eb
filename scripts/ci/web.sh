#!/usr/bin/env bash
# CI for the in-browser matcher (wasm-demo/ + www/): installs what it needs on a fresh
# Debian machine, builds the page, runs the wasm-bindgen-test tests in headless Chromium
# and the Playwright end-to-end test (tests/web/e2e.mjs). Exits non-zero on any failure.
#
# Under CI=true a missing ../shared/data (or $DUOFM_DATA) fails: the upload test needs
# FAUST_r. The native-parity checks use $DUOFM_BIN, else ${CARGO_TARGET_DIR:-target}/release/duofm,
# built here if missing. Screenshots and results.json go to $WEB_ARTEFACTS
# (default tests/web/artefacts, git-ignored).
#
# WEB_STEPS=prepare runs everything up to and including the wasm-bindgen-test tests (the
# installs and the builds); WEB_STEPS=e2e the end-to-end test alone, on what a prepare left;
# unset, both (.ci/run prepares beside other checks and runs the end-to-end test on its own,
# whose timings are checked).
#
# Time on a 2-core machine: about 3.5 minutes when the tools and the dependencies' builds
# are there (of which ~2 min is the 50k-vertex test: WEB_SKIP_BIG=1 skips it); a fresh
# machine adds apt (~0.5 min), the wasm-bindgen-cli install (~2–3 min) and the first wasm
# builds (~2–3 min).
set -euo pipefail
cd "$(dirname "$0")/../.."
ROOT=$PWD
export CARGO_TERM_COLOR=never
export PATH="$ROOT/.tools/node_modules/.bin:$HOME/.cargo/bin:$PATH"
TARGET_DIR=${CARGO_TARGET_DIR:-$ROOT/target}

DATA=${DUOFM_DATA:-../shared/data}
if [ ! -f "$DATA/FAUST_r/shapes_test/tr_reg_080.off" ]; then
  if [ "${CI:-}" = "true" ]; then
    echo "web: benchmark data not found at $DATA (set DUOFM_DATA; see shared/data/SOURCES.md)" >&2
    exit 1
  fi
  echo "web: no benchmark data at $DATA: the FAUST upload test will be skipped" >&2
fi

STEPS=${WEB_STEPS:-all}
case $STEPS in all | prepare | e2e) ;; *) echo "web: WEB_STEPS=$STEPS: expected prepare or e2e" >&2; exit 2 ;; esac

if [ "$STEPS" != e2e ]; then
echo "== web: system packages (chromium, chromedriver)"
if ! command -v chromium >/dev/null || ! command -v chromedriver >/dev/null; then
  if [ "$(id -u)" = 0 ]; then SUDO=""; else SUDO="sudo"; fi
  $SUDO apt-get update
  # Not Debian's binaryen: its wasm-opt (v108) corrupts wasm-bindgen's output.
  $SUDO apt-get install -y --no-install-recommends chromium chromium-driver
fi
chromium --version

echo "== web: rust target and wasm-bindgen-cli"
rustup target add wasm32-unknown-unknown
cargo metadata --format-version 1 >/dev/null   # makes sure Cargo.lock lists wasm-bindgen
WB=$(awk '/^name = "wasm-bindgen"$/{getline; gsub(/"/,"",$3); print $3}' Cargo.lock)
if ! wasm-bindgen --version 2>/dev/null | grep -qx "wasm-bindgen $WB"; then
  # No --locked: its lockfile pins a crate this registry mirror does not serve.
  cargo install wasm-bindgen-cli --version "$WB"
fi
wasm-bindgen --version

echo "== web: npm tools (binaryen's wasm-opt, playwright-core) in .tools/"
if [ ! -x .tools/node_modules/.bin/wasm-opt ] || [ ! -f .tools/node_modules/playwright-core/package.json ]; then
  npm install --no-save --no-audit --no-fund --prefix .tools binaryen@132 playwright-core@1.66.0
fi
wasm-opt --version

echo "== web: build www/pkg"
scripts/build-web.sh

echo "== web: wasm-bindgen-test in headless Chromium"
# The same profile settings as build-web.sh, so the kernel is not compiled twice.
(
  export CARGO_TARGET_WASM32_UNKNOWN_UNKNOWN_RUNNER=wasm-bindgen-test-runner
  export CARGO_TARGET_WASM32_UNKNOWN_UNKNOWN_RUSTFLAGS="-C target-feature=+simd128"
  export CARGO_PROFILE_RELEASE_LTO=true CARGO_PROFILE_RELEASE_CODEGEN_UNITS=1 CARGO_PROFILE_RELEASE_DEBUG=0
  export CHROMEDRIVER=/usr/bin/chromedriver
  cd wasm-demo   # wasm-bindgen-test-runner reads webdriver.json from here
  cargo test --release -p duofm-wasm-demo --target wasm32-unknown-unknown --test web
)
fi
[ "$STEPS" != prepare ] || { echo "== web: prepared"; exit 0; }

echo "== web: native duofm for the parity checks"
DUOFM_BIN=${DUOFM_BIN:-$TARGET_DIR/release/duofm}
if [ ! -x "$DUOFM_BIN" ]; then
  cargo build --release --bin duofm
fi
export DUOFM_BIN DUOFM_DATA="$DATA"

echo "== web: end-to-end test (playwright-core, headless Chromium)"
node tests/web/e2e.mjs
echo "== web: all checks passed"
