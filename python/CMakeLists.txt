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
)
set_target_properties(rotkit_python PROPERTIES
  OUTPUT_NAME _rotkit
  LIBRARY_OUTPUT_DIRECTORY ${ROTKIT_PYTHON_DIR})
target_link_libraries(rotkit_python PRIVATE rotkit::core rotkit::data rotkit::average rotkit::estimate rotkit::graph)
rotkit_target_warnings(rotkit_python)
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

# Installed beside Debian's own modules for the chosen prefix
# (/usr/local/lib/python3/dist-packages by default).
set(ROTKIT_PYTHON_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/python3/dist-packages CACHE PATH
    "Where `cmake --install` puts the rotkit Python package (relative to the prefix)")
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
