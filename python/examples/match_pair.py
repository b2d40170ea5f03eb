#!/usr/bin/env python3
"""Match two meshes with duofm and say what the map looks like.

    python python/examples/match_pair.py [A.off B.off]

Without arguments it matches the bundled default pair (``duofm.demo_pair()``: a figure in two
poses, whose ground truth is the identity) and scores the map. It prints the
health report and writes the map (one vertex of B per vertex of A) to map.txt."""
import sys

import numpy as np

import duofm


def main() -> int:
    if len(sys.argv) == 3:
        a, b = sys.argv[1], sys.argv[2]
    else:
        a, b = duofm.demo_pair()
    m = duofm.match(a, b)
    h = m.health
    print(f"matched {len(m.map)} vertices (working meshes {m.working_vertices})")
    print(
        f"orientation kept {h['orientation_kept']:.1%}, mirrored {h['mirrored']:.1%}, "
        f"coverage {h['coverage']:.1%}, median stretch {h['stretch_median']:.2f}"
    )
    for w in m.warnings:
        print("warning:", w)
    np.savetxt("map.txt", m.map, fmt="%d")
    print("wrote map.txt" + ("" if m.ok else " (the health report flags this map)"))
    if isinstance(a, tuple):
        # The ground truth is the identity: the Euclidean distance from each image to the
        # right vertex, relative to the mesh's size.
        vb = b[0]
        d = np.linalg.norm(vb[m.map] - vb, axis=1) / np.ptp(vb, axis=0).max()
        print(f"mean distance to the true vertex: {d.mean():.3f} of the shape's size")
    return 0


if __name__ == "__main__":
    sys.exit(main())
