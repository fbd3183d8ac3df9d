# rotkit::data — file formats (readers stream row by row) and synthetic data
# with ground truth. Uses rotkit::core only.
rotkit_add_module(data
  SOURCES src/number_table.cpp src/rotation_reader.cpp
  PUBLIC_DEPS rotkit::core)
