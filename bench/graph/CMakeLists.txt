# rotkit_bench_graph — `rotkit bench graph`: every method of rotkit::graph's
# registry on synthetic graphs (against the truth and the Cramer-Rao bound)
# and on the real graphs of the shared data folder, beside a plain Ceres
# solve of the same problem (the peer) in the same run; graph.md, its JSON and
# plots (scripts/bench_graph_plots.py). Internal: not installed. Linked into
# rotkit-bench by bench/accuracy/CMakeLists.txt.
add_library(rotkit_bench_graph STATIC
  src/graph_synthetic.cpp
  src/graph_ceres_peer.cpp
  src/graph_bench.cpp
  src/graph_report.cpp)
target_include_directories(rotkit_bench_graph PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(rotkit_bench_graph
  PUBLIC rotkit::core rotkit::graph rotkit_bench_accuracy
  PRIVATE rotkit::data Ceres::ceres)
rotkit_target_warnings(rotkit_bench_graph)
rotkit_front_end_options(rotkit_bench_graph)
