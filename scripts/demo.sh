#!/usr/bin/env bash
# Set up (missing Debian packages, Release build of the `rotkit` tool alone),
# then run rotkit's main job on the bundled BROAD excerpt: average the optical
# orientation readings of every still segment with every method, and compare
# the accelerometer + magnetometer attitude (Wahba) with them. The rest of the
# build (tests, benchmarks, Python package) follows the main job, so the answer
# comes first; ROTKIT_DEMO_ONLY=1 stops after the main job.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build_dir=${BUILD_DIR:-$here/build}
"$here/scripts/setup.sh" "$build_dir" rotkit
"$build_dir/cli/rotkit" still-segments --format broad "$here/data/samples/broad_trial05_excerpt.csv"
if [[ ${ROTKIT_DEMO_ONLY:-0} == 1 ]]; then
  exit 0
fi
echo
echo "demo: the main job is done; now building the rest (tests, benchmarks, Python package) in $build_dir"
echo "demo: interrupting is safe: \`cmake --build $build_dir\` resumes where it stopped"
cmake --build "$build_dir" -j "$(nproc 2>/dev/null || echo 2)"
