# rotkit::core — representations, conversions, exp/log, Jacobians, distances,
# projection, interpolation, random rotations, the robust-loss vocabulary,
# registry lookup and the SIMD dispatch of the modules' kernels. Depends on
# Eigen only (package component `core`).
rotkit_add_module(core
  SOURCES src/error.cpp src/euler.cpp src/matrix_kernels.cpp src/quaternion.cpp src/representation.cpp src/robust_loss.cpp
          src/view_graph.cpp src/residual_kernels.cpp src/scipy_convention.cpp src/rotvec_spline.cpp src/rotation_group.cpp
  PUBLIC_DEPS Eigen3::Eigen)

# rotkit::core_ceres — header-only Ceres support: the SO(3) manifold with
# right perturbation and the Ceres form of core's robust losses, shared by
# rotkit::average and rotkit::estimate. Its own package component, so that a
# consumer of rotkit::core alone never needs Ceres.
add_library(rotkit_core_ceres INTERFACE)
add_library(rotkit::core_ceres ALIAS rotkit_core_ceres)
set_target_properties(rotkit_core_ceres PROPERTIES EXPORT_NAME core_ceres)
target_link_libraries(rotkit_core_ceres INTERFACE rotkit_core Ceres::ceres)
rotkit_add_package_component(core_ceres)
install(TARGETS rotkit_core_ceres EXPORT rotkit-core_ceres-targets)
