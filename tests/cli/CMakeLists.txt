# Command-line tests: run the real binary on good and bad input.
if(TARGET rotkit)
  file(GLOB ROTKIT_CLI_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
  rotkit_add_test(rotkit_cli_tests SOURCES ${ROTKIT_CLI_TEST_SOURCES} LIBS rotkit::core)
  target_compile_definitions(rotkit_cli_tests PRIVATE ROTKIT_CLI_PATH="$<TARGET_FILE:rotkit>")
  add_dependencies(rotkit_cli_tests rotkit)
endif()
