#!/usr/bin/env bash
# Set up (missing Debian packages, Release build with tests), then run the
# whole test suite. This is what CI runs (.ci/run).
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build_dir=${BUILD_DIR:-$here/build}
"$here/scripts/setup.sh" "$build_dir"
cd "$build_dir"
ctest --output-on-failure -j "$(nproc 2>/dev/null || echo 2)"
