#!/usr/bin/env bash
# FAUST_r test pairs subdivided LEVEL times (default 2: about 80k vertices), matched by
# `duofm match --no-zoomout` (FLAGS overrides it; simplified to the working resolution and
# lifted back) and scored with
# scripts/eval/score_fine_maps.py on the original targets: one line per pair,
# "SOURCE TARGET mean worst points". Compare with `duofm eval` on the 5k originals.
#
# Usage: scripts/bench/subdivided_pairs.sh [LEVEL] [OUT_DIR]   (needs .tools/venv with numpy
# and scipy, and target/release/duofm; writes the large meshes to OUT_DIR, default /tmp).
set -euo pipefail
cd "$(dirname "$0")/../.."
LEVEL=${1:-2}
OUT=${2:-/tmp/duofm-subdivided-$LEVEL}
D=${DUOFM_DATA:-../shared/data}/FAUST_r
P=.tools/venv/bin/python
mkdir -p "$OUT"
PAIRS=("080 081" "082 083" "084 085" "086 087" "088 089" "080 090" "082 092" "084 094" "086 096" "088 098")
for pr in "${PAIRS[@]}"; do
  for s in $pr; do
    [ -f "$OUT/$s.off" ] || python3 scripts/bench/subdivide.py "$D/shapes_test/tr_reg_$s.off" "$OUT/$s.off" "$LEVEL" > /dev/null
  done
done
for pr in "${PAIRS[@]}"; do
  set -- $pr
  ./target/release/duofm match "$OUT/$1.off" "$OUT/$2.off" ${FLAGS:---no-zoomout} --out "$OUT/map_$1_$2.txt" 2> /dev/null
  echo "$1 $2 $($P scripts/eval/score_fine_maps.py vts "$D/shapes_test/tr_reg_$2.off" "$OUT/$2.off" \
    "$OUT/map_$1_$2.txt" "$D/corres/tr_reg_$1.vts" "$D/corres/tr_reg_$2.vts")"
done
