# Command-line tests: run the real binary on good and bad input.
if(TARGET rotkit)
  file(GLOB ROTKIT_CLI_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
  # test_average_graph.cpp reads the registries (graph methods, data formats) and reads -o files back;
  # test_register.cpp the registration methods (estimate).
  rotkit_add_test(rotkit_cli_tests HEAVY SOURCES ${ROTKIT_CLI_TEST_SOURCES} LIBS rotkit::core rotkit::data rotkit::graph rotkit::estimate)
  target_compile_definitions(rotkit_cli_tests PRIVATE ROTKIT_CLI_PATH="$<TARGET_FILE:rotkit>")
  # The Python lines of the README's input rules, in a sanitizer build (python/CMakeLists.txt).
  target_compile_definitions(rotkit_cli_tests PRIVATE ROTKIT_PYTHON_TEST_PRELOAD="${ROTKIT_PYTHON_TEST_PRELOAD}")
  add_dependencies(rotkit_cli_tests rotkit)
endif()

# The CLI's own plumbing (cli/cli_common.cpp) tested directly: message
# quoting, output sets and their rollback, the signal registry.
if(TARGET rotkit AND TARGET rotkit_bench_accuracy)
  rotkit_add_test(rotkit_cli_common_tests
    SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/unit_cli_common.cpp ${PROJECT_SOURCE_DIR}/cli/cli_common.cpp
    LIBS rotkit::core rotkit::data rotkit_bench_accuracy)
  target_include_directories(rotkit_cli_common_tests PRIVATE ${PROJECT_SOURCE_DIR}/cli)
  target_compile_definitions(rotkit_cli_common_tests PRIVATE ROTKIT_CLI_PATH="$<TARGET_FILE:rotkit>")
endif()
