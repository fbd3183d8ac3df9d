# rotkit::estimate — rotation fitting: point sets (Kabsch, Horn, Umeyama),
# Wahba's problem (q-method, QUEST, SVD, FLAE), bearing vectors and RANSAC
# (through OpenGV, kept out of the public headers), Ceres refinement.
rotkit_add_module(estimate
  SOURCES
    src/fit_detail.cpp
    src/point_set.cpp
    src/wahba.cpp
    src/bearing.cpp
    src/ransac.cpp
    src/refine.cpp
    src/trajectory_evaluation.cpp
  PUBLIC_DEPS rotkit::core rotkit::core_ceres
  PRIVATE_DEPS rotkit_opengv_wrapper)
