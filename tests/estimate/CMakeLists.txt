# rotkit::estimate tests: exact recovery, agreement among solvers and with
# scipy / OpenGV / Eigen, degenerate input, robust fits, covariance.
rotkit_add_test(rotkit_estimate_tests HEAVY
  SOURCES test_point_set.cpp test_wahba.cpp test_quest.cpp test_robust.cpp test_scale_free.cpp
    test_solvers.cpp test_vector_attitude.cpp test_public_headers.cpp test_trajectory_evaluation.cpp
    test_registration_icp.cpp test_vector_alignment.cpp
  LIBS rotkit::estimate rotkit::data rotkit_opengv_wrapper)
# Global registration (FPFH, coarse alignment) and the k-d tree: they reach the coarse stage and
# the tree in estimate/src.
rotkit_add_test(rotkit_registration_global_tests HEAVY SOURCES test_registration_global.cpp test_registration_kdtree.cpp LIBS rotkit::estimate rotkit::data)
target_include_directories(rotkit_registration_global_tests PRIVATE ${PROJECT_SOURCE_DIR}/estimate/src)
# It checks what the installed headers include on their own: compiled alone, never in a unity batch.
set_source_files_properties(test_public_headers.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
