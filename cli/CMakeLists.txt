# The `rotkit` command-line tool: wires the modules together.
add_executable(rotkit
  main.cpp
  cli_common.cpp
  cmd_convert.cpp
  cmd_average.cpp
  cmd_fit.cpp
  cmd_still_segments.cpp
  cmd_interpolate.cpp
  cmd_generate.cpp
  cmd_bench.cpp
)
target_link_libraries(rotkit PRIVATE rotkit::core rotkit::data)
target_link_libraries(rotkit PRIVATE rotkit::average rotkit::estimate)
rotkit_target_warnings(rotkit)
# `rotkit bench` runs the harness program rotkit-bench (bench/accuracy), built
# beside this tool but neither linked into it nor installed with it.
if(NOT TARGET rotkit-bench)
  add_subdirectory(${PROJECT_SOURCE_DIR}/bench/accuracy ${PROJECT_BINARY_DIR}/bench/accuracy)
endif()
install(TARGETS rotkit EXPORT rotkitTargets RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
