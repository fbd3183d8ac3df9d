# libFuzzer harnesses of rotkit's readers, writers and option parser
# (fuzz_targets.h lists them). Built only with ROTKIT_BUILD_FUZZERS=ON and
# clang (libFuzzer is clang's); scripts/fuzz.sh builds and runs them.
#
# Two ways in:
# - as a project of its own, `cmake -S tests/fuzz` (what scripts/fuzz.sh
#   does): only Eigen (and zlib) are needed, not Ceres, OpenGV or GoogleTest,
#   and nothing but the fuzzers is configured;
# - from rotkit's tests/ (ROTKIT_BUILD_TESTS=ON) with -DROTKIT_BUILD_FUZZERS=ON.
# Either way the harnesses link their own sanitized copies of the core and
# data sources (rotkit_fuzz_libs, compiled with
# -fsanitize=fuzzer-no-link,address,undefined), so that the ordinary
# rotkit::core / rotkit::data and the tests built from them are untouched.
cmake_minimum_required(VERSION 3.16)

if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  project(rotkit_fuzz LANGUAGES C CXX)
  set(CMAKE_CXX_STANDARD 17)
  set(CMAKE_CXX_STANDARD_REQUIRED ON)
  set(CMAKE_CXX_EXTENSIONS OFF)
  if(NOT CMAKE_BUILD_TYPE)
    set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
  endif()
  set(ROTKIT_BUILD_FUZZERS ON)
  get_filename_component(ROTKIT_FUZZ_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../.. ABSOLUTE)
  find_package(Eigen3 3.4 REQUIRED NO_MODULE)
else()
  option(ROTKIT_BUILD_FUZZERS "Build the libFuzzer harnesses (clang only)" OFF)
  set(ROTKIT_FUZZ_ROOT ${PROJECT_SOURCE_DIR})
endif()

if(NOT ROTKIT_BUILD_FUZZERS)
  return()
endif()
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(WARNING "rotkit fuzzers need clang (libFuzzer); ${CMAKE_CXX_COMPILER_ID} found: not built")
  return()
endif()

find_package(ZLIB)

# UBSan stops at the first finding (a finding that only prints would not be a
# crash for libFuzzer).
# Without UBSan's object-size check, as scripts/sanitize.sh explains (ASan
# checks those accesses exactly).
set(ROTKIT_FUZZ_SANITIZERS -fsanitize=address,undefined -fno-sanitize=object-size -fno-sanitize-recover=undefined)

file(GLOB ROTKIT_FUZZ_LIB_SOURCES
     ${ROTKIT_FUZZ_ROOT}/core/src/*.cpp
     ${ROTKIT_FUZZ_ROOT}/data/src/*.cpp
     ${ROTKIT_FUZZ_ROOT}/data/src/formats/*.cpp)
# data's synthetic-data generators read no input (and nothing here links
# them): not compiled, a tenth of this build.
list(FILTER ROTKIT_FUZZ_LIB_SOURCES EXCLUDE REGEX "/data/src/synthetic\\.cpp$")
add_library(rotkit_fuzz_libs STATIC ${ROTKIT_FUZZ_LIB_SOURCES} fuzz_targets.cpp)
target_include_directories(rotkit_fuzz_libs PUBLIC
    ${ROTKIT_FUZZ_ROOT}/core/include
    ${ROTKIT_FUZZ_ROOT}/data/include
    ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rotkit_fuzz_libs PUBLIC Eigen3::Eigen)
target_compile_options(rotkit_fuzz_libs PRIVATE -fsanitize=fuzzer-no-link ${ROTKIT_FUZZ_SANITIZERS}
                       -Wall -Wextra -Wpedantic)
if(ZLIB_FOUND)
  target_link_libraries(rotkit_fuzz_libs PRIVATE ZLIB::ZLIB)
  target_compile_definitions(rotkit_fuzz_libs PRIVATE ROTKIT_DATA_HAVE_ZLIB=1)
endif()

# The names of fuzz_targets.cpp's targets() (one per reading format of the
# registry, data/include/rotkit/data/formats.h); DataFuzzRegressions checks
# that this list and scripts/fuzz.sh's agree with it.
set(ROTKIT_FUZZ_TARGETS
    rotation_csv rotation_tum rotation_euroc rotation_kitti rotation_colmap
    rotation_g2o rotation_toro rotation_egs broad
    cloud_xyz cloud_pcd cloud_ply lzf number_table number_parser)

add_custom_target(rotkit_fuzzers)
foreach(name ${ROTKIT_FUZZ_TARGETS})
  add_executable(fuzz_${name} fuzz_main.cpp)
  target_compile_definitions(fuzz_${name} PRIVATE ROTKIT_FUZZ_TARGET="${name}")
  target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer ${ROTKIT_FUZZ_SANITIZERS})
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer ${ROTKIT_FUZZ_SANITIZERS})
  target_link_libraries(fuzz_${name} PRIVATE rotkit_fuzz_libs)
  add_dependencies(rotkit_fuzzers fuzz_${name})
endforeach()

# The command line's option parser, with cli_common.cpp compiled in (see the
# note in fuzz_cli_args.cpp about its one bench dependency).
add_executable(fuzz_cli_args fuzz_cli_args.cpp ${ROTKIT_FUZZ_ROOT}/cli/cli_common.cpp)
target_include_directories(fuzz_cli_args PRIVATE
    ${ROTKIT_FUZZ_ROOT}/cli
    ${ROTKIT_FUZZ_ROOT}/bench/accuracy/include)
target_link_libraries(fuzz_cli_args PRIVATE rotkit_fuzz_libs)
target_compile_options(fuzz_cli_args PRIVATE -fsanitize=fuzzer ${ROTKIT_FUZZ_SANITIZERS})
target_link_options(fuzz_cli_args PRIVATE -fsanitize=fuzzer ${ROTKIT_FUZZ_SANITIZERS})
add_dependencies(rotkit_fuzzers fuzz_cli_args)
