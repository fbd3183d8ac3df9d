# Packaging cannot silently break: install rotkit into a scratch prefix, then
# configure and build examples/ against it with find_package(rotkit), and run
# an example from that build.
add_test(NAME install_and_find_package
  COMMAND ${CMAKE_COMMAND}
    -DROTKIT_BUILD_DIR=${PROJECT_BINARY_DIR}
    -DROTKIT_SOURCE_DIR=${PROJECT_SOURCE_DIR}
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/work
    "-DPYTHON=$<$<TARGET_EXISTS:rotkit_python>:${Python_EXECUTABLE}>"
    -DPYTHON_DIR=${ROTKIT_PYTHON_INSTALL_DIR}
    "-DCONSUMER_CXX_FLAGS=${CMAKE_CXX_FLAGS}"
    "-DCONSUMER_LINKER_FLAGS=${CMAKE_EXE_LINKER_FLAGS}"
    "-DPYTHON_PRELOAD=${ROTKIT_PYTHON_TEST_PRELOAD}"
    -P ${CMAKE_CURRENT_SOURCE_DIR}/install_test.cmake)
set_tests_properties(install_and_find_package PROPERTIES TIMEOUT 900 RUN_SERIAL TRUE)
