# rotkit::average tests: closed forms, scipy vectors, invariances, streaming,
# robust IRLS vs Ceres.
rotkit_add_test(rotkit_average_tests
  SOURCES test_means.cpp test_accumulator.cpp test_robust.cpp test_residual.cpp
          test_scale_free.cpp test_uniqueness.cpp test_input_rules.cpp test_methods.cpp
          test_statistics.cpp test_effective_sample_size.cpp test_inlier_statistics.cpp
          test_subsample_newton.cpp test_keep_residuals.cpp test_active_set.cpp
          test_single_newton.cpp
  LIBS rotkit::average rotkit::core_ceres)
