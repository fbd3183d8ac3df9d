# Tests of the benchmark machinery (rotkit_bench_accuracy, rotkit-bench and
# `rotkit bench`) on tiny configurations: statistics, limit formulas against
# closed forms and Monte-Carlo estimates, biased estimators reported above the
# limit, the measured scorecard and report data and their rendering, the
# run-time paths, the JSON records, interrupted runs. Never the speed.
if(TARGET rotkit_bench_accuracy)
  rotkit_add_test(rotkit_bench_tests
    SOURCES test_statistics.cpp test_sweep.cpp test_scorecard.cpp test_paths.cpp test_cli_bench.cpp test_speed.cpp
            test_summary.cpp
    LIBS rotkit_bench_accuracy rotkit::estimate)
  if(TARGET rotkit AND TARGET rotkit-bench)
    target_compile_definitions(rotkit_bench_tests PRIVATE ROTKIT_CLI_PATH="$<TARGET_FILE:rotkit>"
                               ROTKIT_BENCH_PATH="$<TARGET_FILE:rotkit-bench>")
    add_dependencies(rotkit_bench_tests rotkit rotkit-bench)
  endif()
endif()
# The CLI suite runs `rotkit bench` too (options, output safety), which runs rotkit-bench.
if(TARGET rotkit_cli_tests AND TARGET rotkit-bench)
  add_dependencies(rotkit_cli_tests rotkit-bench)
endif()
# `rotkit bench graph` (bench/graph) at small size: its synthetic graphs, the
# runner's failure reporting, the Ceres peer, every registry method in every
# cell, the command's outputs. Seconds.
if(TARGET rotkit_bench_graph)
  rotkit_add_test(rotkit_bench_graph_tests SOURCES test_graph_bench.cpp LIBS rotkit_bench_graph rotkit::graph)
  if(TARGET rotkit-bench)
    target_compile_definitions(rotkit_bench_graph_tests PRIVATE ROTKIT_BENCH_PATH="$<TARGET_FILE:rotkit-bench>")
    add_dependencies(rotkit_bench_graph_tests rotkit-bench)
  endif()
endif()
