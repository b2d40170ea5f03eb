#!/usr/bin/env python3
"""How well `duofm eval --json`'s per-pair health report separates good maps from broken ones.

Usage: python3 scripts/eval/health_separation.py EVAL.json [EVAL2.json ...]

For each file (the output of `duofm eval --json`, whose pairs carry a `health` object), prints
the pairs, the mean and worst error, and: of the maps with error > 10 (×100, unit-area
Dijkstra, as `duofm eval` scores), the share the report flags; of those with error < 5, the
share it flags; per figure, the range over both groups. Standard library only.
"""
import json
import sys

FIGURES = ["mirrored", "coverage", "jumps", "orientation_kept", "collapsed", "stretch_median"]


def main(paths):
    for path in paths:
        d = json.load(open(path))
        rows = d["pairs"]
        bad = [r for r in rows if r["error_x100"] > 10]
        good = [r for r in rows if r["error_x100"] < 5]
        flagged = lambda rs: sum(1 for r in rs if not r["health"]["ok"])
        print(f"## {path}")
        print(f"pairs {len(rows)}, mean {d['mean_error_x100']:.3f}, worst {d['worst_error_x100']:.2f}, "
              f"flagged {d['n_flagged']}")
        if bad:
            print(f"error > 10: {len(bad)} maps, flagged {flagged(bad)} ({100 * flagged(bad) / len(bad):.1f} %)")
        if good:
            print(f"error < 5: {len(good)} maps, flagged {flagged(good)} ({100 * flagged(good) / len(good):.1f} %)")
        mid = [r for r in rows if 5 <= r["error_x100"] <= 10]
        if mid:
            print(f"5 ≤ error ≤ 10: {len(mid)} maps, flagged {flagged(mid)}")
        for f in FIGURES:
            def rng(rs):
                v = sorted(r["health"][f] for r in rs)
                return f"{v[0]:.3f} / {v[len(v) // 2]:.3f} / {v[-1]:.3f}" if v else "-"
            print(f"  {f:16s} error>10 min/median/max {rng(bad):26s} error<5 {rng(good)}")


if __name__ == "__main__":
    main(sys.argv[1:])
