# Per-target warning flags (never global: see STYLE.md, "CMake").
function(rotkit_target_warnings target)
  if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic)
  endif()
  get_target_property(type ${target} TYPE)
  if(CMAKE_CXX_COMPILER_ID MATCHES "Clang" AND type STREQUAL "EXECUTABLE")
    # GoogleTest's documented TYPED_TEST_SUITE(Name, Types) leaves the macro's
    # variadic parameter empty: valid C++20, which clang's -Wpedantic flags
    # in C++17 (GCC does not).
    target_compile_options(${target} PRIVATE -Wno-gnu-zero-variadic-macro-arguments)
  endif()
endfunction()

# rotkit_add_package_component(NAME): NAME is a component of the installed
# package (find_package(rotkit COMPONENTS NAME)), exported as rotkit::NAME
# through its own export set rotkit-NAME-targets. Components are listed in the
# order they are added, which is their dependency order (a module uses only
# modules added before it); the top-level CMakeLists writes what each needs.
function(rotkit_add_package_component name)
  set_property(GLOBAL APPEND PROPERTY ROTKIT_PACKAGE_COMPONENTS ${name})
endfunction()

# rotkit_add_module(NAME SOURCES... PUBLIC_DEPS... PRIVATE_DEPS...): one library
# per module folder, exported as rotkit::NAME (package component NAME) with
# its headers under include/rotkit/NAME/.
function(rotkit_add_module name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(rotkit_${name} ${ARG_SOURCES})
  add_library(rotkit::${name} ALIAS rotkit_${name})
  set_target_properties(rotkit_${name} PROPERTIES EXPORT_NAME ${name})
  target_include_directories(rotkit_${name} PUBLIC
      $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
      $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_compile_features(rotkit_${name} PUBLIC cxx_std_17)
  target_link_libraries(rotkit_${name} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  rotkit_target_warnings(rotkit_${name})
  rotkit_add_package_component(${name})
  install(TARGETS rotkit_${name} EXPORT rotkit-${name}-targets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
          RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endfunction()

# Extra compiler options for the Python extension and the benchmark harness
# only, e.g. -O0 in the sanitizer build (scripts/sanitize.sh): they hold no
# domain logic, and compiling them unoptimized takes a third less time there
# while the libraries they call keep the build type's flags. (Not the
# command line: the CLI tests run it ~800 times, and at -O0 its own parsing
# and formatting cost more test time than the compile saved.) Empty by default.
set(ROTKIT_FRONT_END_COMPILE_OPTIONS "" CACHE STRING "compiler options added to the Python and benchmark-harness targets")
function(rotkit_front_end_options target)
  if(ROTKIT_FRONT_END_COMPILE_OPTIONS)
    separate_arguments(options UNIX_COMMAND "${ROTKIT_FRONT_END_COMPILE_OPTIONS}")
    target_compile_options(${target} PRIVATE ${options})
  endif()
endfunction()
