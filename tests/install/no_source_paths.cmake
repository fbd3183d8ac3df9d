# Run by ctest after install_and_find_package: the installed `rotkit` binary
# names no path of the source tree (a binary built here must work, and say
# nothing about, where it was built). Debug sections are left out (they name
# the sources by design, and a Release install has none); sanitizer builds
# skip (their runtime reports carry file names on purpose).
#
# Needs the bench branch of issue 14 (the benchmark harness and its
# ROTKIT_SOURCE_DIR / ROTKIT_SHARED_DATA_DIR out of the installed binary):
# before that lands, this test fails, and only this one.
if(SANITIZED)
  message(STATUS "sanitizer build: skipped")
  return()
endif()
if(NOT WITH_CLI)
  message(STATUS "built without the command-line tool: skipped")
  return()
endif()
set(binary ${WORK_DIR}/prefix/bin/rotkit)
if(NOT EXISTS ${binary})
  message(FATAL_ERROR "${binary} is missing: run install_and_find_package first")
endif()
set(stripped ${WORK_DIR}/rotkit.stripped)
execute_process(COMMAND ${OBJCOPY} --strip-debug ${binary} ${stripped} RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "objcopy --strip-debug failed: ${err}")
endif()
string(REGEX REPLACE "([][+.*()^$?|\\])" "\\\\\\1" source_dir_regex "${SOURCE_DIR}")
file(STRINGS ${stripped} with_source_paths REGEX "${source_dir_regex}")
if(with_source_paths)
  list(REMOVE_DUPLICATES with_source_paths)
  list(JOIN with_source_paths "\n  " listed)
  message(FATAL_ERROR "the installed rotkit names the source tree ${SOURCE_DIR} "
                      "(expected to fail until the bench part of issue 14 lands):\n  ${listed}")
endif()
message(STATUS "the installed rotkit names no path under ${SOURCE_DIR}")
