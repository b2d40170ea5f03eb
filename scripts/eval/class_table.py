#!/usr/bin/env python3
"""Per-class table of `duofm eval --json` outputs (the class of a pair: its source name without
digits, e.g. `michael12` -> `michael`), as BENCHMARKS.md prints it.

Usage: python3 scripts/eval/class_table.py EVAL.json [BASELINE.json]

For each class: pairs, mean error x100, worst pair, pairs above 10, mean mirror fraction, and the
pairs whose map the orientation repair replaced (`health.repair.applied`), and of those, how many by the
map from descriptors alone (`health.repair.from_descriptors`, this direction's) and by the pair
matched the other way (`health.repair.from_reverse`), and how many were then remapped from the
anchors the map keeps consistent (`health.repair.from_anchors`). With a baseline, also the
baseline's mean per class and the pairs that got worse by more than 0.5. Standard library only.
"""
import json
import re
import sys
from collections import defaultdict


def by_class(rows):
    out = defaultdict(list)
    for r in rows:
        out[re.sub(r"\d+", "", r["source"])].append(r)
    return out


def main(path, base=None):
    d = json.load(open(path))
    b = {(r["source"], r["target"]): r for r in json.load(open(base))["pairs"]} if base else None
    head = ("| class | pairs | mean error ×100 | worst pair | pairs above 10 | mirror fraction | repaired "
            "| from descriptors | the other way | remapped from anchors |")
    if b:
        head += " before (mean) | worse by > 0.5 |"
    print(head)
    print("|" + "---|" * (head.count("|") - 1))
    groups = sorted(by_class(d["pairs"]).items())
    groups.append(("**all**", d["pairs"]))
    for name, rows in groups:
        e = [r["error_x100"] for r in rows]
        m = [r["mirror_fraction"] or 0.0 for r in rows]
        rep = sum(1 for r in rows if (r["health"].get("repair") or {}).get("applied"))
        desc = sum(1 for r in rows if (r["health"].get("repair") or {}).get("from_descriptors")
                   and not r["health"]["repair"].get("from_reverse"))
        back = sum(1 for r in rows if (r["health"].get("repair") or {}).get("from_reverse"))
        anch = sum(1 for r in rows if (r["health"].get("repair") or {}).get("from_anchors"))
        line = (f"| {name} | {len(rows)} | {sum(e) / len(e):.2f} | {max(e):.2f} | "
                f"{sum(x > 10 for x in e)} | {sum(m) / len(m):.3f} | {rep} | {desc} | {back} | {anch} |")
        if b:
            be = [b[(r["source"], r["target"])]["error_x100"] for r in rows]
            worse = sum(1 for x, y in zip(be, e) if y > x + 0.5)
            line += f" {sum(be) / len(be):.2f} | {worse} |"
        print(line)


if __name__ == "__main__":
    if len(sys.argv) not in (2, 3):
        sys.exit(__doc__)
    main(*sys.argv[1:])
