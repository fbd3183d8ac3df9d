# A consumer of one rotkit component alone, configured by the install test
# (tests/install/install_test.cmake) against the installed package with
# -DROTKIT_COMPONENT=<component> and the packages that component must not
# need made unfindable (CMAKE_DISABLE_FIND_PACKAGE_<Package>=ON).
cmake_minimum_required(VERSION 3.16)
project(rotkit_component_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(rotkit 0.1 REQUIRED COMPONENTS ${ROTKIT_COMPONENT})
if(NOT rotkit_${ROTKIT_COMPONENT}_FOUND)
  message(FATAL_ERROR "rotkit_${ROTKIT_COMPONENT}_FOUND is not set")
endif()
# Only the component and those it uses are loaded.
foreach(other IN LISTS ROTKIT_NOT_LOADED)
  if(TARGET rotkit::${other})
    message(FATAL_ERROR "find_package(rotkit COMPONENTS ${ROTKIT_COMPONENT}) also loaded rotkit::${other}")
  endif()
endforeach()

add_executable(consumer_${ROTKIT_COMPONENT} ${ROTKIT_COMPONENT}.cpp)
target_link_libraries(consumer_${ROTKIT_COMPONENT} PRIVATE rotkit::${ROTKIT_COMPONENT})
