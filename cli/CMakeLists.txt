# The `rotkit` command-line tool: wires the modules together.
add_executable(rotkit
  main.cpp
  cli_common.cpp
  cmd_convert.cpp
  cmd_fit.cpp
  cmd_average.cpp
  cmd_still_segments.cpp
  cmd_interpolate.cpp
  cmd_generate.cpp
)
target_link_libraries(rotkit PRIVATE rotkit::core rotkit::data)
target_link_libraries(rotkit PRIVATE rotkit::average rotkit::estimate)
rotkit_target_warnings(rotkit)
install(TARGETS rotkit EXPORT rotkitTargets RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
