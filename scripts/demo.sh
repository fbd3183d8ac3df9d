#!/usr/bin/env bash
# Set up (missing Debian packages, Release build), then run rotkit's main job
# on the bundled BROAD excerpt: average the optical orientation readings of
# every still segment with every method, and compare the accelerometer +
# magnetometer attitude (Wahba) with them.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build_dir=${BUILD_DIR:-$here/build}
"$here/scripts/setup.sh" "$build_dir"
"$build_dir/cli/rotkit" still-segments --format broad "$here/data/samples/broad_trial05_excerpt.csv"
