# readme.examples: every ```sh / ```python example of README.md runs as written,
# in scratch folders, with the built rotkit first on PATH and the built Python
# package on PYTHONPATH (tests/readme/run_readme_examples.py says how blocks opt
# out and what a trailing "# exit N" means). Seconds.
if(TARGET rotkit)
  if(Python_EXECUTABLE)
    set(ROTKIT_README_PYTHON ${Python_EXECUTABLE})
  else()
    find_program(ROTKIT_README_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
  endif()
  if(ROTKIT_README_PYTHON)
    add_test(NAME readme.examples
             COMMAND ${ROTKIT_README_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/run_readme_examples.py
                     --readme ${PROJECT_SOURCE_DIR}/README.md
                     --bin-dir $<TARGET_FILE_DIR:rotkit>
                     --python-dir ${CMAKE_BINARY_DIR}/python
                     --shared-data ${PROJECT_SOURCE_DIR}/../shared/data)
    # A sanitizer build preloads its runtime into the Python examples (python/CMakeLists.txt).
    set_tests_properties(readme.examples PROPERTIES TIMEOUT 300
                         ENVIRONMENT "ROTKIT_PYTHON_TEST_PRELOAD=${ROTKIT_PYTHON_TEST_PRELOAD}")
    # The runner itself on fixture READMEs (failures caught, skips justified).
    add_test(NAME readme.runner
             COMMAND ${ROTKIT_README_PYTHON} -m unittest -v test_run_readme_examples
             WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
    set_tests_properties(readme.runner PROPERTIES TIMEOUT 120 ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")
  endif()
endif()
