#!/usr/bin/env bash
# The C library (capi/): builds libduofm.so and libduofm.a in release, builds the C examples
# (capi/examples/match.c, spectrum.c) against each with `cc` from the header and the library
# alone, checks that the header also compiles as C++, and then:
#   - matches the bundled default pair (2562 vertices, written by `duofm demo`) with both
#     builds and compares each map file byte for byte with `duofm match`'s;
#   - compares every array of `duofm spectrum`'s .npz of the default mesh byte for byte
#     with what the C interface gives (python3's zipfile reads the .npz);
#   - runs the shared build under valgrind on the level-3 default mesh matched to itself (642
#     vertices: every unsafe kernel runs, the precomputation, the network, the map layer and
#     ZoomOut's searches; the pair's orientation repair, safe code over the same kernels,
#     would take minutes more) and compares that map too;
#   - runs the spectrum example under valgrind on the level-2 mesh (162 vertices; its bits
#     are not compared there: valgrind reports no AVX-512, so the kernel takes its AVX2 paths);
#   - runs both builds under valgrind on bad meshes (a missing file, garbage, an empty file,
#     an out-of-range face index, a mesh too small to match), expecting exit status 2 and
#     the library's message, no crash.
# Every valgrind run fails the script on any memory error or any definite or indirect leak
# (`possibly lost`/`still reachable` blocks of Rust's std at exit are allowed).
set -euo pipefail
cd "$(dirname "$0")/../.."
export CARGO_TERM_COLOR=never

if ! command -v valgrind >/dev/null; then
  apt-get install -y valgrind >/dev/null
fi
VALGRIND=(valgrind --leak-check=full --error-exitcode=99 --errors-for-leak-kinds=definite,indirect)

echo "== capi: release build of the library and the CLI"
cargo build --release -p duofm-capi
cargo build --release --bin duofm
LIB=target/release
DUOFM=$LIB/duofm
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT

echo "== capi: the C examples from the header and the library only"
CFLAGS=(-std=c99 -Wall -Wextra -Werror -pedantic -Icapi/include)
for ex in match spectrum; do
  cc "${CFLAGS[@]}" "capi/examples/$ex.c" -L"$LIB" -lduofm -o "$TMP/${ex}_shared"
  # The system libraries of the static library: `cargo rustc -p duofm-capi --release
  # --crate-type staticlib -- --print native-static-libs`.
  cc "${CFLAGS[@]}" "capi/examples/$ex.c" "$LIB/libduofm.a" \
    -lgcc_s -lutil -lrt -lpthread -lm -ldl -lc -o "$TMP/${ex}_static"
  if ldd "$TMP/${ex}_static" | grep -q libduofm; then
    echo "the static build of $ex links libduofm.so" >&2
    exit 1
  fi
done
export LD_LIBRARY_PATH="$PWD/$LIB${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
if command -v c++ >/dev/null; then
  echo '#include "duofm.h"' | c++ -x c++ -std=c++11 -Wall -Wextra -Werror -fsyntax-only \
    -Icapi/include -
fi

echo "== capi: the default pair, map against duofm match's"
"$DUOFM" demo --out-dir "$TMP/pair" >/dev/null 2>&1
A=$TMP/pair/demo_a.off B=$TMP/pair/demo_b.off
"$DUOFM" match "$A" "$B" --out "$TMP/cli.txt" 2>/dev/null
"$TMP/match_shared" "$A" "$B" "$TMP/shared.txt"
"$TMP/match_static" "$A" "$B" >"$TMP/static.txt" 2>/dev/null
cmp "$TMP/cli.txt" "$TMP/shared.txt"
cmp "$TMP/cli.txt" "$TMP/static.txt"
echo "capi: maps identical to duofm match's ($(wc -l <"$TMP/cli.txt") lines, shared and static)"

echo "== capi: the spectrum of the default mesh, against duofm spectrum's .npz"
"$DUOFM" spectrum "$A" --out "$TMP/cli.npz" 2>/dev/null
for kind in shared static; do
  mkdir "$TMP/arrays_$kind"
  "$TMP/spectrum_$kind" "$A" "$TMP/arrays_$kind"
  python3 - "$TMP/cli.npz" "$TMP/arrays_$kind" "$kind" <<'EOF'
import os, sys, zipfile
z, d, kind = zipfile.ZipFile(sys.argv[1]), sys.argv[2], sys.argv[3]
members = sorted(n[: -len(".npy")] for n in z.namelist())
written = sorted(f[: -len(".bin")] for f in os.listdir(d))
if members != written:
    sys.exit(f"capi: arrays differ: {sorted(set(members) ^ set(written))}")
for name in members:
    b = z.read(name + ".npy")
    wide = b[6] >= 2  # .npy format version 2+: a 4-byte header length
    start = (12 if wide else 10) + int.from_bytes(b[8:12] if wide else b[8:10], "little")
    with open(os.path.join(d, name + ".bin"), "rb") as f:
        if b[start:] != f.read():
            sys.exit(f"capi: {name} differs from duofm spectrum's")
print(f"capi: all {len(members)} arrays identical to duofm spectrum's ({kind})")
EOF
done

# Runs an example under valgrind; `$1` names the case, `$2` the expected exit status,
# the rest are the program and its arguments. Prints valgrind's summary lines.
vg() {
  local name=$1 want=$2
  shift 2
  local t0=$SECONDS rc=0
  "${VALGRIND[@]}" "$@" >"$TMP/$name.out" 2>"$TMP/$name.err" || rc=$?
  grep -E "definitely lost|indirectly lost|possibly lost|ERROR SUMMARY|All heap blocks" \
    "$TMP/$name.err" | sed "s/^==[0-9]*==/  $name:/"
  if [ "$rc" -ne "$want" ]; then
    echo "capi: $name: exit status $rc, expected $want (99: a valgrind error or leak)" >&2
    cat "$TMP/$name.err" >&2
    exit 1
  fi
  echo "  $name: exit status $rc as expected ($((SECONDS - t0)) s)"
}

# The whole match under valgrind takes a minute or more: it runs on the shared library only
# (the static one is built from the same objects, and its map was compared above; its
# spectrum and error paths run under valgrind below).
echo "== capi: valgrind, the level-3 default mesh matched to itself (shared library)"
"$DUOFM" demo --level 3 --out-dir "$TMP/small" >/dev/null 2>&1
"$DUOFM" match "$TMP/small/demo_a.off" "$TMP/small/demo_a.off" --out "$TMP/small_cli.txt" \
  2>/dev/null
for kind in shared; do
  vg "good_$kind" 0 "$TMP/match_$kind" "$TMP/small/demo_a.off" "$TMP/small/demo_a.off" \
    "$TMP/small_$kind.txt"
  cmp "$TMP/small_cli.txt" "$TMP/small_$kind.txt"
done
echo "capi: maps under valgrind identical to duofm match's ($(wc -l <"$TMP/small_cli.txt") lines)"

echo "== capi: valgrind, the spectrum of the level-2 mesh (shared and static library)"
"$DUOFM" demo-mesh --level 2 --out "$TMP/blob2.off" 2>/dev/null
for kind in shared static; do
  mkdir "$TMP/arrays2_$kind"
  vg "spectrum_$kind" 0 "$TMP/spectrum_$kind" "$TMP/blob2.off" "$TMP/arrays2_$kind"
done

echo "== capi: valgrind, bad meshes (shared and static library)"
BAD=$TMP/bad
mkdir -p "$BAD"
printf '\x00\x01garbage\xff\xfe not a mesh' >"$BAD/garbage.off"
: >"$BAD/empty.off"
printf 'OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n' >"$BAD/index.off"
printf 'OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n' \
  >"$BAD/tetrahedron.off"
declare -A EXPECT=(
  [missing]="DUOFM_ERR_IO): cannot read"
  [garbage]="DUOFM_ERR_PARSE): $BAD/garbage.off: OFF parse error"
  [empty]="DUOFM_ERR_PARSE): $BAD/empty.off: OFF parse error"
  [index]="DUOFM_ERR_PARSE): $BAD/index.off: face 0 refers to vertex 7"
  [tetrahedron]="DUOFM_ERR_MESH): $BAD/tetrahedron.off: the mesh has 4 vertices"
)
for kind in shared static; do
  for c in missing garbage empty index tetrahedron; do
    vg "${c}_$kind" 2 "$TMP/match_$kind" "$BAD/$c.off" "$B" "$TMP/bad_map.txt"
    if ! grep -qF "${EXPECT[$c]}" "$TMP/${c}_$kind.err"; then
      echo "capi: ${c}_$kind: the message lacks \"${EXPECT[$c]}\"" >&2
      cat "$TMP/${c}_$kind.err" >&2
      exit 1
    fi
    grep "^match:" "$TMP/${c}_$kind.err" | sed "s/^/    /"
  done
done

echo "== capi: all passed ($SECONDS s)"
