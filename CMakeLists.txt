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

# ---- exported package: find_package(rotkit) -> rotkit::core, rotkit::average, ...
install(EXPORT rotkitTargets
        NAMESPACE rotkit::
        FILE rotkitTargets.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/rotkit)
configure_package_config_file(cmake/rotkitConfig.cmake.in
        ${CMAKE_CURRENT_BINARY_DIR}/rotkitConfig.cmake
        INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/rotkit)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/rotkitConfigVersion.cmake
        VERSION ${PROJECT_VERSION} COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/rotkitConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/rotkitConfigVersion.cmake
              cmake/RotkitOpenGV.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/rotkit)
