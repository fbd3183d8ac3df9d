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

# Until graph/src/evaluate.cpp and graph/src/cramer_rao.cpp define
# compare_to_truth and cramer_rao_bound (their skeleton stubs define nothing),
# the suite links stand-ins that throw "not implemented yet", so that it
# reports "failed: ..." instead of failing to link. Once a file defines its
# function, the stand-in is no longer compiled.
foreach(part IN ITEMS "evaluate|compare_to_truth" "cramer_rao|cramer_rao_bound")
  string(REPLACE "|" ";" part "${part}")
  list(GET part 0 file)
  list(GET part 1 function)
  set(_rotkit_graph_file ${PROJECT_SOURCE_DIR}/graph/src/${file}.cpp)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${_rotkit_graph_file})  # re-checked when it changes
  file(READ ${_rotkit_graph_file} _rotkit_graph_source)
  if(NOT _rotkit_graph_source MATCHES "${function} *\\(")
    target_sources(rotkit_bench_graph PRIVATE src/stand_in_${file}.cpp)
  endif()
endforeach()
