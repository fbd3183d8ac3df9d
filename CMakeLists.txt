cmake_minimum_required(VERSION 3.16)
project(rotkit VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Estimating and averaging 3D rotations")

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
# Python bindings and shared builds need relocatable static libraries.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

option(ROTKIT_BUILD_TESTS "Build the GoogleTest suite" ON)
option(ROTKIT_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(ROTKIT_BUILD_CLI "Build the rotkit command-line tool" ON)
option(ROTKIT_BUILD_PYTHON "Build the Python bindings (needs pybind11-dev, python3-dev)" ON)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(RotkitHelpers)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Ceres 2.1 REQUIRED)
find_package(opengv REQUIRED)
include(RotkitOpenGV)

add_subdirectory(core)
add_subdirectory(data)
add_subdirectory(average)
add_subdirectory(estimate)
add_subdirectory(graph)
if(ROTKIT_BUILD_CLI)
  add_subdirectory(cli)
endif()

if(ROTKIT_BUILD_TESTS)
  enable_testing()
endif()
if(ROTKIT_BUILD_PYTHON)
  add_subdirectory(python)
endif()
if(ROTKIT_BUILD_TESTS)
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
  add_subdirectory(examples)
endif()
if(ROTKIT_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()

# ---- exported package: find_package(rotkit [COMPONENTS ...]) -----------------
# One component per library (rotkit::core, rotkit::core_ceres, rotkit::data,
# rotkit::average, rotkit::estimate) and `cli` (the command-line tool,
# rotkit::rotkit), each in its own export set rotkit-<component>-targets.cmake.
# The config loads the requested components (all installed ones when none is
# named) after the components they use, and finds only the packages their
# link lines name: rotkit::core needs Eigen alone. What each component needs is
# read from its target's link line here, so it cannot drift from the build.

# How a consumer finds each external target a component's link line names
# (package name, then find_package arguments, separated by |).
set(ROTKIT_PACKAGE_FOR_Eigen3__Eigen "Eigen3|3.4|NO_MODULE")
set(ROTKIT_PACKAGE_FOR_Ceres__ceres "Ceres|2.1")
set(ROTKIT_PACKAGE_FOR_rotkit_opengv_wrapper "opengv")  # the config then defines the wrapper (RotkitOpenGV.cmake)
set(ROTKIT_PACKAGE_FOR_opengv "opengv")
set(ROTKIT_PACKAGE_FOR_ZLIB__ZLIB "ZLIB")
set(ROTKIT_PACKAGE_FOR_rotkit_hdf5_c "HDF5|COMPONENTS|CXX")  # the config then defines the target (RotkitHDF5.cmake)

# rotkit_component_needs(COMPONENT USES_VAR PACKAGES_VAR): the components and
# packages a consumer of rotkit::COMPONENT links. A static library's private
# dependencies reach the consumer's link line too ($<LINK_ONLY:...>), so they
# count; a shared library's do not.
function(rotkit_component_needs component uses_var packages_var)
  get_property(components GLOBAL PROPERTY ROTKIT_PACKAGE_COMPONENTS)
  set(target rotkit_${component})
  get_target_property(type ${target} TYPE)
  get_target_property(libraries ${target} INTERFACE_LINK_LIBRARIES)
  if(NOT libraries)
    set(libraries)
  endif()
  if(type STREQUAL "STATIC_LIBRARY")
    get_target_property(linked ${target} LINK_LIBRARIES)
    if(linked)
      list(APPEND libraries ${linked})
    endif()
  endif()
  set(uses)
  set(packages)
  foreach(library IN LISTS libraries)
    string(REGEX REPLACE "^\\$<LINK_ONLY:(.*)>$" "\\1" library "${library}")
    if(library MATCHES "\\$<")
      message(FATAL_ERROR "rotkit package: cannot tell what a consumer of rotkit::${component} needs for ${library}")
    endif()
    string(MAKE_C_IDENTIFIER "${library}" key)
    string(REGEX REPLACE "^rotkit(::|_)" "" module "${library}")
    if(DEFINED ROTKIT_PACKAGE_FOR_${key})
      list(APPEND packages "${ROTKIT_PACKAGE_FOR_${key}}")
    elseif(NOT module STREQUAL library AND module IN_LIST components)
      list(APPEND uses ${module})
    else()
      message(FATAL_ERROR "rotkit package: rotkit::${component} links ${library}, which the package does not know "
                          "how to find for a consumer: add it to the ROTKIT_PACKAGE_FOR_ table in CMakeLists.txt")
    endif()
  endforeach()
  list(REMOVE_DUPLICATES uses)
  list(REMOVE_DUPLICATES packages)
  set(${uses_var} "${uses}" PARENT_SCOPE)
  set(${packages_var} "${packages}" PARENT_SCOPE)
endfunction()

get_property(ROTKIT_LIBRARY_COMPONENTS GLOBAL PROPERTY ROTKIT_PACKAGE_COMPONENTS)
set(ROTKIT_PACKAGE_COMPONENTS ${ROTKIT_LIBRARY_COMPONENTS})
set(ROTKIT_PACKAGE_TABLE "")
foreach(component IN LISTS ROTKIT_LIBRARY_COMPONENTS)
  rotkit_component_needs(${component} uses packages)
  string(APPEND ROTKIT_PACKAGE_TABLE "set(_rotkit_uses_${component} ${uses})\n"
                                     "set(_rotkit_packages_${component} \"${packages}\")\n")
  install(EXPORT rotkit-${component}-targets
          NAMESPACE rotkit::
          FILE rotkit-${component}-targets.cmake
          DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/rotkit)
endforeach()
if(TARGET rotkit)  # cli/CMakeLists.txt installs the tool into the export set rotkitTargets
  list(APPEND ROTKIT_PACKAGE_COMPONENTS cli)
  string(APPEND ROTKIT_PACKAGE_TABLE "set(_rotkit_uses_cli)\nset(_rotkit_packages_cli)\n")
  install(EXPORT rotkitTargets
          NAMESPACE rotkit::
          FILE rotkit-cli-targets.cmake
          DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/rotkit)
endif()
string(PREPEND ROTKIT_PACKAGE_TABLE "set(_rotkit_known_components ${ROTKIT_PACKAGE_COMPONENTS})\n")
configure_package_config_file(cmake/rotkitConfig.cmake.in
        ${CMAKE_CURRENT_BINARY_DIR}/rotkitConfig.cmake
        INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/rotkit)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/rotkitConfigVersion.cmake
        VERSION ${PROJECT_VERSION} COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/rotkitConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/rotkitConfigVersion.cmake
              cmake/RotkitOpenGV.cmake
              cmake/RotkitHDF5.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/rotkit)
