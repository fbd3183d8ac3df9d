#!/usr/bin/env bash
# The whole test suite again, built with clang++ and AddressSanitizer +
# UndefinedBehaviorSanitizer, in a build folder of its own: this is also the
# build that proves rotkit compiles (-Wall -Wextra -Wpedantic) and passes its
# tests with clang as well as with the Release build's g++. Any sanitizer
# report fails the run: UBSan is built not to recover, ASan aborts on its
# first error, LeakSanitizer is on.
# Run after scripts/setup.sh (which installs the packages).
# Usage: scripts/sanitize.sh [BUILD_DIR]   (default: build-asan)
#   SANITIZE_CXX=g++   the same with GCC's sanitizers (clang++ by default)
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build_dir=${1:-$here/build-asan}
jobs=$(nproc 2>/dev/null || echo 2)
cxx=${SANITIZE_CXX:-$(command -v clang++ || command -v clang++-14 || true)}
if [[ -z $cxx ]]; then
  echo "sanitize.sh: clang++ is needed (apt-get install clang libclang-rt-14-dev), or set SANITIZE_CXX=g++" >&2
  exit 2
fi

# UBSan's object-size check is left out: it compares each access with
# __builtin_object_size, which ASan's shadow memory already checks exactly for
# every heap, stack and global object, and at -O1 it cost a sixth of the
# libraries' compile time (clang 14, estimate's icp_covariance.cpp: 35 -> 29 s).
sanitize="-fsanitize=address,undefined -fno-sanitize=object-size -fno-sanitize-recover=undefined -fno-omit-frame-pointer"
# The Python suite runs the instrumented extension inside the uninstrumented
# /usr/bin/python3, which needs the ASan runtime preloaded (and no leak check:
# the interpreter itself keeps its allocations at exit), with libstdc++ beside
# it: the interpreter does not link libstdc++, and ASan's __cxa_throw
# interceptor must find the real one when it starts. clang's shared runtime
# (libclang_rt.asan) carries the UBSan handlers too.
link_flags="-fsanitize=address,undefined"
shared_link_flags="-fsanitize=address,undefined"
module_link_flags=""  # the Python extension: as CMake links it by default, plus lld below
if "$cxx" --version | grep -q clang; then
  asan_runtime="$("$cxx" -print-file-name=libclang_rt.asan-x86_64.so):$("$cxx" -print-file-name=libstdc++.so)"
  # Executables on the shared runtime too (GCC's default), so that one
  # started from a Python test, which inherits the preload, does not carry a
  # second, static ASan runtime (ASan refuses to start then).
  link_flags="$link_flags -shared-libsan -Wl,-rpath,$(dirname "${asan_runtime%%:*}")"
  # lld (Debian's lld) links the instrumented test programs several times
  # faster than GNU ld.
  if command -v ld.lld >/dev/null 2>&1; then
    link_flags="$link_flags -fuse-ld=lld"
    shared_link_flags="$shared_link_flags -fuse-ld=lld"
    module_link_flags="-fuse-ld=lld"
  fi
else
  # GCC 12 warns -Wmaybe-uninitialized inside <regex>'s std::function under the
  # sanitizers' instrumentation (false positives; the Release build has none).
  sanitize="$sanitize -Wno-maybe-uninitialized"
  asan_runtime="$("$cxx" -print-file-name=libasan.so):$("$cxx" -print-file-name=libstdc++.so)"
fi
for lib in ${asan_runtime//:/ }; do
  [[ -f $lib ]] || { echo "sanitize.sh: sanitizer runtime $lib not found (clang: apt-get install libclang-rt-14-dev)" >&2; exit 2; }
done
# The test programs at -O0 (ROTKIT_TEST_COMPILE_OPTIONS), and the front ends
# too (ROTKIT_FRONT_END_COMPILE_OPTIONS: the Python extension and the
# benchmark harness; the libraries and the command line stay at -O1): it halves
# their compile time, the larger part of this build, and what the sanitizers
# check is the same code. Each test program runs as 3 shards
# (ROTKIT_TEST_SHARDS), not one process per test: an instrumented process
# takes ~0.2 s of CPU to start. The Google Benchmark programs off (the Release build compiles them; they run
# no test), which keeps CI within its budget; the benchmark harness that tests
# run (rotkit-bench, bench/accuracy, bench/graph) is built all the same.
source "$here/scripts/generator.sh"
# shellcheck disable=SC2046
cmake $(rotkit_generator "$build_dir") -S "$here" -B "$build_dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER="$cxx" \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" -DCMAKE_CXX_FLAGS="$sanitize" \
  -DCMAKE_EXE_LINKER_FLAGS="$link_flags" -DCMAKE_SHARED_LINKER_FLAGS="$shared_link_flags" -DCMAKE_MODULE_LINKER_FLAGS="$module_link_flags" \
  -DROTKIT_BUILD_TESTS=ON -DROTKIT_BUILD_BENCHMARKS=OFF -DROTKIT_TEST_COMPILE_OPTIONS=-O0 \
  -DROTKIT_FRONT_END_COMPILE_OPTIONS=-O0 -DROTKIT_TEST_SHARDS=3 \
  -DROTKIT_PYTHON_TEST_PRELOAD="$asan_runtime" >/dev/null
cmake --build "$build_dir" -j "$jobs"

export ASAN_OPTIONS=abort_on_error=1:detect_leaks=1:check_initialization_order=1:strict_init_order=1:detect_stack_use_after_return=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
cd "$build_dir"
# The install tests are left to the Release suite: they check packaging
# (install rules, the exported CMake package, pip), not memory safety, and
# the consumers' builds take minutes under the sanitizers.
ctest --output-on-failure -j "$jobs" -E '^(install_.*|python_pip_install)$'
