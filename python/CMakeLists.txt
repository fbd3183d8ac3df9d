# Python bindings (pybind11): the `rotkit` package, wiring core, data, average
# and estimate together as the command line does. Built into
# ${CMAKE_BINARY_DIR}/python/rotkit; tests in python/tests run under ctest.

# Debian's numpy and scipy belong to /usr/bin/python3: prefer it to a python3
# that happens to be first on PATH (pyenv, a venv without numpy).
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter for the bindings")
endif()
# Missing prerequisites skip the bindings with a warning rather than failing
# the C++ build (scripts/setup.sh installs them; CI therefore builds them).
find_package(Python 3 COMPONENTS Interpreter Development.Module QUIET)
if(Python_FOUND)
  set(PYBIND11_FINDPYTHON ON)
  find_package(pybind11 2.6 CONFIG QUIET)
endif()
if(NOT Python_FOUND OR NOT pybind11_FOUND)
  message(WARNING "Python bindings skipped: pybind11 or the Python headers are missing "
                  "(Debian: apt-get install pybind11-dev python3-dev), or pass -DROTKIT_BUILD_PYTHON=OFF")
  return()
endif()

set(ROTKIT_PYTHON_DIR ${CMAKE_BINARY_DIR}/python/rotkit)
pybind11_add_module(rotkit_python NO_EXTRAS  # no LTO: keeps the build quick and its output clean
  src/module.cpp
  src/arrays.cpp
  src/bind_core.cpp
  src/bind_average.cpp
  src/bind_estimate.cpp
  src/bind_data.cpp
  src/bind_evaluate.cpp
  src/bind_graph.cpp
  src/bind_rotation.cpp
  src/bind_rotation_ops.cpp
  src/bind_register.cpp
)
set_target_properties(rotkit_python PROPERTIES
  OUTPUT_NAME _rotkit
  LIBRARY_OUTPUT_DIRECTORY ${ROTKIT_PYTHON_DIR})
target_link_libraries(rotkit_python PRIVATE rotkit::core rotkit::data rotkit::average rotkit::estimate rotkit::graph)
rotkit_target_warnings(rotkit_python)
rotkit_front_end_options(rotkit_python)
configure_file(rotkit/__init__.py ${ROTKIT_PYTHON_DIR}/__init__.py @ONLY)
# Every other module of the package as it is (rotkit.evaluate and its plots,
# the Rotation class, Slerp, RotationSpline, ...).
file(GLOB python_modules CONFIGURE_DEPENDS RELATIVE ${CMAKE_CURRENT_SOURCE_DIR}/rotkit ${CMAKE_CURRENT_SOURCE_DIR}/rotkit/*.py)
list(REMOVE_ITEM python_modules __init__.py)
set(python_module_outputs ${ROTKIT_PYTHON_DIR}/__init__.py)
foreach(py_module ${python_modules})
  configure_file(rotkit/${py_module} ${ROTKIT_PYTHON_DIR}/${py_module} COPYONLY)
  list(APPEND python_module_outputs ${ROTKIT_PYTHON_DIR}/${py_module})
endforeach()

# Installed where the interpreter looks for the prefix's packages, as the
# interpreter itself says (site.getsitepackages()): Debian's /usr/bin/python3
# searches /usr/local/lib/python3.X/dist-packages for the default prefix
# /usr/local (not lib/python3/dist-packages, its own packages' folder under
# /usr), a venv's python its lib/python3.X/site-packages. A prefix the
# interpreter does not search gets sysconfig's posix_prefix layout
# (lib/python3.X/site-packages), to be put on PYTHONPATH. ROTKIT_PYTHON_SITE_DIR
# (relative to the prefix) overrides the choice.
set(ROTKIT_PYTHON_SITE_DIR "" CACHE PATH
    "Where `cmake --install` puts the rotkit Python package, relative to the prefix (empty: asked from the interpreter)")
if(ROTKIT_PYTHON_SITE_DIR)
  set(python_install_dir ${ROTKIT_PYTHON_SITE_DIR})
else()
  execute_process(
    COMMAND ${Python_EXECUTABLE} -c [=[
import os, site, sys, sysconfig
prefix = os.path.realpath(sys.argv[1])
for d in site.getsitepackages():
    d = os.path.realpath(d)
    if os.path.dirname(d).startswith(prefix + os.sep):
        print(os.path.relpath(d, prefix), end="")
        break
else:
    d = sysconfig.get_path("platlib", "posix_prefix", vars={"base": prefix, "platbase": prefix})
    print(os.path.relpath(d, prefix), end="")
]=] ${CMAKE_INSTALL_PREFIX}
    OUTPUT_VARIABLE python_install_dir RESULT_VARIABLE python_dir_rc)
  if(NOT python_dir_rc EQUAL 0 OR NOT python_install_dir)
    message(FATAL_ERROR "cannot ask ${Python_EXECUTABLE} where its packages go (exit ${python_dir_rc}): "
                        "set ROTKIT_PYTHON_SITE_DIR")
  endif()
endif()
# Read by tests/install (another directory scope): in the cache.
set(ROTKIT_PYTHON_INSTALL_DIR ${python_install_dir} CACHE INTERNAL "rotkit's Python package folder, relative to the prefix")
message(STATUS "rotkit Python package installs into ${CMAKE_INSTALL_PREFIX}/${ROTKIT_PYTHON_INSTALL_DIR}")
# The command line (cli/, configured before this folder, so it could not see
# the folder above) finds the package beside itself for `evaluate --plot`:
# it gets the same relative folder.
if(TARGET rotkit AND NOT IS_ABSOLUTE "${ROTKIT_PYTHON_INSTALL_DIR}")
  get_target_property(cli_definitions rotkit COMPILE_DEFINITIONS)
  if(NOT cli_definitions)
    set(cli_definitions)
  endif()
  list(FILTER cli_definitions EXCLUDE REGEX "^ROTKIT_PYTHON_INSTALL_RELDIR=")
  list(APPEND cli_definitions "ROTKIT_PYTHON_INSTALL_RELDIR=\"${ROTKIT_PYTHON_INSTALL_DIR}\"")
  set_property(TARGET rotkit PROPERTY COMPILE_DEFINITIONS ${cli_definitions})
endif()
install(TARGETS rotkit_python LIBRARY DESTINATION ${ROTKIT_PYTHON_INSTALL_DIR}/rotkit)
install(FILES ${python_module_outputs}
        DESTINATION ${ROTKIT_PYTHON_INSTALL_DIR}/rotkit)

# A sanitizer build (scripts/sanitize.sh) names its runtime here: the
# instrumented extension then runs inside the uninstrumented interpreter with
# that runtime preloaded, without the leak check (the interpreter keeps its own
# allocations at exit).
set(ROTKIT_PYTHON_TEST_PRELOAD "" CACHE FILEPATH "Library preloaded into the Python tests (a sanitizer runtime)")
if(ROTKIT_BUILD_TESTS)
  file(GLOB python_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_*.py)
  foreach(test_file ${python_tests})
    get_filename_component(test_name ${test_file} NAME_WE)
    add_test(NAME python.${test_name}
             COMMAND ${Python_EXECUTABLE} -m unittest -v ${test_name}
             WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/tests)
    set(python_test_environment
        "PYTHONPATH=${CMAKE_BINARY_DIR}/python;PYTHONDONTWRITEBYTECODE=1;ROTKIT_SHARED_DATA_DIR=${PROJECT_SOURCE_DIR}/../shared/data")
    # The command line, where built: the Python means must refuse what `rotkit average` refuses.
    if(TARGET rotkit)
      list(APPEND python_test_environment "ROTKIT_CLI=$<TARGET_FILE:rotkit>")
    endif()
    if(ROTKIT_PYTHON_TEST_PRELOAD)
      list(APPEND python_test_environment "LD_PRELOAD=${ROTKIT_PYTHON_TEST_PRELOAD}"
           "ASAN_OPTIONS=detect_leaks=0:abort_on_error=1")
    endif()
    set_tests_properties(python.${test_name} PROPERTIES
      ENVIRONMENT "${python_test_environment}"
      SKIP_RETURN_CODE 77)
  endforeach()
endif()
