#!/usr/bin/env bash
# The whole test suite again, built with AddressSanitizer + UndefinedBehaviorSanitizer
# (g++), in a build folder of its own. Any sanitizer report fails the run: UBSan is
# built not to recover, ASan aborts on its first error, LeakSanitizer is on.
# Run after scripts/setup.sh (which installs the packages).
# Usage: scripts/sanitize.sh [BUILD_DIR]   (default: build-asan)
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build_dir=${1:-$here/build-asan}
jobs=$(nproc 2>/dev/null || echo 2)

# GCC 12 warns -Wmaybe-uninitialized inside <regex>'s std::function under the
# sanitizers' instrumentation (false positives; the Release build has none).
sanitize="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -Wno-maybe-uninitialized"
# The Python suite runs the instrumented extension inside the uninstrumented
# /usr/bin/python3, which needs the ASan runtime preloaded (and no leak check:
# the interpreter itself keeps its allocations at exit), with libstdc++ beside
# it: the interpreter does not link libstdc++, and ASan's __cxa_throw
# interceptor must find the real one when it starts.
asan_runtime="$(g++ -print-file-name=libasan.so):$(g++ -print-file-name=libstdc++.so)"
cmake -S "$here" -B "$build_dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" -DCMAKE_CXX_FLAGS="$sanitize" \
  -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" \
  -DCMAKE_SHARED_LINKER_FLAGS="-fsanitize=address,undefined" \
  -DROTKIT_BUILD_TESTS=ON -DROTKIT_BUILD_BENCHMARKS=OFF \
  -DROTKIT_PYTHON_TEST_PRELOAD="$asan_runtime" >/dev/null
cmake --build "$build_dir" -j "$jobs"

export ASAN_OPTIONS=abort_on_error=1:detect_leaks=1:check_initialization_order=1:strict_init_order=1:detect_stack_use_after_return=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
cd "$build_dir"
ctest --output-on-failure -j "$jobs"
