# rotkit::graph tests: the driver (ids, components, gauge, unsolved views),
# every method's recovery and certificate, the robust methods, evaluation and
# the Cramer-Rao bound, the shared real graphs.
rotkit_add_test(rotkit_graph_tests
  SOURCES test_driver.cpp test_chordal.cpp test_certified.cpp
          test_spectral.cpp test_evaluate.cpp test_cramer_rao.cpp test_registry.cpp
  LIBS rotkit::graph rotkit::data rotkit::average)  # average: the chordal-mean reference of test_evaluate

# The robust methods and Ceres refinement with per-view covariance
# (graph/src/robust.cpp, ceres_refine.cpp); reads the private headers of
# graph/src (the edge cost whose analytic Jacobian is checked).
rotkit_add_test(rotkit_graph_robust_tests HEAVY
  SOURCES test_robust.cpp test_ceres.cpp
  LIBS rotkit::graph rotkit::data rotkit::core_ceres)
target_include_directories(rotkit_graph_robust_tests PRIVATE ${PROJECT_SOURCE_DIR}/graph/src)
