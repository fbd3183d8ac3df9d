# rotkit::graph tests: the driver (ids, components, gauge, unsolved views),
# every method's recovery and certificate, the robust methods, evaluation and
# the Cramer-Rao bound, the shared real graphs.
rotkit_add_test(rotkit_graph_tests
  SOURCES test_driver.cpp
  LIBS rotkit::graph)
# The spectral relaxation, evaluation against truth, the Cramer-Rao bound, and
# every registry entry over the topologies and invariances (graph-linear).
target_sources(rotkit_graph_tests PRIVATE test_spectral.cpp test_evaluate.cpp test_cramer_rao.cpp test_registry.cpp)
target_link_libraries(rotkit_graph_tests PRIVATE rotkit::average)  # the chordal-mean reference
