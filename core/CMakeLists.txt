# rotkit::core — representations, conversions, exp/log, Jacobians, distances,
# projection, interpolation, random rotations. Depends on Eigen only.
rotkit_add_module(core
  SOURCES src/error.cpp src/euler.cpp src/quaternion.cpp src/representation.cpp src/robust_loss.cpp
  PUBLIC_DEPS Eigen3::Eigen)

# rotkit::core_ceres — header-only Ceres support: the SO(3) manifold with
# right perturbation, shared by rotkit::average and rotkit::estimate.
add_library(rotkit_core_ceres INTERFACE)
add_library(rotkit::core_ceres ALIAS rotkit_core_ceres)
set_target_properties(rotkit_core_ceres PROPERTIES EXPORT_NAME core_ceres)
target_link_libraries(rotkit_core_ceres INTERFACE rotkit_core Ceres::ceres)
install(TARGETS rotkit_core_ceres EXPORT rotkitTargets)
