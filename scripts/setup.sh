#!/usr/bin/env bash
# Installs the Debian packages rotkit needs that are missing (run as root on
# Debian 12), then configures and builds rotkit in Release with tests.
# Usage: scripts/setup.sh [BUILD_DIR [TARGET...]]   (default: build, every target)
# With TARGETs only those are built (scripts/demo.sh builds `rotkit` first);
# without, everything (libraries, tool, tests, benchmarks, Python package).
#   ROTKIT_BUILD_BENCHMARKS=OFF   leave out the Google Benchmark programs
#                                 (the test command: no test runs them)
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build_dir=${1:-$here/build}
targets=("${@:2}")

missing=()
while read -r pkg; do
  [[ -z $pkg || $pkg == \#* ]] && continue
  dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || missing+=("$pkg")
done < "$here/scripts/debian-packages.txt"
if (( ${#missing[@]} )); then
  echo "setup: installing ${missing[*]}"
  if [[ $(id -u) -ne 0 ]]; then
    echo "setup: missing packages and not root; run: sudo apt-get install ${missing[*]}" >&2
    exit 1
  fi
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

jobs=$(nproc 2>/dev/null || echo 2)
source "$here/scripts/generator.sh"
# shellcheck disable=SC2046
cmake $(rotkit_generator "$build_dir") -S "$here" -B "$build_dir" -DCMAKE_BUILD_TYPE=Release -DROTKIT_BUILD_TESTS=ON \
  -DROTKIT_BUILD_BENCHMARKS="${ROTKIT_BUILD_BENCHMARKS:-ON}" >/dev/null
if (( ${#targets[@]} )); then
  cmake --build "$build_dir" -j "$jobs" --target "${targets[@]}"
else
  cmake --build "$build_dir" -j "$jobs"
fi
