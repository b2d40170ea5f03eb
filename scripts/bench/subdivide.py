#!/usr/bin/env python3
"""Midpoint subdivision of a triangle mesh (OFF in, OFF out), repeated L times.

Usage: python3 scripts/bench/subdivide.py IN.off OUT.off LEVELS

Each level splits every triangle into four at its edge midpoints. The surface does not
change (the new vertices lie on the old triangles) and the original vertices keep their
indices (new ones are appended), so ground truth given as vertex indices (`.vts`) still
holds. A 5k-vertex FAUST_r shape gives about 20k, 80k, 320k and 1.3M vertices at levels 1–4.
These large meshes are made on demand and never committed (their source's licence).
Standard library only.
"""
import sys


def read_off(path):
    tok = open(path).read().split()
    assert tok[0] == "OFF", "not an OFF file"
    nv, nf = int(tok[1]), int(tok[2])
    v = [tuple(float(x) for x in tok[4 + 3 * i: 7 + 3 * i]) for i in range(nv)]
    k = 4 + 3 * nv
    f = []
    for _ in range(nf):
        c = int(tok[k])
        assert c == 3, "triangles only"
        f.append((int(tok[k + 1]), int(tok[k + 2]), int(tok[k + 3])))
        k += 4
    return v, f


def subdivide(v, f):
    mid = {}
    v = list(v)

    def m(a, b):
        key = (a, b) if a < b else (b, a)
        i = mid.get(key)
        if i is None:
            pa, pb = v[a], v[b]
            i = len(v)
            v.append(((pa[0] + pb[0]) / 2, (pa[1] + pb[1]) / 2, (pa[2] + pb[2]) / 2))
            mid[key] = i
        return i

    out = []
    for a, b, c in f:
        ab, bc, ca = m(a, b), m(b, c), m(c, a)
        out += [(a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca)]
    return v, out


def main(src, dst, levels):
    v, f = read_off(src)
    for _ in range(levels):
        v, f = subdivide(v, f)
    with open(dst, "w") as o:
        o.write(f"OFF\n{len(v)} {len(f)} 0\n")
        o.writelines(f"{x:.9g} {y:.9g} {z:.9g}\n" for x, y, z in v)
        o.writelines(f"3 {a} {b} {c}\n" for a, b, c in f)
    print(f"{dst}: {len(v)} vertices, {len(f)} triangles")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2], int(sys.argv[3]))
