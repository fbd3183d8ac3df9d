# rotkit::data: readers, writers, generators, the BROAD sample.
rotkit_add_test(rotkit_data_tests
  SOURCES test_formats.cpp test_malformed.cpp test_real_files.cpp test_synthetic.cpp test_point_cloud_broad.cpp
  LIBS rotkit::data)
