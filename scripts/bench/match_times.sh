#!/bin/bash
# Wall time of `duofm match` on 5k pairs: a healthy one (FAUST_r), two repaired ones (TOSCA_r),
# two matched both ways (TOSCA_r michael12 → michael9 and michael7 → michael9: the repair leaves
# them flagged; both maps are then remapped from anchors),
# --no-repair --no-zoomout, --no-zoomout (on both kinds) and --adapt 40; three runs each, interleaved. Run from the checkout:
#   scripts/bench/match_times.sh [DUOFM_BIN]     (default target/release/duofm)
B=${1:-target/release/duofm}
F=../shared/data/FAUST_r/shapes_test; T=../shared/data/TOSCA_r/off
for r in 1 2 3; do
  for cfg in "$F/tr_reg_080.off $F/tr_reg_081.off" "$T/michael8.off $T/michael9.off" "$T/david0.off $T/david6.off" "$T/michael12.off $T/michael9.off" "$T/michael7.off $T/michael9.off" "$T/michael8.off $T/michael9.off --no-repair --no-zoomout" "$T/michael8.off $T/michael9.off --no-zoomout" "$F/tr_reg_080.off $F/tr_reg_081.off --no-zoomout" "$F/tr_reg_080.off $F/tr_reg_081.off --adapt 40"; do
    s=$(date +%s.%N); $B match $cfg --out /tmp/tm.txt 2>/tmp/tm.err; e=$(date +%s.%N)
    echo "$r | $cfg | $(echo "$e - $s" | bc) s | $(grep -o 'repaired[^(]*([a-z ]*\|repair tried\|adapted in [0-9.]* s ([0-9.]* s a step' /tmp/tm.err | head -1)"
  done
done
