# Run by ctest: `pip install --no-build-isolation --no-deps --target DIR .` from
# the source tree, reusing this build's CMake folder (setup.py only builds the
# target rotkit_python there, already up to date: seconds), then rotkit
# imported from DIR alone by the interpreter with a clean environment (no
# build tree on any path). Also: the folder `cmake --install` uses for the
# default prefix /usr/local is one the interpreter searches without PYTHONPATH.
file(REMOVE_RECURSE ${WORK_DIR})
file(MAKE_DIRECTORY ${WORK_DIR})
set(target ${WORK_DIR}/site)

function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "failed (${rc}): ${ARGN}\n${out}\n${err}")
  endif()
  set(run_output "${out}" PARENT_SCOPE)
endfunction()

execute_process(COMMAND ${PYTHON} -m pip --version RESULT_VARIABLE rc OUTPUT_QUIET ERROR_QUIET)
if(NOT rc EQUAL 0)
  message(STATUS "pip install: skipped: no pip for ${PYTHON} (Debian: apt-get install python3-pip)")
  return()
endif()

run(${CMAKE_COMMAND} -E env ROTKIT_CMAKE_BUILD_DIR=${ROTKIT_BUILD_DIR} ROTKIT_BUILD_BASE=${WORK_DIR}/setuptools
    PIP_NO_INDEX=1 PIP_DISABLE_PIP_VERSION_CHECK=1 PIP_NO_CACHE_DIR=1
    ${PYTHON} -m pip install --no-build-isolation --no-deps --target ${target} ${ROTKIT_SOURCE_DIR})
foreach(f rotkit/__init__.py rotkit/_rotation.py)
  if(NOT EXISTS ${target}/${f})
    message(FATAL_ERROR "pip install put no ${f} into ${target}")
  endif()
endforeach()

# A clean environment (env -i): only PYTHONPATH to the target folder. The
# import must come from there, with the version CMake configured.
set(preload)
if(PYTHON_PRELOAD)
  set(preload LD_PRELOAD=${PYTHON_PRELOAD} ASAN_OPTIONS=detect_leaks=0)
endif()
run(env -i PYTHONPATH=${target} PYTHONDONTWRITEBYTECODE=1 ${preload} ${PYTHON} -c
    "import os, rotkit, numpy as np
assert os.path.realpath(rotkit.__file__).startswith(os.path.realpath('${target}')), rotkit.__file__
assert rotkit.__version__ == '${VERSION}', rotkit.__version__
m = rotkit.chordal_mean(rotkit.random_rotations(10, seed=1))
assert m.count == 10
print(rotkit.__file__)")
message(STATUS "pip install --target: rotkit imported from ${run_output}")

# cmake --install with the default prefix: the package folder is searched by
# this interpreter (site.getsitepackages()), so no PYTHONPATH is needed.
if(DEFAULT_PREFIX_PYTHON_DIR)
  run(env -i ${PYTHON} -c
      "import os, site, sys
d = os.path.realpath('/usr/local/${DEFAULT_PREFIX_PYTHON_DIR}')
searched = [os.path.realpath(p) for p in site.getsitepackages()]
sys.exit(0 if d in searched else 'not searched by ' + sys.executable + ': ' + d + ' (searched: ' + ', '.join(searched) + ')')")
  message(STATUS "cmake --install with prefix /usr/local: /usr/local/${DEFAULT_PREFIX_PYTHON_DIR} is on the interpreter's path")
endif()
