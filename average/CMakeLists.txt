# rotkit::average — single rotation averaging: chordal, quaternion-eigen,
# Karcher, L1 median, NLERP and robust means (IRLS, and Ceres with rotkit's
# SO(3) manifold), streaming accumulators. Ceres stays a private dependency:
# no public header includes it.
rotkit_add_module(average
  SOURCES src/mean_common.cpp src/closed_form_means.cpp src/geodesic_means.cpp
          src/robust_mean.cpp src/robust_mean_ceres.cpp src/methods.cpp
          src/accumulator_state.cpp src/rows.cpp src/effective_sample_size.cpp
          src/m_estimator.cpp src/m_estimator_single.cpp
  PUBLIC_DEPS rotkit::core
  PRIVATE_DEPS rotkit::core_ceres)
