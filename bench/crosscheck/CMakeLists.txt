# Cross-checks of the surprising peer ratios of rotkit_bench_estimate, each a
# separate program with its own plain std::chrono timing (no shared harness).
# Built beside the other benchmark programs, so that `rotkit bench speed`
# runs them too.
foreach(check umeyama opengv)
  add_executable(rotkit_bench_crosscheck_${check} ${check}_vs_kabsch.cpp)
  target_link_libraries(rotkit_bench_crosscheck_${check} PRIVATE rotkit::estimate)
  set_target_properties(rotkit_bench_crosscheck_${check} PROPERTIES RUNTIME_OUTPUT_DIRECTORY
                                                                   "${CMAKE_CURRENT_BINARY_DIR}/..")
  rotkit_target_warnings(rotkit_bench_crosscheck_${check})
endforeach()
target_link_libraries(rotkit_bench_crosscheck_opengv PRIVATE rotkit_opengv_wrapper)
