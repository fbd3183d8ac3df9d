# Debian's OpenGV exports a bare `opengv` target that does not carry its Eigen
# dependency. Wrap it once in rotkit_opengv and use only that (STYLE.md).
if(NOT TARGET rotkit_opengv_wrapper)
  add_library(rotkit_opengv_wrapper INTERFACE IMPORTED)
  target_link_libraries(rotkit_opengv_wrapper INTERFACE opengv Eigen3::Eigen)
  get_target_property(_rotkit_opengv_inc opengv INTERFACE_INCLUDE_DIRECTORIES)
  if(NOT _rotkit_opengv_inc)
    target_include_directories(rotkit_opengv_wrapper INTERFACE /usr/include)
  endif()
endif()
