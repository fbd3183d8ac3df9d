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
    src/solvers.cpp
    src/vector_attitude.cpp
    src/vector_alignment.cpp
    src/trajectory_evaluation.cpp
    src/registration/registry.cpp
    src/registration/kdtree.cpp
    src/registration/icp.cpp
    src/registration/icp_covariance.cpp
    src/registration/normals.cpp
    src/registration/voxel.cpp
    src/registration/worker_pool.cpp
    src/registration/global.cpp
    src/registration/features.cpp
  PUBLIC_DEPS rotkit::core
  # Ceres and OpenGV are used only inside src/: no installed estimate header
  # includes them, so consumers need neither.
  PRIVATE_DEPS rotkit::core_ceres rotkit_opengv_wrapper)

# nanoflann (Debian libnanoflann-dev) is header-only and used inside src/registration
# only: an include path, not a link dependency, so consumers of rotkit::estimate need
# neither the package nor its headers.
find_path(ROTKIT_NANOFLANN_INCLUDE_DIR nanoflann.hpp REQUIRED)
target_include_directories(rotkit_estimate PRIVATE ${ROTKIT_NANOFLANN_INCLUDE_DIR})
