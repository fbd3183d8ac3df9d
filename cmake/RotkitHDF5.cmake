# HDF5's C library (Debian: libhdf5-dev) for rotkit::data's BROAD HDF5 reader,
# as one target, rotkit_hdf5_c, defined the same way when rotkit is built and
# in the installed config (its consumers link it: rotkit_data is static).
#
# FindHDF5's C component test-compiles a C file, which a project without the
# C language (rotkit, and consumers that are C++ only) cannot do. Its CXX
# component finds the same installation with the C++ compiler, and
# HDF5_CXX_LIBRARIES lists the C library (libhdf5) and its dependencies
# after libhdf5_cpp; rotkit uses the C API only, so libhdf5_cpp is left out.
if(NOT TARGET rotkit_hdf5_c)
  find_package(HDF5 COMPONENTS CXX QUIET)
  if(HDF5_FOUND)
    set(_rotkit_hdf5_libraries ${HDF5_CXX_LIBRARIES})
    list(FILTER _rotkit_hdf5_libraries EXCLUDE REGEX "hdf5_cpp")
    add_library(rotkit_hdf5_c INTERFACE IMPORTED)
    target_link_libraries(rotkit_hdf5_c INTERFACE ${_rotkit_hdf5_libraries})
    target_include_directories(rotkit_hdf5_c INTERFACE ${HDF5_INCLUDE_DIRS})
    unset(_rotkit_hdf5_libraries)
  endif()
endif()
