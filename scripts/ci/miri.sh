#!/usr/bin/env bash
# miri over the project's unsafe code, on a subset that finishes in a few minutes on 2 cores:
# the GEMM micro-kernels (portable and AVX2+FMA), the Lanczos kernels, the LDLᴴ factorisation
# and solves (unchecked indexing), the sparse products, and the CLI's allocator wrapper
# (src/heap.rs). The full list, and the AVX-512 run, are in fuzz/README.md. The CRC-32's
# PCLMULQDQ folding is compiled out under miri (miri has no carry-less multiply); its test
# against the table-driven definition runs in `cargo test`.
#
# Under miri, `is_x86_feature_detected!` reports the compile-time target features only, so the
# kernel tests are built with +avx2,+fma: the GEMM tests then run every available micro-kernel
# (AVX2+FMA and portable), and the Lanczos tests the AVX2/FMA kernels and the portable ones.
# libm's x86-64 `sqrt` is inline assembly that miri cannot run: the `soft-float` feature.
set -euo pipefail
cd "$(dirname "$0")/../.."
export CARGO_TERM_COLOR=never PROPTEST_CASES=2 MIRIFLAGS=-Zmiri-disable-isolation

rustup toolchain list | grep -q '^nightly' || rustup toolchain install nightly --profile minimal
rustup component add --toolchain nightly miri rust-src
cargo +nightly miri setup

# Two groups of kernel tests, run side by side (miri interprets on one core); each line of
# test names is one group.
KERNEL_GROUPS=("dense::gemm sparse::ldlt::tests::real_definite"
  "eigen::kernels nn::spmm sparse::ldlt::tests::indefinite")
kernel_miri() {
  RUSTFLAGS="-Ctarget-feature=+avx2,+fma" CARGO_TARGET_DIR=target/miri-avx2 \
    cargo +nightly miri test -p duofm-kernel --features soft-float --lib "$@"
}

echo "== miri: kernel (AVX2+FMA and portable kernels)"
kernel_miri --no-run
LOGS=$(mktemp -d)
pids=()
for g in "${!KERNEL_GROUPS[@]}"; do
  # shellcheck disable=SC2086 # one word per test name
  kernel_miri -- ${KERNEL_GROUPS[$g]} >"$LOGS/$g.log" 2>&1 &
  pids+=($!)
done
failed=0
for g in "${!KERNEL_GROUPS[@]}"; do
  wait "${pids[$g]}" || failed=1
  cat "$LOGS/$g.log"
done
[ "$failed" = 0 ] || { echo "== miri: a kernel test failed (above)" >&2; exit 1; }

echo "== miri: the CLI's allocator wrapper"
cargo +nightly miri test -p duofm --bin duofm -- heap::

echo "== miri: all passed"
