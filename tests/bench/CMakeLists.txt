# Tests of the benchmark machinery (rotkit_bench_accuracy and `rotkit bench`)
# on tiny configurations: statistics, limit formulas against closed forms and
# Monte-Carlo estimates, biased estimators reported above the limit, the JSON
# records, interrupted runs. Never the speed.
if(TARGET rotkit_bench_accuracy)
  rotkit_add_test(rotkit_bench_tests
    SOURCES test_statistics.cpp test_sweep.cpp test_cli_bench.cpp
    LIBS rotkit_bench_accuracy rotkit::estimate)
  if(TARGET rotkit)
    target_compile_definitions(rotkit_bench_tests PRIVATE ROTKIT_CLI_PATH="$<TARGET_FILE:rotkit>")
    add_dependencies(rotkit_bench_tests rotkit)
  endif()
endif()
