# rotkit::data: readers, writers, generators, the BROAD sample.
rotkit_add_test(rotkit_data_tests
  SOURCES test_formats.cpp test_malformed.cpp test_real_files.cpp test_synthetic.cpp test_point_cloud_broad.cpp test_point_cloud_formats.cpp
          test_hardening.cpp test_format_registry.cpp test_fuzz_regressions.cpp ${PROJECT_SOURCE_DIR}/tests/fuzz/fuzz_targets.cpp
          test_correspondences.cpp test_colmap_extremes.cpp test_view_graph.cpp test_graph_generator.cpp
          test_block_parsing.cpp test_point_block_parsing.cpp test_token_block_parsing.cpp test_timestamps.cpp test_imu_columns.cpp test_rigid_transform.cpp
  LIBS rotkit::data)
target_include_directories(rotkit_data_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/fuzz)

# Not a test: the reader whose peak memory measure_csv_rss.sh measures.
add_executable(read_rotations_rss read_rotations_rss.cpp)
target_link_libraries(read_rotations_rss PRIVATE rotkit::data)
rotkit_target_warnings(read_rotations_rss)
