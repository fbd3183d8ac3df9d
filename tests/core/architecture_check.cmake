# Keeps docs/architecture.md true (run by ctest, cmake -P):
#   MODE=layering: each module's CMakeLists.txt links, and each module's
#     sources and headers include, only the modules the page allows;
#   MODE=doc_paths: every repository path the page names (in backticks) exists.
# SOURCE_DIR: the repository.
cmake_minimum_required(VERSION 3.16)

# The rule of docs/architecture.md: a module uses itself and these.
set(allowed_core core_ceres)
set(allowed_data core)
set(allowed_average core core_ceres)
set(allowed_estimate core core_ceres)
set(allowed_graph core core_ceres average)
set(modules core data average estimate graph)
# Every name a link line could refer to (libraries, front ends).
set(known_targets core core_ceres data average estimate graph bench_accuracy python cli)

set(problems "")
if(MODE STREQUAL "layering")
  set(checked 0)
  foreach(module IN LISTS modules)
    if(NOT EXISTS ${SOURCE_DIR}/${module}/CMakeLists.txt)
      continue()  # graph: not yet
    endif()
    math(EXPR checked "${checked} + 1")
    set(allowed ${module} ${allowed_${module}})
    # Link lines: rotkit::NAME and rotkit_NAME that name a rotkit target.
    file(READ ${SOURCE_DIR}/${module}/CMakeLists.txt cmake_text)
    string(REGEX REPLACE "#[^\n]*" "" cmake_text "${cmake_text}")  # comments name modules freely
    string(REGEX MATCHALL "rotkit(::|_)[a-z_]+" references "${cmake_text}")
    foreach(reference IN LISTS references)
      string(REGEX REPLACE "^rotkit(::|_)" "" name "${reference}")
      if(name IN_LIST known_targets AND NOT name IN_LIST allowed)
        string(APPEND problems "\n  ${module}/CMakeLists.txt links ${reference} (allowed: ${allowed})")
      endif()
    endforeach()
    # Includes: "rotkit/NAME/..." in the module's headers and sources.
    file(GLOB_RECURSE files ${SOURCE_DIR}/${module}/include/*.h ${SOURCE_DIR}/${module}/src/*.h
                            ${SOURCE_DIR}/${module}/src/*.cpp)
    foreach(file IN LISTS files)
      file(STRINGS ${file} includes REGEX "^[ \t]*#[ \t]*include[ \t]*[<\"]rotkit/")
      foreach(line IN LISTS includes)
        string(REGEX REPLACE "^[^<\"]*[<\"]rotkit/([^/]+)/.*$" "\\1" name "${line}")
        if(NOT name IN_LIST allowed)
          file(RELATIVE_PATH relative ${SOURCE_DIR} ${file})
          string(APPEND problems "\n  ${relative}: ${line} (module ${module} may use: ${allowed})")
        endif()
      endforeach()
    endforeach()
  endforeach()
  if(checked LESS 4)
    string(APPEND problems "\n  only ${checked} module folders found under ${SOURCE_DIR}")
  endif()
elseif(MODE STREQUAL "doc_paths")
  file(READ ${SOURCE_DIR}/docs/architecture.md page)
  string(REGEX MATCHALL "`[A-Za-z0-9_./-]+/[A-Za-z0-9_./-]*`" quoted "${page}")
  list(REMOVE_DUPLICATES quoted)
  set(checked 0)
  foreach(token IN LISTS quoted)
    string(REGEX REPLACE "^`(.*)`$" "\\1" path "${token}")
    if(path MATCHES "^rotkit/([a-z_]+)/")  # an include path: rotkit/<module>/... is <module>/include/rotkit/<module>/...
      set(path "${CMAKE_MATCH_1}/include/${path}")
    endif()
    math(EXPR checked "${checked} + 1")
    if(NOT EXISTS ${SOURCE_DIR}/${path})
      string(APPEND problems "\n  docs/architecture.md names ${path}, which does not exist")
    endif()
  endforeach()
  if(checked LESS 8)
    string(APPEND problems "\n  docs/architecture.md names only ${checked} paths: is the page still there?")
  endif()
else()
  message(FATAL_ERROR "MODE must be layering or doc_paths")
endif()

if(problems)
  message(FATAL_ERROR "docs/architecture.md is no longer true:${problems}")
endif()
message(STATUS "docs/architecture.md: ${MODE} holds (${checked} checked)")
