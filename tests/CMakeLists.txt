# GoogleTest suites, one folder per module, run by ctest.
include(GoogleTest)

# rotkit_add_test(NAME [HEAVY] SOURCES... LIBS...): one test binary, its tests
# discovered by ctest. ROTKIT_SOURCE_DIR and ROTKIT_SHARED_DATA_DIR let tests
# find committed vectors and ../shared/data (absent in some checkouts: the
# tests that need it skip with a message).
# The test programs are compiled at -O0 by default, in every build type: they
# check the libraries, the command line and the Python extension, which keep
# the build type's flags (Release: -O3), and -O0 halves the test programs'
# compile time, half of the whole build (measured on a clean clone: 825 of
# 1734 s of compile time in the Release build). IEEE double arithmetic on
# x86-64 (SSE2, no contraction without -mfma) and aarch64 gives the same
# results at every -O level without -ffast-math, so the tests check the same
# numbers. -DROTKIT_TEST_COMPILE_OPTIONS= (empty) builds them as the rest.
set(ROTKIT_TEST_COMPILE_OPTIONS "-O0" CACHE STRING "compiler options added to the test programs only (default -O0)")
set(ROTKIT_TEST_SHARDS "0" CACHE STRING "0: one ctest test per GoogleTest test; N: each test program run as N shards (sanitizer builds)")
set(ROTKIT_TEST_UNITY_BATCH "8" CACHE STRING "test sources compiled together in one translation unit (1: each alone)")
function(rotkit_add_test name)
  cmake_parse_arguments(ARG "HEAVY" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main GTest::gmock)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_compile_definitions(${name} PRIVATE
      ROTKIT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
      ROTKIT_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")
  rotkit_target_warnings(${name})
  # Extra flags for the test programs only (after the build type's, so that
  # -O0 wins over the build type's -O3 or -O1).
  if(ROTKIT_TEST_COMPILE_OPTIONS)
    separate_arguments(test_options UNIX_COMMAND "${ROTKIT_TEST_COMPILE_OPTIONS}")
    target_compile_options(${name} PRIVATE ${test_options})
  endif()
  # Unity build: the test sources of one program compiled in batches, so that
  # GoogleTest's, Eigen's and rotkit's headers are parsed once per batch
  # rather than once per file (each test file spends ~2.5 s on them alone).
  if(ROTKIT_TEST_UNITY_BATCH GREATER 1)
    set_target_properties(${name} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE ${ROTKIT_TEST_UNITY_BATCH})
  endif()
  if(ROTKIT_TEST_SHARDS GREATER 0)
    # One process per shard of the program (GoogleTest's own sharding), not
    # per test: a sanitizer build starts a process in ~0.2 s of CPU (shadow
    # memory, the instrumented program's relocations), about 130 s over the
    # suite's ~780 tests. The Release build keeps one ctest test per test.
    # HEAVY programs (minutes under the sanitizers: registration, the CLI)
    # get twice the shards and start first (COST), so that no long shard is
    # left running alone at the end.
    set(shards ${ROTKIT_TEST_SHARDS})
    set(cost 10)
    if(ARG_HEAVY)
      math(EXPR shards "2 * ${ROTKIT_TEST_SHARDS}")
      set(cost 100)
    endif()
    math(EXPR last_shard "${shards} - 1")
    foreach(shard RANGE ${last_shard})
      add_test(NAME ${name}.shard${shard} COMMAND ${name})
      set_tests_properties(${name}.shard${shard} PROPERTIES TIMEOUT 900 COST ${cost}
          ENVIRONMENT "GTEST_TOTAL_SHARDS=${shards};GTEST_SHARD_INDEX=${shard}")
    endforeach()
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
  endif()
endfunction()

foreach(sub core data average estimate graph cli bench readme install fuzz)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()
