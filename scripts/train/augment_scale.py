#!/usr/bin/env python3
"""Anisotropic-scaling augmentation of a folder of `.off` training meshes (session 15's
experiment, BENCHMARKS.md "DUO-FM on FAUST_r"): writes each mesh once unchanged
(`NAME_a0.off`) and `COPIES` times with its x, y and z coordinates multiplied by three
independent factors drawn uniformly from [LO, HI] (`NAME_a1.off`, ...), from a seeded
stream, so the output is the same on every run. `duofm train` centres and scales every
mesh to unit area, so a copy differs from its original by its proportions, an intrinsic
change: its Laplacian, WKS and connection Laplacian are recomputed, unlike the extrinsic
xyz augmentation of digest §4d, which leaves the operators alone.

Usage:  python3 scripts/train/augment_scale.py SRC_DIR DST_DIR COPIES LO HI SEED
        e.g. ../shared/data/FAUST_r/shapes_train /tmp/aug 3 0.85 1.15 0
Needs:  the Python standard library only. Triangle meshes (`3 i j k` face lines) only.
"""
import os
import random
import sys


def main():
    if len(sys.argv) != 7:
        sys.exit(__doc__)
    src, dst = sys.argv[1], sys.argv[2]
    copies, lo, hi, seed = int(sys.argv[3]), float(sys.argv[4]), float(sys.argv[5]), int(sys.argv[6])
    rng = random.Random(seed)
    os.makedirs(dst, exist_ok=True)
    for name in sorted(os.listdir(src)):
        if not name.endswith('.off'):
            continue
        toks = open(os.path.join(src, name)).read().split()
        if toks[0] != 'OFF':
            sys.exit(f"{name}: not an OFF file")
        nv, nf = int(toks[1]), int(toks[2])
        v = toks[4:4 + 3 * nv]
        rest = toks[4 + 3 * nv:]
        if any(rest[4 * i] != '3' for i in range(nf)):
            sys.exit(f"{name}: only triangle faces are supported")
        faces = [' '.join(rest[4 * i:4 * i + 4]) for i in range(nf)]
        base = name[:-4]
        for c in range(copies + 1):
            s = (1.0, 1.0, 1.0) if c == 0 else tuple(rng.uniform(lo, hi) for _ in range(3))
            with open(os.path.join(dst, f"{base}_a{c}.off"), 'w') as f:
                f.write(f"OFF\n{nv} {nf} 0\n")
                for i in range(nv):
                    f.write(' '.join(repr(float(v[3 * i + a]) * s[a]) for a in range(3)) + '\n')
                f.write('\n'.join(faces) + '\n')


if __name__ == '__main__':
    main()
