#!/usr/bin/env bash
# Builds rotkit's libFuzzer harnesses (tests/fuzz) with clang and runs each for
# a time budget; exits non-zero on any crash, leak, timeout or out-of-memory,
# printing the path of the input that caused it.
#
#   scripts/fuzz.sh [SECONDS_PER_TARGET (20)] [BUILD_DIR (build-fuzz)]
#
# tests/fuzz is configured as a project of its own (only Eigen and zlib are
# needed; the top-level CMakeLists reaches tests/ only with the GoogleTest
# suite on). Seed corpora are made afresh under BUILD_DIR/seeds from
# tests/data/malformed, a few well-formed records per format written below,
# the committed regressions (tests/fuzz/regressions/<target>) and small slices
# of ../shared/data when it is there; nothing is copied into the repository.
# New inputs the fuzzer finds go to BUILD_DIR/corpus/<target> (kept between
# runs), crashers to BUILD_DIR/artifacts/<target>/.
# Targets run two at a time (or nproc): 15 targets at 20 s take ~2.5 min
# after the build.
set -euo pipefail

SECONDS_PER_TARGET="${1:-20}"
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${2:-build-fuzz}"
case "$BUILD_DIR" in /*) ;; *) BUILD_DIR="$ROOT/$BUILD_DIR" ;; esac
SHARED="$ROOT/../shared/data"
JOBS="$(nproc 2>/dev/null || echo 2)"

CXX_COMPILER="${CXX_FUZZ:-$(command -v clang++ || command -v clang++-14 || true)}"
C_COMPILER="${CC_FUZZ:-$(command -v clang || command -v clang-14 || true)}"
if [[ -z "$CXX_COMPILER" || -z "$C_COMPILER" ]]; then
  echo "fuzz.sh: clang and clang++ are needed (apt-get install clang libclang-rt-14-dev)" >&2
  exit 2
fi

launcher=()
if command -v ccache >/dev/null 2>&1; then launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache); fi

echo "== configure and build ($BUILD_DIR)"
mkdir -p "$BUILD_DIR"
source "$ROOT/scripts/generator.sh"
# shellcheck disable=SC2046
# -O1 -g1 (line tables), as the sanitizer build: a third quicker to compile
# than RelWithDebInfo's -O2 -g, with symbolized stack traces all the same.
cmake $(rotkit_generator "$BUILD_DIR") -S "$ROOT/tests/fuzz" -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -g1" \
  -DCMAKE_CXX_COMPILER="$CXX_COMPILER" -DCMAKE_C_COMPILER="$C_COMPILER" "${launcher[@]}" >"$BUILD_DIR/configure.log" 2>&1 ||
  { cat "$BUILD_DIR/configure.log" >&2; exit 1; }
cmake --build "$BUILD_DIR" -j"$JOBS" --target rotkit_fuzzers

TARGETS=(rotation_csv rotation_tum rotation_euroc rotation_kitti rotation_colmap rotation_g2o rotation_toro
         rotation_egs broad cloud_xyz cloud_pcd cloud_ply lzf number_table number_parser cli_args)

# ---- seeds -------------------------------------------------------------------
SEEDS="$BUILD_DIR/seeds"
rm -rf "$SEEDS"
for t in "${TARGETS[@]}"; do mkdir -p "$SEEDS/$t" "$BUILD_DIR/corpus/$t" "$BUILD_DIR/artifacts/$t"; done

# seed TARGET NAME: standard input becomes one seed file.
seed() { cat >"$SEEDS/$1/$2"; }
# slice TARGET NAME FILE [LINES]: the first lines of a (possibly gzipped) file.
slice() {
  local target="$1" name="$2" file="$3" lines="${4:-30}"
  [[ -r "$file" ]] || return 0
  case "$file" in
    *.gz) { zcat "$file" 2>/dev/null || true; } | head -n "$lines" >"$SEEDS/$target/$name" ;;
    *) head -n "$lines" "$file" >"$SEEDS/$target/$name" ;;
  esac
}

MAL="$ROOT/tests/data/malformed"
copy_malformed() {  # copy_malformed TARGET PREFIX...
  local target="$1"; shift
  for prefix in "$@"; do
    for f in "$MAL/$prefix"_*; do
      [[ -f "$f" && "$f" != *.gz ]] && cp "$f" "$SEEDS/$target/malformed_$(basename "$f")"
    done
  done
  return 0
}
copy_malformed rotation_csv csv
copy_malformed rotation_tum tum
copy_malformed rotation_euroc euroc
copy_malformed rotation_kitti kitti
copy_malformed rotation_colmap colmap
copy_malformed rotation_g2o g2o
copy_malformed rotation_toro toro
copy_malformed rotation_egs egs
copy_malformed broad broad
copy_malformed cloud_xyz xyz
copy_malformed cloud_pcd pcd
copy_malformed cloud_ply ply
copy_malformed number_table csv xyz tum

seed rotation_csv good.csv <<'EOF'
# w,x,y,z
1,0,0,0
0.7071067811865476,0.7071067811865476,0,0
0.5,0.5,0.5,0.5,2.5
EOF
printf '\xEF\xBB\xBFw,x,y,z\r\n1,0,0,0\r\n \t\r\r\n0,0,0,1\r\n' | seed rotation_csv bom_crlf.csv
seed rotation_tum good.txt <<'EOF'
# timestamp tx ty tz qx qy qz qw
1305031102.175304 1.3405 0.6266 1.6575 0.6574 0.6126 -0.2949 -0.3248
1305031102.211214 1.3303 0.6256 1.6464 0.6579 0.6161 -0.2932 -0.3189
EOF
seed rotation_euroc good.csv <<'EOF'
#timestamp,p_RS_R_x [m],p_RS_R_y [m],p_RS_R_z [m],q_RS_w [],q_RS_x [],q_RS_y [],q_RS_z []
1403715273262142976,0.878612,2.142470,0.947262,0.060514,-0.828459,-0.058956,-0.553641
9223372036854775807,0,0,0,1,0,0,0
EOF
seed rotation_kitti good.txt <<'EOF'
1.000000e+00 9.043680e-12 2.326809e-11 5.551115e-17 9.043683e-12 1.000000e+00 2.392370e-10 3.330669e-16 2.326810e-11 2.392370e-10 9.999999e-01 -4.440892e-16
9.999978e-01 5.272628e-04 -2.066935e-03 -4.690294e-02 -5.296506e-04 9.999992e-01 -1.154865e-03 -2.839928e-02 2.066324e-03 1.155958e-03 9.999971e-01 8.586941e-01
EOF
seed rotation_colmap good.txt <<'EOF'
# Image list with two lines of data per image:
#   IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME
#   POINTS2D[] as (X, Y, POINT3D_ID)
1 0.851773 0.0165051 0.503764 -0.142941 -0.737434 1.02973 3.74354 1 P1180141.JPG
2362.39 248.498 58396 1784.7 268.254 59027 1784.7 268.254 -1
2 0.851773 0.0165051 0.503764 -0.142941 -0.737434 1.02973 3.74354 1 a name with spaces.jpg

EOF
seed rotation_g2o good.g2o <<'EOF'
VERTEX_SE3:QUAT 0 0 0 0 0 0 0 1
VERTEX_SE3:QUAT 1 1 0 0 0 0 0.7071067811865476 0.7071067811865476
EDGE_SE3:QUAT 0 1 1 0 0 0 0 0.7071067811865476 0.7071067811865476 1 0 0 0 0 0 1 0 0 0 0 1 0 0 0 4 0 0 4 0 4
FIX 0
EOF
seed rotation_toro good.txt <<'EOF'
VERTEX3 0 0 0 0 0 0 0
VERTEX3 1 1 0 0 0.1 -0.2 1.5707963267948966
EDGE3 0 1 1 0 0 0.1 -0.2 1.5707963267948966 1 0 0 0 0 0 1 0 0 0 0 1 0 0 0 1 0 0 1 0 1
EOF
seed rotation_egs good.txt <<'EOF'
0 1 1 0 0 0 1 0 0 0 1 0 0 1
1 2 0 -1 0 1 0 0 0 0 1 0.5 0.5 0
EOF
slice broad excerpt.csv "$ROOT/data/samples/broad_trial05_excerpt.csv" 20
cp "$SEEDS/broad/excerpt.csv" "$SEEDS/number_table/broad_excerpt.csv"
seed cloud_xyz good.xyz <<'EOF'
# x y z
0 0 0
1 2 3 0.5
-1e-3,2.5e2,7
EOF
seed cloud_pcd good.pcd <<'EOF'
# .PCD v0.7 - Point Cloud Data file format
VERSION 0.7
FIELDS x y z rgb
SIZE 4 4 4 4
TYPE F F F F
COUNT 1 1 1 1
WIDTH 3
HEIGHT 1
VIEWPOINT 0 0 0 1 0 0 0
POINTS 3
DATA ascii
0.1 0.2 0.3 4.2108e+06
nan nan nan 0
1 2 3 4.2108e+06
EOF
seed cloud_ply good.ply <<'EOF'
ply
format ascii 1.0
comment a cube corner
element vertex 3
property float x
property float y
property float z
element face 1
property list uchar int vertex_indices
end_header
0 0 0
1 0 0
0 1 0
3 0 1 2
EOF
# Binary point clouds: PCD binary and binary_compressed (a literal run and
# a back-reference), PLY in both byte orders with an element before the
# vertices; and LZF streams (two size bytes, then the stream).
pcd_head() {  # pcd_head FIELDS SIZE TYPE COUNT N DATA
  printf 'VERSION 0.7\nFIELDS %s\nSIZE %s\nTYPE %s\nCOUNT %s\nWIDTH %s\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS %s\nDATA %s\n' \
    "$1" "$2" "$3" "$4" "$5" "$5" "$6"
}
{ pcd_head "x y z _ normal_x normal_y normal_z" "4 4 4 1 4 4 4" "F F F U F F F" "1 1 1 2 1 1 1" 2 binary
  printf '\x00\x00\x80\x3f\x00\x00\x00\x40\x00\x00\x40\x40\xaa\xbb\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x80\x3f'
  printf '\x00\x00\xc0\x7f\x00\x00\xc0\x7f\x00\x00\xc0\x7f\xaa\xbb\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x80\x3f'
} | seed cloud_pcd binary.pcd
{ pcd_head "x y z" "8 2 1" "F I U" "1 1 1" 1 binary; printf '\x00\x00\x00\x00\x00\x00\xf0\x3f\xff\xff\x07'; } |
  seed cloud_pcd binary_types.pcd
{ pcd_head "x y z" "4 4 4" "F F F" "1 1 1" 2 binary_compressed
  printf '\x0f\x00\x00\x00\x18\x00\x00\x00\x03\x00\x00\x80\x3f\xe0\x03\x03\x03\x00\x00\x00\x40\x40\x03'
} | seed cloud_pcd compressed.pcd
{ printf 'ply\nformat binary_big_endian 1.0\nelement material 1\nproperty list uchar int ids\n'
  printf 'element vertex 1\nproperty float x\nproperty float y\nproperty float z\nproperty short nx\n'
  printf 'property short ny\nproperty short nz\nend_header\n'
  printf '\x01\x00\x00\x00\x07\x3f\x80\x00\x00\x40\x00\x00\x00\x40\x40\x00\x00\x00\x00\x00\x00\x00\x01'
} | seed cloud_ply big_endian.ply
{ printf 'ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty double x\nproperty double y\n'
  printf 'property double z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n'
  printf '\x00\x00\x00\x00\x00\x00\xf0\x3f\x00\x00\x00\x00\x00\x00\x00\x40\x00\x00\x00\x00\x00\x00\x08\x40'
  printf '\x03\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00'
} | seed cloud_ply little_endian.ply
printf '\x00\x18\x03\x00\x00\x80\x3f\xe0\x03\x03\x03\x00\x00\x00\x40\x40\x03' | seed lzf runs_and_references
printf '\x01\x08\x00a\xe0\xff\x00' | seed lzf long_reference
seed number_table good.txt <<'EOF'
a,b,c
1,2,3
4 5 6
7,,8
1e308 -1e-320 +5
EOF
printf '1.5\n' | seed number_parser decimal
printf '%s' '-2.5e-310' | seed number_parser denormal
printf '%s' '+inf' | seed number_parser inf
printf '%s' 'nan(abc)' | seed number_parser nan
printf '%s' '9223372036854775807' | seed number_parser int64_max
printf '%s' '-9223372036854775809' | seed number_parser int64_below
printf '%s' '18446744073709551616' | seed number_parser uint64_past
printf 'in.csv\0--format\0tum\0--n\0007\0-o\0out.csv' | seed cli_args typical
printf '%s' '--noise-deg=1e300' | seed cli_args inline
printf -- '-o\0--weights\0a\0b' | seed cli_args flags

# Slices of the real data (absent in some checkouts).
slice rotation_tum freiburg.txt "$SHARED/trajectories/freiburg1_xyz-groundtruth.txt"
slice rotation_euroc v102.csv "$SHARED/trajectories/V102_groundtruth.csv"
slice rotation_kitti kitti.txt "$SHARED/trajectories/KITTI_00_gt.txt"
slice rotation_g2o garage.g2o "$SHARED/pose-graphs/parking-garage.g2o" 40
slice rotation_g2o cycle.g2o "$SHARED/rotation-graphs/cycle20_0.5_SO3.g2o" 40
slice rotation_toro sphere.txt "$SHARED/pose-graphs/sphere2500_toro.txt" 40
for f in "$SHARED"/rotation-graphs/1dsfm-*/*; do
  case "$f" in *EGs*|*egs*) slice rotation_egs "$(basename "$f")" "$f" 20 ;; esac
done
slice broad trial05.csv "$SHARED/broad/05_undisturbed_slow_rotation_with_breaks_B.csv.gz" 30
slice cloud_pcd bunny.pcd "$SHARED/point-clouds/bunny.pcd" 40
slice cloud_xyz bunny_rows.xyz <(tail -n 20 "$SHARED/point-clouds/bunny.pcd" 2>/dev/null || true) 20

# The committed regressions: every one is replayed first.
for t in "${TARGETS[@]}"; do
  if [[ -d "$ROOT/tests/fuzz/regressions/$t" ]]; then
    find "$ROOT/tests/fuzz/regressions/$t" -type f -exec cp {} "$SEEDS/$t/" \;
  fi
done

# ---- run ---------------------------------------------------------------------
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:symbolize=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
LOGS="$BUILD_DIR/logs"
mkdir -p "$LOGS"

run_target() {
  local t="$1"
  # TMPDIR: the harnesses' scratch files stay under the build directory.
  mkdir -p "$BUILD_DIR/tmp/$t"
  local rc=0
  TMPDIR="$BUILD_DIR/tmp/$t" "$BUILD_DIR/fuzz_$t" -max_total_time="$SECONDS_PER_TARGET" -rss_limit_mb=2048 -timeout=10 \
    -print_final_stats=1 -artifact_prefix="$BUILD_DIR/artifacts/$t/" -dict="$ROOT/tests/fuzz/rotkit.dict" \
    "$BUILD_DIR/corpus/$t" "$SEEDS/$t" >"$LOGS/$t.log" 2>&1 || rc=$?
  echo "$rc" >"$LOGS/$t.rc"
}

echo "== fuzzing ${#TARGETS[@]} targets, ${SECONDS_PER_TARGET} s each, $JOBS at a time"
failed=()
running=0
for t in "${TARGETS[@]}"; do
  rm -f "$BUILD_DIR/artifacts/$t"/* "$LOGS/$t.rc"
  run_target "$t" &
  running=$((running + 1))
  if (( running >= JOBS )); then
    wait -n || true
    running=$((running - 1))
  fi
done
wait || true

for t in "${TARGETS[@]}"; do
  status="$(cat "$LOGS/$t.rc" 2>/dev/null || echo missing)"
  artifacts=$(find "$BUILD_DIR/artifacts/$t" -type f 2>/dev/null)
  if [[ "$status" != 0 || -n "$artifacts" ]] ||
     grep -q "ERROR: libFuzzer\|SUMMARY: \(Address\|Leak\|Undefined\)Sanitizer\|rotkit fuzz property broken" "$LOGS/$t.log"; then
    failed+=("$t")
    echo "FAIL $t (exit $status, log $LOGS/$t.log)"
    grep -m3 "ERROR: \|rotkit fuzz property broken\|runtime error" "$LOGS/$t.log" | sed 's/^/    /' || true
    for a in $artifacts; do echo "    input: $a"; done
  else
    runs=$(grep -o "stat::number_of_executed_units: *[0-9]*" "$LOGS/$t.log" | grep -o "[0-9]*$" || echo "?")
    echo "ok   $t ($runs runs)"
  fi
done

if (( ${#failed[@]} > 0 )); then
  echo "fuzz.sh: ${#failed[@]} target(s) failed: ${failed[*]}" >&2
  echo "Reproduce with: $BUILD_DIR/fuzz_<target> <input>; keep the input under tests/fuzz/regressions/<target>/" >&2
  exit 1
fi
echo "fuzz.sh: all ${#TARGETS[@]} targets ran ${SECONDS_PER_TARGET} s without a finding"
