#!/usr/bin/env bash
# Peak resident memory of reading a 10-million-row rotation CSV, measured
# with GNU time (apt-get install time). The file is generated in a scratch
# directory (about 0.8 GB) and deleted afterwards; it is never committed.
#
#   tests/data/measure_csv_rss.sh BUILD_DIR [ROWS]
#
# Prints the peak RSS of (1) the bare reader (read_rotations_rss) and (2)
# `rotkit convert --from quat --to quat` streaming the file to /dev/null, and,
# for scale, of the same reader on a 1000-row file: bounded memory means the
# figures do not grow with the number of rows.
set -euo pipefail
build=${1:?usage: measure_csv_rss.sh BUILD_DIR [ROWS]}
rows=${2:-10000000}
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
rss() {  # peak RSS in kB of the command
  /usr/bin/time -v "$@" 2>"$scratch/time.txt" >/dev/null
  awk -F: '/Maximum resident set size/ {gsub(/ /, "", $2); print $2}' "$scratch/time.txt"
}
"$build/cli/rotkit" generate orientations --n "$rows" --noise-deg 2 --seed 1 -o "$scratch/big.csv"
"$build/cli/rotkit" generate orientations --n 1000 --noise-deg 2 --seed 1 -o "$scratch/small.csv"
size=$(du -h "$scratch/big.csv" | cut -f1)
small=$(rss "$build/tests/data/read_rotations_rss" "$scratch/small.csv")
start=$(date +%s.%N)
big=$(rss "$build/tests/data/read_rotations_rss" "$scratch/big.csv")
end=$(date +%s.%N)
conv=$(rss "$build/cli/rotkit" convert --from quat --to quat "$scratch/big.csv")
echo "rows=$rows file=$size"
echo "read_rotations_rss: peak RSS ${big} kB for $rows rows (${small} kB for 1000 rows), $(echo "$end - $start" | bc) s"
echo "rotkit convert (read + write to /dev/null): peak RSS ${conv} kB"
