# rotkit::graph tests: the driver (ids, components, gauge, unsolved views),
# every method's recovery and certificate, the robust methods, evaluation and
# the Cramer-Rao bound, the shared real graphs.
rotkit_add_test(rotkit_graph_tests
  SOURCES test_driver.cpp
          test_chordal.cpp test_certified.cpp
  LIBS rotkit::graph rotkit::data)
