# Core tests: typed (float, double) property suites over seeded samples, the
# hard regimes, Jacobians and Jets, precision against __float128 references,
# Euler vectors from scipy (tests/core/data, scripts/gen_euler_vectors.py),
# and the Ceres manifold.
file(GLOB ROTKIT_CORE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
rotkit_add_test(rotkit_core_tests SOURCES ${ROTKIT_CORE_TEST_SOURCES}
                LIBS rotkit::core rotkit::core_ceres quadmath)
