# The `rotkit` command-line tool: wires the modules together.
add_executable(rotkit
  main.cpp
  cli_common.cpp
  cmd_convert.cpp
  cmd_average.cpp
  cmd_average_graph.cpp
  cmd_fit.cpp
  cmd_still_segments.cpp
  cmd_interpolate.cpp
  cmd_generate.cpp
  cmd_bench.cpp
  cmd_evaluate.cpp
  cmd_register.cpp
)
target_link_libraries(rotkit PRIVATE rotkit::core rotkit::data)
target_link_libraries(rotkit PRIVATE rotkit::average rotkit::estimate rotkit::graph)
rotkit_target_warnings(rotkit)
# `rotkit --version`: the project() version of the top-level CMakeLists.txt.
target_compile_definitions(rotkit PRIVATE ROTKIT_VERSION="${PROJECT_VERSION}")
# evaluate --plot finds the Python package beside the executable; the install
# folder is passed relative to the prefix (no absolute path in the binary).
if(DEFINED ROTKIT_PYTHON_INSTALL_DIR AND NOT IS_ABSOLUTE "${ROTKIT_PYTHON_INSTALL_DIR}")
  target_compile_definitions(rotkit PRIVATE ROTKIT_PYTHON_INSTALL_RELDIR="${ROTKIT_PYTHON_INSTALL_DIR}")
else()
  target_compile_definitions(rotkit PRIVATE ROTKIT_PYTHON_INSTALL_RELDIR="${CMAKE_INSTALL_LIBDIR}/python3/dist-packages")
endif()
# `rotkit bench` runs the harness program rotkit-bench (bench/accuracy), built
# beside this tool but neither linked into it nor installed with it.
if(NOT TARGET rotkit-bench)
  add_subdirectory(${PROJECT_SOURCE_DIR}/bench/accuracy ${PROJECT_BINARY_DIR}/bench/accuracy)
endif()
install(TARGETS rotkit EXPORT rotkitTargets RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
