#!/usr/bin/env bash
# Writes the committed fuzz seed corpus into fuzz/seeds/<target>/ from files the project
# makes itself (its writers and a few handcrafted edge cases) — never from shared/data.
# Usage: scripts/fuzz/make_seeds.sh   (needs a release build: cargo build --release; honours
# CARGO_TARGET_DIR). The safetensors and model seeds come from scripts/fuzz/seedgen, a
# small program on the kernel's own writers.
set -euo pipefail
cd "$(dirname "$0")/../.."
T=${CARGO_TARGET_DIR:-target}
D=$T/release/duofm
S=fuzz/seeds
rm -rf "$S"
for t in read_mesh read_npz operators spectrum read_safetensors load_model fmap_solve shape_npz kd_tree_vts; do
  mkdir -p "$S/$t"
done
tmp=$(mktemp -d)
for ext in off obj ply; do
  "$D" demo-mesh --level 1 --out "$tmp/demo.$ext" 2>/dev/null
done
# read_mesh: the first byte picks the reader (0 sniff, 1 OFF, 2 OBJ, 3 PLY, 4 STL).
{ printf '\001'; cat "$tmp/demo.off"; } > "$S/read_mesh/demo_off"
{ printf '\002'; cat "$tmp/demo.obj"; } > "$S/read_mesh/demo_obj"
{ printf '\003'; cat "$tmp/demo.ply"; } > "$S/read_mesh/demo_ply_binary"
printf '\001OFF\r\n# comment\r\n4 2 5\r\n0 0 0\r\n1 0 0\r\n1 1 0\r\n0 1 0\r\n4 0 1 2 3\r\n3 0 2 3\r\n' > "$S/read_mesh/off_crlf_quad"
printf '\002v 0 0 0\nv 1 0 0 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1/1 2//1 -1\nf 1 2 3 1\n' > "$S/read_mesh/obj_slashes_negative"
printf '\003ply\nformat ascii 1.0\nelement vertex 3\nproperty float z\nproperty float x\nproperty float y\nelement face 1\nproperty list uchar int vertex_index\nend_header\n0 0 0\n0 1 0\n0 0 1\n3 0 1 2\n' > "$S/read_mesh/ply_ascii_reordered"
printf '\004solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid t\n' > "$S/read_mesh/stl_ascii"
python3 - "$S/read_mesh/stl_binary" <<'PY'
import struct, sys
tris = [((0,0,0),(1,0,0),(0,1,0)), ((1,0,0),(1,1,0),(0,1,0))]
b = bytearray(b"\x04") + bytearray(80) + struct.pack("<I", len(tris))
for t in tris:
    b += struct.pack("<3f", 0, 0, 1)
    for p in t:
        b += struct.pack("<3f", *p)
    b += b"\0\0"
open(sys.argv[1], "wb").write(b)
PY
# read_npz: a real operators file of the demo mesh (level 0: 12 vertices) and a bare .npy.
"$D" demo-mesh --level 0 --out "$tmp/ico.off" 2>/dev/null
"$D" operators "$tmp/ico.off" --out "$S/read_npz/ico_operators.npz" 2>/dev/null
# operators / spectrum take structured input: libFuzzer grows them from these bytes.
printf '\001\002\003\004\005\006\007\010\011\012\013\014\015\016\017\020' > "$S/operators/bytes"
printf '\012\000\001\002\003\004\005\006\007\010\011\012' > "$S/spectrum/bytes"
# read_safetensors / load_model: written by the kernel's safetensors writer (seedgen).
CARGO_TARGET_DIR="$T/seedgen" cargo run -q --release --manifest-path scripts/fuzz/seedgen/Cargo.toml -- "$S"
# shape_npz: byte 0 = raw archive (a real `duofm spectrum` file of the 12-vertex
# icosahedron, 6 + 3 eigenpairs); byte 1 = a structured description (see the target).
"$D" spectrum "$tmp/ico.off" --k 6 --kq 3 --out "$tmp/ico_spectrum.npz" 2>/dev/null
{ printf '\000'; cat "$tmp/ico_spectrum.npz"; } > "$S/shape_npz/ico_spectrum"
printf '\001\004\003\002\003\005\006\007\010\011\012\013\014\015\016\017\020\021\022\023\024\025\026\027\030\031\032' > "$S/shape_npz/structured"
# fmap_solve: the first byte picks the check (0/1 Cholesky real/complex, 2 mask,
# 3/4 regularized solve real/complex, 5 pair loss); the rest are sizes and values.
for m in 0 1 2 3 4 5; do
  { printf "\\$(printf %03o $m)"; printf '\003\004\005\000\001\002\003\004\005\006\007\010\011\012\013\014\015\016\017\020\021\022\023\024\025\026\027\030\031\032\033\034\035\036\037\040'; } > "$S/fmap_solve/mode$m"
done
# kd_tree_vts: byte 0 = .vts (then a 2-byte vertex count), 1/2 = k-d tree f64/f32.
printf '\000\012\000\357\273\2773\r\n1\n\n 10\n2' > "$S/kd_tree_vts/vts"
printf '\001\002\004\020\000\001\001\002\003\000\001\002\003\004\005\006\007\010\011\012\013\014\015\016\017\020\021\022\023\024\025\026\027\030\031\032\033\034\035\036\037\040\003\001\002\003\004\005\006' > "$S/kd_tree_vts/tree_f64"
printf '\002\003\002\030\001\000\005\004\003\002\001\000\001\002\003\004\005\006\007\010\011\012\013\014\015\016\017\020\021\022\023\024\025\026\027\030\031\032\033\034\035\036\037\040\002\001\002\003\004\005\006' > "$S/kd_tree_vts/tree_f32"
rm -rf "$tmp"
echo "seeds written to $S:"; find "$S" -type f | sort
