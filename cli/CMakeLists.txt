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
  cmd_evaluate.cpp
)
target_link_libraries(rotkit PRIVATE rotkit::core rotkit::data)
target_link_libraries(rotkit PRIVATE rotkit::average rotkit::estimate)
rotkit_target_warnings(rotkit)
target_compile_definitions(rotkit PRIVATE ROTKIT_PYTHON_BUILD_DIR="${PROJECT_BINARY_DIR}/python" ROTKIT_PYTHON_INSTALL_DIR="${CMAKE_INSTALL_FULL_LIBDIR}/python3/dist-packages")  # evaluate --plot
if(NOT TARGET rotkit_bench_accuracy)  # `rotkit bench`: the machinery lives in bench/accuracy
  add_subdirectory(${PROJECT_SOURCE_DIR}/bench/accuracy ${PROJECT_BINARY_DIR}/bench/accuracy)
endif()
target_link_libraries(rotkit PRIVATE rotkit_bench_accuracy)
install(TARGETS rotkit EXPORT rotkitTargets RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
