# Run by ctest, one STEP per test (tests/install/CMakeLists.txt), so that the
# consumers build side by side with the rest of the suite:
#  - STEP=install: cmake --install into a scratch prefix, and what must be there;
#  - STEP=consumer, COMPONENT=c: a consumer of that package component alone
#    (tests/install/consumer), configured with the packages it must not need
#    made unfindable (rotkit::core with neither Ceres nor OpenGV nor zlib),
#    built and run; COMPONENT=estimate_without_opengv: the clear failure when a
#    component's dependency is missing;
#  - STEP=examples: examples/ against find_package(rotkit) without components
#    (all of them), the installed tool and, when built, the Python package
#    from the prefix.
set(prefix ${WORK_DIR}/prefix)

function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "failed (${rc}): ${ARGN}\n${out}\n${err}")
  endif()
endfunction()

if(STEP STREQUAL "install")
file(REMOVE_RECURSE ${WORK_DIR})
run(${CMAKE_COMMAND} --install ${ROTKIT_BUILD_DIR} --prefix ${prefix})
set(package_dir ${prefix}/lib/cmake/rotkit)
set(components core core_ceres data average estimate graph)
set(installed include/rotkit/core/so3.h include/rotkit/core/detail/simd_dispatch.h
    lib/cmake/rotkit/rotkitConfig.cmake lib/cmake/rotkit/rotkitConfigVersion.cmake)
if(WITH_CLI)
  list(APPEND components cli)
  list(APPEND installed bin/rotkit)
endif()
foreach(f IN LISTS installed)
  if(NOT EXISTS ${prefix}/${f})
    message(FATAL_ERROR "install is missing ${f}")
  endif()
endforeach()
foreach(component IN LISTS components)
  if(NOT EXISTS ${package_dir}/rotkit-${component}-targets.cmake)
    message(FATAL_ERROR "install is missing the export of component ${component}")
  endif()
endforeach()
# Installed headers point at the conventions the repository has.
file(GLOB_RECURSE installed_headers ${prefix}/include/rotkit/*.h)
foreach(header IN LISTS installed_headers)
  file(STRINGS ${header} stale REGEX "CONVENTIONS\\.md")
  if(stale)
    message(FATAL_ERROR "${header} points at CONVENTIONS.md, which is not in the repository (docs/conventions.md):\n${stale}")
  endif()
endforeach()

message(STATUS "installed into ${prefix}")
return()
endif()

# The consumers are built with the compiler and flags of this build (a
# sanitizer build's libraries need the sanitizer runtime linked into the
# consumer too). No build type: -O0, the quickest compile.
set(consumer_flags -DCMAKE_PREFIX_PATH=${prefix} -DCMAKE_CXX_COMPILER=${CONSUMER_CXX_COMPILER}
    "-DCMAKE_CXX_FLAGS=${CONSUMER_CXX_FLAGS}" "-DCMAKE_EXE_LINKER_FLAGS=${CONSUMER_LINKER_FLAGS}")

# consumer(COMPONENT NOT_LOADED <components> DISABLED <packages>)
function(consumer component)
  cmake_parse_arguments(ARG "" "" "NOT_LOADED;DISABLED" ${ARGN})
  set(disabled)
  foreach(package IN LISTS ARG_DISABLED)
    list(APPEND disabled -DCMAKE_DISABLE_FIND_PACKAGE_${package}=ON)
  endforeach()
  string(REPLACE ";" "\\;" not_loaded "${ARG_NOT_LOADED}")
  set(dir ${WORK_DIR}/consumer_${component})
  run(${CMAKE_COMMAND} -S ${ROTKIT_SOURCE_DIR}/tests/install/consumer -B ${dir} ${consumer_flags}
      -DROTKIT_COMPONENT=${component} "-DROTKIT_NOT_LOADED=${not_loaded}" ${disabled})
  run(${CMAKE_COMMAND} --build ${dir})
  run(${dir}/consumer_${component})
  message(STATUS "component ${component} alone: configured without ${ARG_DISABLED}, built and run")
endfunction()

if(STEP STREQUAL "consumer")
  if(COMPONENT STREQUAL "core")
    consumer(core NOT_LOADED core_ceres data average estimate graph DISABLED Ceres opengv ZLIB)
  elseif(COMPONENT STREQUAL "core_ceres")
    consumer(core_ceres NOT_LOADED data average estimate graph DISABLED opengv ZLIB)
  elseif(COMPONENT STREQUAL "data")
    consumer(data NOT_LOADED core_ceres average estimate graph DISABLED Ceres opengv)
  elseif(COMPONENT STREQUAL "average")
    consumer(average NOT_LOADED data estimate graph DISABLED opengv ZLIB)
  elseif(COMPONENT STREQUAL "estimate")
    consumer(estimate NOT_LOADED data average graph DISABLED ZLIB)
  elseif(COMPONENT STREQUAL "graph")
    consumer(graph NOT_LOADED data estimate DISABLED opengv ZLIB)
  elseif(COMPONENT STREQUAL "estimate_without_opengv")
# A component whose dependency is missing fails at configure time, naming it.
execute_process(COMMAND ${CMAKE_COMMAND} -S ${ROTKIT_SOURCE_DIR}/tests/install/consumer
                  -B ${WORK_DIR}/consumer_estimate_without_opengv ${consumer_flags}
                  -DROTKIT_COMPONENT=estimate -DCMAKE_DISABLE_FIND_PACKAGE_opengv=ON
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(rc EQUAL 0 OR NOT "${out}${err}" MATCHES "estimate: it needs the package opengv")
  message(FATAL_ERROR "find_package(rotkit COMPONENTS estimate) without OpenGV should fail naming opengv "
                      "(exit ${rc}):\n${out}\n${err}")
endif()
  else()
    message(FATAL_ERROR "install_test.cmake: unknown COMPONENT '${COMPONENT}'")
  endif()
  return()
endif()
if(NOT STEP STREQUAL "examples")
  message(FATAL_ERROR "install_test.cmake: STEP is install, consumer or examples, not '${STEP}'")
endif()

# examples/: find_package(rotkit) with no components loads every one.
run(${CMAKE_COMMAND} -S ${ROTKIT_SOURCE_DIR}/examples -B ${WORK_DIR}/examples ${consumer_flags}
    -DCMAKE_BUILD_TYPE=Release)
run(${CMAKE_COMMAND} --build ${WORK_DIR}/examples)
foreach(example quickstart average_readings fit_points)
  run(${WORK_DIR}/examples/example_${example})
endforeach()
if(WITH_CLI)
  run(${prefix}/bin/rotkit --help)
endif()
if(PYTHON)  # the Python package, imported from the prefix alone
  set(preload)
  if(PYTHON_PRELOAD)
    set(preload LD_PRELOAD=${PYTHON_PRELOAD} ASAN_OPTIONS=detect_leaks=0)
  endif()
  run(${CMAKE_COMMAND} -E env PYTHONPATH=${prefix}/${PYTHON_DIR} PYTHONDONTWRITEBYTECODE=1 ${preload} ${PYTHON} -c
      "import rotkit, numpy as np; m = rotkit.chordal_mean(rotkit.random_rotations(10)); assert m.count == 10; print(rotkit.__file__)")
endif()
message(STATUS "installed rotkit found and used by a consumer of each component and of all")
