#!/usr/bin/env bash
# The kernel on a microcontroller (embedded/, its own cargo workspace): formatting and
# clippy for the crate, the firmware built for the Cortex-M7 (thumbv7em-none-eabihf,
# release), run in QEMU's mps2-an500 board (semihosting; at most 120 s), the same
# computation run natively, and a failure unless the two results (vertex counts, the
# functional map's CRC-32 over its f64 bits, the vertex map's length, CRC-32 and first
# entries) are the same. With DUOFM_BIN (a built `duofm`), the map
# of `duofm match` on the same pair must be the same too. Installs qemu-system-arm (Debian)
# when it is missing.
set -euo pipefail
cd "$(dirname "$0")/../../embedded"
export CARGO_TERM_COLOR=never

if ! command -v qemu-system-arm >/dev/null; then
  echo "installing qemu-system-arm"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq qemu-system-arm >/dev/null
fi
rustup target add thumbv7em-none-eabihf
HOST_TARGET=$(rustc -vV | sed -n 's/^host: //p')
FIRMWARE=target/thumbv7em-none-eabihf/release/duofm-embedded
HOST=target/$HOST_TARGET/release/duofm-embedded
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT

echo "== embedded: fmt and clippy (firmware and host)"
cargo fmt --check
cargo clippy -q --release -- -D warnings
cargo clippy -q --release --target "$HOST_TARGET" -- -D warnings

echo "== embedded: firmware and host builds"
cargo build -q --release
cargo build -q --release --target "$HOST_TARGET"
if command -v llvm-size >/dev/null; then
  llvm-size "$FIRMWARE"
elif command -v size >/dev/null; then
  size "$FIRMWARE"
fi

echo "== embedded: the firmware in QEMU (mps2-an500, Cortex-M7)"
start=$(date +%s%N)
timeout 120 qemu-system-arm -M mps2-an500 -nographic -monitor none -serial none \
  -semihosting-config enable=on,target=native -kernel "$FIRMWARE" | tee "$TMP/qemu.txt"
ms=$((($(date +%s%N) - start) / 1000000))
echo "QEMU wall time: $((ms / 1000)).$((ms % 1000 / 100)) s"

echo "== embedded: the same computation natively"
"$HOST" | tee "$TMP/native.txt"

result() { grep -E '^(vertices|fmap|map|map head|identity):' "$1"; }
result "$TMP/qemu.txt" >"$TMP/qemu.result"
result "$TMP/native.txt" >"$TMP/native.result"
[ -s "$TMP/qemu.result" ] || { echo "the firmware printed no result" >&2; exit 1; }
if ! diff "$TMP/native.result" "$TMP/qemu.result"; then
  echo "the firmware's map differs from the native one" >&2
  exit 1
fi
echo "the firmware's map equals the native one"

if [ -n "${DUOFM_BIN:-}" ]; then
  echo "== embedded: the same pair through \`duofm match\`"
  "$HOST" --write-pair "$TMP/pair"
  "$DUOFM_BIN" match "$TMP/pair/a.ply" "$TMP/pair/b.ply" --no-zoomout --out "$TMP/pair/map.txt"
  "$HOST" --print-map "$TMP/pair/map.txt" >"$TMP/cli.result"
  if ! diff <(grep -Ev '^(vertices|fmap):' "$TMP/native.result") "$TMP/cli.result"; then
    echo "duofm match's map differs from the firmware's" >&2
    exit 1
  fi
  echo "duofm match's map equals the firmware's"
fi
echo "== embedded: passed"
