#!/usr/bin/env bash
# Bounded fuzzing for CI: builds every cargo-fuzz target in fuzz/ and runs each one for
# FUZZ_TIME seconds (default 30) from a temporary copy of its committed seeds
# (fuzz/seeds/TARGET) and past failures (fuzz/regressions/TARGET), so the repository is
# never modified. Any crash, panic, failed assertion, leak, allocation or RSS over 2 GB,
# or single input running longer than 10 s fails the script; the offending input is kept
# under $FUZZ_OUT (default: a temp dir) and its path printed.
#
# FUZZ_JOBS targets (default 2: libFuzzer runs on one core) run at a time.
#
# Usage: scripts/ci/fuzz.sh [TARGET...]      (default: every target in fuzz/Cargo.toml)
# About 1-3 min of build (first time) + 9 targets x 30 s / 2 jobs on 2 cores.
set -euo pipefail
cd "$(dirname "$0")/../.."
export CARGO_TERM_COLOR=never
FUZZ_TIME=${FUZZ_TIME:-30}
FUZZ_JOBS=${FUZZ_JOBS:-2}

# Nightly and cargo-fuzz (guarded: a reused machine may have them).
rustup toolchain list | grep -q '^nightly' || rustup toolchain install nightly --profile minimal
command -v cargo-fuzz >/dev/null || cargo +nightly install cargo-fuzz

if [ $# -gt 0 ]; then
  targets=("$@")
else
  mapfile -t targets < <(cd fuzz && cargo +nightly fuzz list)
fi

echo "== fuzz build (${targets[*]})"
(cd fuzz && cargo +nightly fuzz build)

OUT=${FUZZ_OUT:-$(mktemp -d)}

# Runs one target from a copy of its seeds; its log goes to $OUT/TARGET.log, its exit
# status to $OUT/TARGET.rc.
run_target() {
  local t=$1 corpus="$OUT/corpus/$1" art="$OUT/artifacts/$1/" rc=0
  (cd fuzz && cargo +nightly fuzz run "$t" "$corpus" -- \
    -max_total_time="$FUZZ_TIME" -timeout=10 -rss_limit_mb=2048 \
    -artifact_prefix="$art" -print_final_stats=1) >"$OUT/$t.log" 2>&1 || rc=$?
  echo "$rc" >"$OUT/$t.rc"
}

for t in "${targets[@]}"; do
  corpus="$OUT/corpus/$t"
  mkdir -p "$corpus" "$OUT/artifacts/$t/"
  # Committed seeds, and the inputs of past failures (fuzz/regressions/TARGET).
  for d in "fuzz/seeds/$t" "fuzz/regressions/$t"; do
    if [ -d "$d" ]; then
      cp -r "$d/." "$corpus/"
    fi
  done
  echo "== fuzz $t (${FUZZ_TIME} s, $(find "$corpus" -type f | wc -l) seeds)"
  while [ "$(jobs -rp | wc -l)" -ge "$FUZZ_JOBS" ]; do
    wait -n || true
  done
  run_target "$t" &
done
wait

failed=()
for t in "${targets[@]}"; do
  art="$OUT/artifacts/$t/"
  if [ "$(cat "$OUT/$t.rc" 2>/dev/null)" = 0 ]; then
    echo "-- $t: $(grep -E '^(Done|stat::number_of_executed_units)' "$OUT/$t.log" | tail -2 | tr '\n' ' ')"
  else
    echo "!! $t FAILED; input(s): $(ls "$art" 2>/dev/null | tr '\n' ' ')"
    # The panic message, and each failing input in base64 (a CI log is often all that is
    # left of the machine): save it as fuzz/regressions/$t/NAME with `base64 -d`.
    grep -A3 -m3 'panicked at' "$OUT/$t.log" || true
    for f in "$art"*; do
      [ -f "$f" ] && [ "$(stat -c %s "$f")" -le 65536 ] || continue
      echo "-- $(basename "$f") (base64):"
      base64 -w 0 "$f"
      echo
    done
    tail -40 "$OUT/$t.log"
    failed+=("$t")
  fi
done
if [ ${#failed[@]} -gt 0 ]; then
  echo "== fuzzing found failures in: ${failed[*]} (artifacts and logs under $OUT)"
  exit 1
fi
echo "== fuzzing: no failure in ${#targets[@]} targets (logs under $OUT)"
