# rotkit::graph — multiple rotation averaging: absolute rotations of many
# views from relative rotations (spanning tree, chordal and spectral
# relaxations, certified chordal L2 by a Riemannian staircase, robust L1-IRLS
# and GNC-TLS, Ceres refinement with per-view covariance), evaluation against
# truth and the Cramer-Rao bound. Uses core and average; Ceres, SuiteSparse
# and Spectra stay private (no public header includes them).
rotkit_add_module(graph
  SOURCES src/driver.cpp src/methods.cpp src/spanning_tree.cpp src/laplacian.cpp src/chordal.cpp src/spectral.cpp
          src/certified.cpp src/robust.cpp src/ceres_refine.cpp src/evaluate.cpp src/cramer_rao.cpp
  PUBLIC_DEPS rotkit::core
  PRIVATE_DEPS rotkit::average rotkit::core_ceres)
