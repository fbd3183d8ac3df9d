# rotkit_bench_accuracy — the machinery of the benchmarks: seeded accuracy
# sweeps against ground truth and statistical limits, peers (Eigen, OpenGV,
# Ceres, scipy through scripts/bench_scipy_peer.py), real-data checks, the
# measured representation scorecard, the speed-report runner and the report
# writers. Internal: not installed. No source-tree path is compiled in: the
# paths it needs are found at run time (include/rotkit/bench/paths.h).
add_library(rotkit_bench_accuracy STATIC
  src/statistics.cpp
  src/sweep.cpp
  src/report.cpp
  src/scipy_peer.cpp
  src/real_data.cpp
  src/scorecard.cpp
  src/accuracy.cpp
  src/paths.cpp
  src/speed.cpp
  src/summary.cpp)
target_include_directories(rotkit_bench_accuracy PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(rotkit_bench_accuracy
  PUBLIC rotkit::core rotkit::average rotkit::estimate rotkit::data
  PRIVATE rotkit_opengv_wrapper Ceres::ceres)
rotkit_target_warnings(rotkit_bench_accuracy)
rotkit_front_end_options(rotkit_bench_accuracy)

# rotkit-bench — the harness as a program of its own (`rotkit bench ARGS` runs
# it, so the rotkit tool links none of the above). It shares the CLI's option
# parsing and atomic outputs (cli/cli_common.cpp, compiled in). Built beside
# the rotkit_bench_* speed programs, <build>/bench, where `rotkit bench` looks
# for it (<build>/cli/../bench); not installed.
add_executable(rotkit-bench tool/main.cpp ${PROJECT_SOURCE_DIR}/cli/cli_common.cpp)
target_include_directories(rotkit-bench PRIVATE ${PROJECT_SOURCE_DIR}/cli)
target_link_libraries(rotkit-bench PRIVATE rotkit_bench_accuracy rotkit::core)
set_target_properties(rotkit-bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
rotkit_target_warnings(rotkit-bench)
rotkit_front_end_options(rotkit-bench)
# Not in the default install. `cmake --install BUILD --component bench` puts it
# beside the installed rotkit (bin/), where `rotkit bench` finds it; it then
# needs ROTKIT_SOURCE_DIR (or a checkout as the current directory) only for
# the Python peers, the plots and the bundled samples.
install(TARGETS rotkit-bench RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT bench EXCLUDE_FROM_ALL)

# `rotkit bench graph`: the multiple-rotation-averaging suite (bench/graph).
add_subdirectory(${CMAKE_CURRENT_SOURCE_DIR}/../graph ${CMAKE_CURRENT_BINARY_DIR}/../graph)
target_link_libraries(rotkit-bench PRIVATE rotkit_bench_graph)
