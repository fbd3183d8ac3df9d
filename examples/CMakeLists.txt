# rotkit's examples. Built in-tree (and run by ctest), and also configured
# stand-alone against an installed rotkit by the install test
# (tests/install), which is why this file can be a project of its own.
if(NOT TARGET rotkit::core)
  cmake_minimum_required(VERSION 3.16)
  project(rotkit_examples LANGUAGES CXX)
  set(CMAKE_CXX_STANDARD 17)
  set(CMAKE_CXX_STANDARD_REQUIRED ON)
  find_package(rotkit 0.1 REQUIRED)
  set(ROTKIT_EXAMPLES_STANDALONE ON)
endif()

add_executable(example_quickstart quickstart.cpp)
target_link_libraries(example_quickstart PRIVATE rotkit::core)
add_executable(example_average_readings average_readings.cpp)
target_link_libraries(example_average_readings PRIVATE rotkit::average rotkit::data)
add_executable(example_fit_points fit_points.cpp)
target_link_libraries(example_fit_points PRIVATE rotkit::estimate rotkit::data)
add_executable(example_average_graph average_graph.cpp)
target_link_libraries(example_average_graph PRIVATE rotkit::graph)

if(NOT ROTKIT_EXAMPLES_STANDALONE)
  foreach(example quickstart average_readings fit_points average_graph)
    add_test(NAME example_${example} COMMAND example_${example})
  endforeach()
endif()
