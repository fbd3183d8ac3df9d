# Core tests: typed (float, double) property suites over seeded samples, the
# hard regimes, Jacobians and Jets, precision against __float128 references,
# Euler vectors from scipy (tests/core/data, scripts/gen_euler_vectors.py),
# the Ceres manifold, and the hardening suites (test_hardening_*.cpp: extreme
# scales against float128 / long double references, tolerance bounds,
# degenerate projections, keyframe times at +-1e308, noise models, and a sweep
# for NaN over every public conversion). New test_*.cpp files are picked up
# by the glob.
file(GLOB ROTKIT_CORE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
rotkit_add_test(rotkit_core_tests SOURCES ${ROTKIT_CORE_TEST_SOURCES}
                LIBS rotkit::core rotkit::core_ceres quadmath)
# __float128's header (libquadmath) is among GCC's private headers, which
# clang does not search (it links the library alone): give it that one header.
if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  find_program(ROTKIT_GCC NAMES gcc gcc-12)
  if(ROTKIT_GCC)
    execute_process(COMMAND ${ROTKIT_GCC} -print-file-name=include OUTPUT_VARIABLE gcc_include
                    OUTPUT_STRIP_TRAILING_WHITESPACE)
  endif()
  if(ROTKIT_GCC AND EXISTS "${gcc_include}/quadmath.h")
    configure_file("${gcc_include}/quadmath.h" ${CMAKE_CURRENT_BINARY_DIR}/quadmath/quadmath.h COPYONLY)
    target_include_directories(rotkit_core_tests SYSTEM PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/quadmath)
  else()
    message(WARNING "quadmath.h (GCC's libquadmath) not found for clang: rotkit_core_tests will not compile")
  endif()
endif()

# The kernels behind core's SIMD dispatch (average's residual loops,
# estimate's moment sums) agree on the scalar and the AVX2 + FMA path. A
# binary of its own: it links those modules, which core's suite must not.
rotkit_add_test(rotkit_simd_tests SOURCES simd/test_kernels_agree.cpp
                LIBS rotkit::average rotkit::estimate)

# docs/architecture.md kept true: the modules link and include only what the
# page allows (architecture_layering), and every path it names exists
# (architecture_doc_paths: needs the registries of issue 14, average's
# methods.h, estimate's solvers.h, data's formats.h and data/src/formats/,
# which land from other branches).
foreach(mode layering doc_paths)
  add_test(NAME architecture_${mode}
           COMMAND ${CMAKE_COMMAND} -DMODE=${mode} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/architecture_check.cmake)
endforeach()
set_tests_properties(architecture_doc_paths PROPERTIES LABELS "architecture")
