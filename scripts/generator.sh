# Sourced by the build scripts: rotkit_generator BUILD_DIR prints the CMake
# generator arguments for a build folder. A new folder gets Ninja when it is
# installed (ninja-build, scripts/debian-packages.txt): it schedules compiles
# and links of all targets over both cores at once, where make's per-target
# recursion leaves a core idle at every target's link; a folder configured
# before keeps its generator (CMake refuses to switch one).
rotkit_generator() {
  if [[ ! -f $1/CMakeCache.txt ]] && command -v ninja >/dev/null 2>&1; then
    echo "-G Ninja"
  fi
}
