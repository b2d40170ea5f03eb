#!/usr/bin/env bash
# Builds the in-browser matcher into www/pkg/:
#   cargo (wasm32-unknown-unknown, release, +simd128) → wasm-bindgen --target web
#   → wasm-opt -O3 (npm binaryen; Debian's binaryen corrupts wasm-bindgen's output)
#   → the shipped model next to it (the worker fetches it).
#
# Needs: rustup target wasm32-unknown-unknown, wasm-bindgen-cli of exactly the version in
# Cargo.lock, wasm-opt from npm binaryen (looked up in .tools/node_modules/.bin first).
# `scripts/ci/web.sh` installs all of them; `--install` here does the same.
#
# Usage: scripts/build-web.sh [--install] [--dev]   (--dev: skip wasm-opt)
# Honours CARGO_TARGET_DIR.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD

INSTALL=0
OPT=1
for a in "$@"; do
  case "$a" in
    --install) INSTALL=1 ;;
    --dev) OPT=0 ;;
    *) echo "usage: $0 [--install] [--dev]" >&2; exit 2 ;;
  esac
done

export PATH="$ROOT/.tools/node_modules/.bin:$HOME/.cargo/bin:$PATH"
WB=$(awk '/^name = "wasm-bindgen"$/{getline; gsub(/"/,"",$3); print $3}' Cargo.lock)
if [ -z "$WB" ]; then
  echo "build-web: no wasm-bindgen in Cargo.lock (run cargo once)" >&2
  exit 1
fi

if [ "$INSTALL" = 1 ]; then
  rustup target add wasm32-unknown-unknown
  if ! wasm-bindgen --version 2>/dev/null | grep -qx "wasm-bindgen $WB"; then
    # No --locked: its lockfile pins a crate this registry mirror does not serve.
    cargo install wasm-bindgen-cli --version "$WB"
  fi
  if [ ! -x .tools/node_modules/.bin/wasm-opt ]; then
    # The same package list as scripts/ci/web.sh (npm prunes what a --no-save install
    # does not name).
    npm install --no-save --no-audit --no-fund --prefix .tools binaryen@132 playwright-core@1.66.0
  fi
fi

if ! wasm-bindgen --version 2>/dev/null | grep -qx "wasm-bindgen $WB"; then
  echo "build-web: need wasm-bindgen $WB (found: $(wasm-bindgen --version 2>/dev/null || echo none));" \
       "run: cargo install wasm-bindgen-cli --version $WB  (or $0 --install)" >&2
  exit 1
fi
if [ "$OPT" = 1 ]; then
  WASM_OPT=$(command -v wasm-opt || true)
  if [ -z "$WASM_OPT" ] || [ "$WASM_OPT" = /usr/bin/wasm-opt ]; then
    echo "build-web: need wasm-opt from npm binaryen (not Debian's): npm install --prefix .tools binaryen@132" \
         "(or $0 --install, or --dev to skip optimisation)" >&2
    exit 1
  fi
fi

TARGET_DIR=${CARGO_TARGET_DIR:-$ROOT/target}
# SIMD for the wasm target only (the GEMM's simd128 micro-kernel); native builds are
# untouched. Release settings for the smallest, fastest wasm without touching the
# workspace profile.
export CARGO_TARGET_WASM32_UNKNOWN_UNKNOWN_RUSTFLAGS="-C target-feature=+simd128"
export CARGO_PROFILE_RELEASE_LTO=true
export CARGO_PROFILE_RELEASE_CODEGEN_UNITS=1
export CARGO_PROFILE_RELEASE_DEBUG=0
cargo build -p duofm-wasm-demo --target wasm32-unknown-unknown --release

OUT=www/pkg
mkdir -p "$OUT"
wasm-bindgen --target web --no-typescript --out-dir "$OUT" \
  "$TARGET_DIR/wasm32-unknown-unknown/release/duofm_wasm_demo.wasm"
if [ "$OPT" = 1 ]; then
  wasm-opt -O3 --enable-simd --enable-bulk-memory --enable-nontrapping-float-to-int \
    --enable-reference-types --enable-sign-ext --enable-mutable-globals --enable-multivalue \
    "$OUT/duofm_wasm_demo_bg.wasm" -o "$OUT/duofm_wasm_demo_bg.wasm"
fi
cp models/duofm-faust.safetensors "$OUT/duofm-faust.safetensors"
SIZE=$(stat -c %s "$OUT/duofm_wasm_demo_bg.wasm")
GZ=$(gzip -9 -c "$OUT/duofm_wasm_demo_bg.wasm" | wc -c)
echo "build-web: $OUT/duofm_wasm_demo_bg.wasm: $SIZE bytes ($GZ gzipped); model $(stat -c %s "$OUT/duofm-faust.safetensors") bytes"
