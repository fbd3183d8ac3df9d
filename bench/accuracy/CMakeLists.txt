# rotkit_bench_accuracy — the machinery of `rotkit bench`: seeded accuracy
# sweeps against ground truth and statistical limits, peers (Eigen, OpenGV,
# Ceres, scipy through scripts/bench_scipy_peer.py), real-data checks, the
# measured representation scorecard, the speed-report runner and the report
# writers. Internal: not installed.
add_library(rotkit_bench_accuracy STATIC
  src/statistics.cpp
  src/sweep.cpp
  src/report.cpp
  src/scipy_peer.cpp
  src/real_data.cpp
  src/scorecard.cpp
  src/speed.cpp)
target_include_directories(rotkit_bench_accuracy PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(rotkit_bench_accuracy
  PUBLIC rotkit::core rotkit::average rotkit::estimate rotkit::data
  PRIVATE rotkit_opengv_wrapper Ceres::ceres)
target_compile_definitions(rotkit_bench_accuracy PRIVATE
  ROTKIT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  ROTKIT_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")
rotkit_target_warnings(rotkit_bench_accuracy)
