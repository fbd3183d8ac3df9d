# Packaging cannot silently break: install rotkit into a scratch prefix, then
# build a consumer of each package component alone (with the packages it
# must not need made unfindable) and examples/ against find_package(rotkit),
# and run them (install_test.cmake).
set(install_args
    -DROTKIT_BUILD_DIR=${PROJECT_BINARY_DIR}
    -DROTKIT_SOURCE_DIR=${PROJECT_SOURCE_DIR}
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/work
    "-DPYTHON=$<$<TARGET_EXISTS:rotkit_python>:${Python_EXECUTABLE}>"
    -DPYTHON_DIR=${ROTKIT_PYTHON_INSTALL_DIR}
    "-DWITH_CLI=$<TARGET_EXISTS:rotkit>"
    -DCONSUMER_CXX_COMPILER=${CMAKE_CXX_COMPILER}
    "-DCONSUMER_CXX_FLAGS=${CMAKE_CXX_FLAGS}"
    "-DCONSUMER_LINKER_FLAGS=${CMAKE_EXE_LINKER_FLAGS}"
    "-DPYTHON_PRELOAD=${ROTKIT_PYTHON_TEST_PRELOAD}")
# The install itself, once (a fixture); then each consumer is a test of its
# own, so they build in parallel with the rest of the suite.
add_test(NAME install_and_find_package
  COMMAND ${CMAKE_COMMAND} ${install_args} -DSTEP=install -P ${CMAKE_CURRENT_SOURCE_DIR}/install_test.cmake)
set_tests_properties(install_and_find_package PROPERTIES TIMEOUT 300 FIXTURES_SETUP rotkit_installed)
foreach(component core core_ceres data average estimate graph estimate_without_opengv)
  add_test(NAME install_consumer_${component}
    COMMAND ${CMAKE_COMMAND} ${install_args} -DSTEP=consumer -DCOMPONENT=${component}
            -P ${CMAKE_CURRENT_SOURCE_DIR}/install_test.cmake)
  set_tests_properties(install_consumer_${component} PROPERTIES TIMEOUT 300 FIXTURES_REQUIRED rotkit_installed
                       LABELS "install")
endforeach()
add_test(NAME install_examples
  COMMAND ${CMAKE_COMMAND} ${install_args} -DSTEP=examples -P ${CMAKE_CURRENT_SOURCE_DIR}/install_test.cmake)
set_tests_properties(install_examples PROPERTIES TIMEOUT 300 FIXTURES_REQUIRED rotkit_installed LABELS "install")

# The installed binary carries no source-tree path. Labelled: it depends on
# the bench part of issue 14 (harness and its source paths out of `rotkit`).
set(rotkit_sanitized OFF)
if(CMAKE_CXX_FLAGS MATCHES "-fsanitize")
  set(rotkit_sanitized ON)
endif()
add_test(NAME install_binary_has_no_source_paths
  COMMAND ${CMAKE_COMMAND}
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/work
    -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
    -DOBJCOPY=${CMAKE_OBJCOPY}
    -DSANITIZED=${rotkit_sanitized}
    "-DWITH_CLI=$<TARGET_EXISTS:rotkit>"
    -P ${CMAKE_CURRENT_SOURCE_DIR}/no_source_paths.cmake)
set_tests_properties(install_binary_has_no_source_paths PROPERTIES
                     FIXTURES_REQUIRED rotkit_installed LABELS "install"
                     SKIP_REGULAR_EXPRESSION ": skipped")

# pip install from the source tree (pyproject.toml, setup.py), reusing this
# build, and the default prefix's Python folder (pip_install_test.cmake).
if(TARGET rotkit_python)
  set(default_prefix_python_dir)
  if(CMAKE_INSTALL_PREFIX STREQUAL "/usr/local")
    set(default_prefix_python_dir ${ROTKIT_PYTHON_INSTALL_DIR})
  endif()
  add_test(NAME python_pip_install
    COMMAND ${CMAKE_COMMAND}
      -DROTKIT_BUILD_DIR=${PROJECT_BINARY_DIR}
      -DROTKIT_SOURCE_DIR=${PROJECT_SOURCE_DIR}
      -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/pip_work
      -DPYTHON=${Python_EXECUTABLE}
      -DVERSION=${PROJECT_VERSION}
      -DDEFAULT_PREFIX_PYTHON_DIR=${default_prefix_python_dir}
      "-DPYTHON_PRELOAD=${ROTKIT_PYTHON_TEST_PRELOAD}"
      -P ${CMAKE_CURRENT_SOURCE_DIR}/pip_install_test.cmake)
  set_tests_properties(python_pip_install PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE
                       SKIP_REGULAR_EXPRESSION "pip install: skipped")
endif()
