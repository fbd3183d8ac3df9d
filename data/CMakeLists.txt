# rotkit::data — file formats (one definition file each in src/formats/,
# listed in the registry src/formats/registry.cpp; readers stream row by row), synthetic data
# with ground truth, the BROAD sample. Uses rotkit::core; zlib (optional) for
# reading .gz files directly.
rotkit_add_module(data
  SOURCES
    src/text_source.cpp
    src/number_table.cpp
    src/rotation_reader.cpp
    src/rotation_writer.cpp
    src/formats/registry.cpp
    src/formats/format_support.cpp
    src/formats/csv.cpp
    src/formats/tum.cpp
    src/formats/euroc.cpp
    src/formats/kitti.cpp
    src/formats/colmap.cpp
    src/formats/g2o.cpp
    src/formats/toro.cpp
    src/formats/egs.cpp
    src/formats/broad.cpp
    src/formats/xyz.cpp
    src/formats/pcd.cpp
    src/formats/ply.cpp
    src/pose_graph.cpp
    src/point_cloud.cpp
    src/point_cloud_binary.cpp
    src/correspondences.cpp
    src/rigid_transform.cpp
    src/broad.cpp
    src/broad_hdf5.cpp
    src/synthetic.cpp
  PUBLIC_DEPS rotkit::core)

find_package(ZLIB)
if(ZLIB_FOUND)
  target_link_libraries(rotkit_data PRIVATE ZLIB::ZLIB)
  target_compile_definitions(rotkit_data PRIVATE ROTKIT_DATA_HAVE_ZLIB=1)
  set(ROTKIT_HAVE_ZLIB ON CACHE INTERNAL "rotkit::data reads .gz files")
else()
  message(STATUS "rotkit::data: zlib not found, .gz files must be decompressed before reading")
  set(ROTKIT_HAVE_ZLIB OFF CACHE INTERNAL "rotkit::data reads .gz files")
endif()

# HDF5 (optional, like zlib): BROAD's HDF5 files (read_broad_hdf5). Debian:
# libhdf5-dev (scripts/debian-packages.txt); without it the reader says so.
# The target is cmake/RotkitHDF5.cmake's (FindHDF5 without a C compiler).
include(RotkitHDF5)
if(TARGET rotkit_hdf5_c)
  target_link_libraries(rotkit_data PRIVATE rotkit_hdf5_c)
  target_compile_definitions(rotkit_data PRIVATE ROTKIT_DATA_HAVE_HDF5=1)
  set(ROTKIT_HAVE_HDF5 ON CACHE INTERNAL "rotkit::data reads BROAD HDF5 files")
else()
  message(STATUS "rotkit::data: HDF5 not found (install libhdf5-dev), BROAD .hdf5 files cannot be read")
  set(ROTKIT_HAVE_HDF5 OFF CACHE INTERNAL "rotkit::data reads BROAD HDF5 files")
endif()
