#!/usr/bin/env bash
# Set up (missing Debian packages, Release build with tests, g++), then run
# the whole test suite; compile the architecture-dependent library sources for aarch64 (object files, the
# cross toolchain); then the same suite built with clang++ and
# AddressSanitizer + UndefinedBehaviorSanitizer, and every fuzz harness for a
# fixed budget.
# This is what CI runs (.ci/run).
#   ROTKIT_TEST_PLAIN_ONLY=1   only the Release suite (a few minutes)
#   ROTKIT_FUZZ_SECONDS=N      seconds per fuzz harness (default 6; CI's budget: 16 harnesses, 2 at a time, 48 s)
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build_dir=${BUILD_DIR:-$here/build}
jobs=$(nproc 2>/dev/null || echo 2)
logs=$(mktemp -d)
trap 'rm -rf "$logs"' EXIT

stage() { printf '\n==== %s (%s)\n' "$1" "$(date -u +%H:%M:%S)"; }
# ctest's closing line, kept for the summary at the end.
run_ctest() {
  local dir=$1 name=$2
  (cd "$dir" && ctest --output-on-failure -j "$jobs") | tee "$logs/$name"
  return "${PIPESTATUS[0]}"
}

stage "Release build and test suite"
# Without the Google Benchmark programs (rotkit_bench_core, _estimate, ...):
# no test runs them, and they are ~60 s of the build's compile time. The
# main command (scripts/demo.sh) and `rotkit bench speed` build them; the
# bench harness rotkit-bench and its tests are built either way.
ROTKIT_BUILD_BENCHMARKS=OFF "$here/scripts/setup.sh" "$build_dir"
run_ctest "$build_dir" release

if [[ ${ROTKIT_TEST_PLAIN_ONLY:-0} != 1 ]]; then
  stage "aarch64 cross-compile of the architecture-dependent sources of core, data, average, estimate (object files)"
  "$here/scripts/cross_aarch64.sh" "${CROSS_BUILD_DIR:-$here/build-aarch64}"
  stage "clang++ AddressSanitizer + UndefinedBehaviorSanitizer build and test suite"
  "$here/scripts/sanitize.sh" "${ASAN_BUILD_DIR:-$here/build-asan}" | tee "$logs/asan"
  stage "fuzzing (${ROTKIT_FUZZ_SECONDS:-6} s per harness)"
  "$here/scripts/fuzz.sh" "${ROTKIT_FUZZ_SECONDS:-6}" "${FUZZ_BUILD_DIR:-$here/build-fuzz}"
fi

# One closing line over every ctest run above (each has printed its own).
passed=0 failed=0
for f in "$logs"/*; do
  line=$(grep -E '^[0-9]+% tests passed, [0-9]+ tests failed out of [0-9]+' "$f" | tail -n 1) || continue
  total=$(sed -E 's/.* out of ([0-9]+).*/\1/' <<<"$line")
  bad=$(sed -E 's/.* ([0-9]+) tests failed.*/\1/' <<<"$line")
  passed=$((passed + total - bad)) failed=$((failed + bad))
done
stage "done"
echo "suites: $passed passed, $failed failed"
