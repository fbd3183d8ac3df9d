# Run by ctest: cmake --install, then a consumer project using find_package(rotkit).
file(REMOVE_RECURSE ${WORK_DIR})
set(prefix ${WORK_DIR}/prefix)

function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "failed (${rc}): ${ARGN}\n${out}\n${err}")
  endif()
endfunction()

run(${CMAKE_COMMAND} --install ${ROTKIT_BUILD_DIR} --prefix ${prefix})
foreach(f include/rotkit/core/so3.h lib/cmake/rotkit/rotkitConfig.cmake lib/cmake/rotkit/rotkitConfigVersion.cmake bin/rotkit)
  if(NOT EXISTS ${prefix}/${f})
    message(FATAL_ERROR "install is missing ${f}")
  endif()
endforeach()
# The consumer is built with the flags of this build (a sanitizer build's
# libraries need the sanitizer runtime linked into the consumer too).
run(${CMAKE_COMMAND} -S ${ROTKIT_SOURCE_DIR}/examples -B ${WORK_DIR}/consumer
    -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH=${prefix}
    "-DCMAKE_CXX_FLAGS=${CONSUMER_CXX_FLAGS}" "-DCMAKE_EXE_LINKER_FLAGS=${CONSUMER_LINKER_FLAGS}")
run(${CMAKE_COMMAND} --build ${WORK_DIR}/consumer -j 2)
foreach(example quickstart average_readings fit_points)
  run(${WORK_DIR}/consumer/example_${example})
endforeach()
run(${prefix}/bin/rotkit --help)
if(PYTHON)  # the Python package, imported from the prefix alone
  set(preload)
  if(PYTHON_PRELOAD)
    set(preload LD_PRELOAD=${PYTHON_PRELOAD} ASAN_OPTIONS=detect_leaks=0)
  endif()
  run(${CMAKE_COMMAND} -E env PYTHONPATH=${prefix}/${PYTHON_DIR} PYTHONDONTWRITEBYTECODE=1 ${preload} ${PYTHON} -c
      "import rotkit, numpy as np; m = rotkit.chordal_mean(rotkit.random_rotations(10)); assert m.count == 10; print(rotkit.__file__)")
endif()
message(STATUS "installed rotkit found and used by a consumer project")
