# Core tests: typed (float, double) property suites over seeded samples, the
# hard regimes, Jacobians and Jets, precision against __float128 references,
# Euler vectors from scipy (tests/core/data, scripts/gen_euler_vectors.py),
# the Ceres manifold, and the hardening suites (test_hardening_*.cpp: extreme
# scales against float128 / long double references, tolerance bounds,
# degenerate projections, keyframe times at +-1e308, noise models, and a sweep
# for NaN over every public conversion). New test_*.cpp files are picked up
# by the glob.
file(GLOB ROTKIT_CORE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
rotkit_add_test(rotkit_core_tests SOURCES ${ROTKIT_CORE_TEST_SOURCES}
                LIBS rotkit::core rotkit::core_ceres quadmath)
