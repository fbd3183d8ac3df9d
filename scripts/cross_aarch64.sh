#!/usr/bin/env bash
# Cross-compiles the library sources of core, data, average and estimate that carry architecture-dependent code (all of them with CROSS_ALL=1) for
# aarch64 to object files, with Debian's cross toolchain (g++-aarch64-linux-gnu,
# scripts/debian-packages.txt), then syntax-checks them with clang for the
# same target: the SIMD kernels (core's simd_dispatch.h) must compile where
# x86 is not. Only compiles (nothing is linked or run): Eigen, Ceres, OpenGV
# and zlib headers are architecture-independent, so the host's are used, after
# the cross toolchain's own system headers (-idirafter).
# Usage: scripts/cross_aarch64.sh [OUT_DIR]   (default: build-aarch64)
#   CROSS_CXX=...   the cross compiler (default aarch64-linux-gnu-g++)
#   CROSS_CLANG=0   skip the clang --target=aarch64 syntax check
#   CROSS_OPT=-O2   optimization of the objects (default -O0: this checks that
#                   the code compiles for the target, and -O0 is the quickest)
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
out=${1:-$here/build-aarch64}
case "$out" in /*) ;; *) out="$PWD/$out" ;; esac
jobs=$(nproc 2>/dev/null || echo 2)
cross=${CROSS_CXX:-aarch64-linux-gnu-g++}
if ! command -v "$cross" >/dev/null; then
  echo "cross_aarch64.sh: $cross is missing (apt-get install g++-aarch64-linux-gnu)" >&2
  exit 2
fi
clang=""
if [[ ${CROSS_CLANG:-1} != 0 ]]; then clang=$(command -v clang++ || command -v clang++-14 || true); fi

launcher=()
if command -v ccache >/dev/null 2>&1; then launcher=(ccache); fi
flags=(-std=c++17 "${CROSS_OPT:--O0}" -Wall -Wextra -Wpedantic -Wno-psabi -Werror=return-type -isystem /usr/include/eigen3 -idirafter /usr/include
       -DNDEBUG -DROTKIT_DATA_HAVE_ZLIB=1)
for module in core data average estimate; do
  flags+=(-I"$here/$module/include" -I"$here/$module/src")
done

mapfile -t sources < <(cd "$here" && find core/src data/src average/src estimate/src -name '*.cpp' | sort)
# By default (CI) only the sources that carry architecture-dependent code: the
# ones that name intrinsics, architecture macros, the SIMD dispatch or long
# double/__float128, or include a header that does (found afresh each run, so
# a new SIMD file is checked without editing this list). The rest is plain
# C++17 that the Release and clang builds already compile.
# CROSS_ALL=1 compiles every source.
if [[ ${CROSS_ALL:-0} != 1 ]]; then
  arch_pattern='immintrin|arm_neon|simd_dispatch|residual_kernels|__AVX|__SSE|__x86_64__|__aarch64__|__ARM_NEON|__float128|long double'
  mapfile -t arch_headers < <(cd "$here" && grep -rlE "$arch_pattern" core data average estimate --include='*.h' |
                               xargs -r -n1 basename | sort -u)
  include_pattern=$arch_pattern
  for h in "${arch_headers[@]}"; do include_pattern+="|[/\"]${h//./\\.}\""; done
  selected=()
  for src in "${sources[@]}"; do
    if grep -qE "$include_pattern" "$here/$src"; then selected+=("$src"); fi
  done
  echo "== aarch64: ${#selected[@]} of ${#sources[@]} sources carry architecture-dependent code (CROSS_ALL=1: all)"
  sources=("${selected[@]}")
fi
mkdir -p "$out"
rm -f "$out"/*.log
echo "== aarch64: ${#sources[@]} sources with $cross${clang:+, then clang --target=aarch64-linux-gnu -fsyntax-only}"

# compile LOG COMMAND...: one source, its diagnostics kept in LOG.
compile() {
  local log=$1; shift
  if ! "$@" >"$log" 2>&1; then
    echo "FAIL: $*" >"$log.failed"
  fi
}
running=0
for src in "${sources[@]}"; do
  name=${src//\//_}
  compile "$out/${name%.cpp}.gcc.log" "${launcher[@]}" "$cross" "${flags[@]}" -c "$here/$src" -o "$out/${name%.cpp}.o" &
  running=$((running + 1))
  if (( running >= jobs )); then wait -n || true; running=$((running - 1)); fi
  if [[ -n $clang ]]; then
    compile "$out/${name%.cpp}.clang.log" "$clang" --target=aarch64-linux-gnu "${flags[@]}" -fsyntax-only "$here/$src" &
    running=$((running + 1))
    if (( running >= jobs )); then wait -n || true; running=$((running - 1)); fi
  fi
done
wait

failed=0
for log in "$out"/*.log; do
  if [[ -e $log.failed ]]; then
    failed=$((failed + 1))
    cat "$log.failed"
    head -n 30 "$log"
  elif grep -q "warning:" "$log"; then
    echo "warnings in $(basename "$log"):"
    grep -A3 "warning:" "$log" | head -n 20
  fi
done
rm -f "$out"/*.failed
objects=$(find "$out" -name '*.o' | wc -l)
if (( failed > 0 )); then
  echo "cross_aarch64.sh: $failed compile(s) failed" >&2
  exit 1
fi
file "$out/$(ls "$out" | grep '\.o$' | head -n 1)" | sed 's/^/  /'
echo "cross_aarch64.sh: ${#sources[@]} sources compiled for aarch64 ($objects objects${clang:+, clang syntax check too})"
