#!/usr/bin/env bash
# Vertices against peak heap: the example's computation (src/lib.rs) on the pair of N
# vertices (src/pair.rs), natively for every N and in QEMU (the firmware rebuilt with
# DUOFM_EMBEDDED_VERTICES=N) for each N of QEMU_SIZES. Prints a Markdown table; the
# firmware is rebuilt for the default pair at the end.
#   embedded/heap_table.sh [N ...]    (default: 162 200 400 642 700 708 710 800 1600 2562 5000)
# QEMU_SIZES (default "162 200 400 642 700 708 710") picks the sizes also run in QEMU.
set -euo pipefail
cd "$(dirname "$0")"
export CARGO_TERM_COLOR=never
SIZES=("$@")
[ ${#SIZES[@]} -gt 0 ] || SIZES=(162 200 400 642 700 708 710 800 1600 2562 5000)
QEMU_SIZES=${QEMU_SIZES:-"162 200 400 642 700 708 710"}
HOST_TARGET=$(rustc -vV | sed -n 's/^host: //p')
HOST=target/$HOST_TARGET/release/duofm-embedded
FIRMWARE=target/thumbv7em-none-eabihf/release/duofm-embedded
QEMU=(qemu-system-arm -M mps2-an500 -nographic -monitor none -serial none
  -semihosting-config enable=on,target=native -kernel)

cargo build -q --release --target "$HOST_TARGET"
echo "| vertices | peak heap, $HOST_TARGET (bytes) | peak heap, Cortex-M7 (bytes) | allocator high-water, Cortex-M7 (bytes) | QEMU wall (s) | map CRC-32 native / QEMU | C CRC-32 native / QEMU |"
echo "|---:|---:|---:|---:|---:|---|---|"
for n in "${SIZES[@]}"; do
  host=$("$HOST" --vertices "$n")
  hpeak=$(sed -n 's/^peak heap: \([0-9]*\) bytes.*/\1/p' <<<"$host")
  hcrc=$(sed -n 's/^map: .* crc32 \([0-9a-f]*\)$/\1/p' <<<"$host")
  hc=$(sed -n 's/^fmap: .* crc32 \([0-9a-f]*\),.*/\1/p' <<<"$host")
  qpeak="—" qtop="—" qwall="—" qcrc="—" qc="—"
  if [[ " $QEMU_SIZES " == *" $n "* ]]; then
    DUOFM_EMBEDDED_VERTICES=$n cargo build -q --release
    t0=$(date +%s%N)
    fw=$(timeout 600 "${QEMU[@]}" "$FIRMWARE" 2>&1) && ok=1 || ok=0
    ms=$((($(date +%s%N) - t0) / 1000000))
    qwall=$((ms / 1000)).$((ms % 1000 / 100))
    if [ $ok = 1 ]; then
      qpeak=$(sed -n 's/^peak heap: \([0-9]*\) bytes.*/\1/p' <<<"$fw")
      qtop=$(sed -n 's/.*allocator high-water \([0-9]*\) bytes.*/\1/p' <<<"$fw")
      qcrc=$(sed -n 's/^map: .* crc32 \([0-9a-f]*\)$/\1/p' <<<"$fw")
      qc=$(sed -n 's/^fmap: .* crc32 \([0-9a-f]*\),.*/\1/p' <<<"$fw")
    else
      qpeak="does not fit: $(tail -1 <<<"$fw")"
    fi
  fi
  echo "| $n | $hpeak | $qpeak | $qtop | $qwall | $hcrc / $qcrc | $hc / $qc |"
done
cargo build -q --release
