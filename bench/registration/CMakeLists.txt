# rotkit_bench_registration — `rotkit bench registration`: point-cloud
# registration by rotkit (rotkit::estimate's register_point_clouds), PCL and
# Open3D in one process on the same clouds (docs/benchmarks/registration.md).
# The peers are optional: each is compiled in (tool_pcl.cpp, tool_open3d.cpp)
# only when found; without them the program runs rotkit alone and says
# "peer skipped: install ...". Nothing else in the build needs them.
#
# PCL: the components of its ICP, GICP and SampleConsensusPrerejective (not
# io: the clouds come from rotkit::data's readers, and Debian's pcl_io drags
# in VTK).
# PCL's config also looks for VTK (an optional dependency of its 2d module,
# unused here); Debian's VTK 9.1 config then fails at generate time without
# MPI (VTK::mpi links MPI::MPI_C), so VTK is not looked for in this directory.
set(CMAKE_DISABLE_FIND_PACKAGE_VTK ON)
find_package(PCL 1.10 QUIET COMPONENTS common kdtree search sample_consensus filters features registration)
find_package(Open3D QUIET)
find_package(OpenMP QUIET)
find_package(nanoflann QUIET)  # the evaluator's KD-tree (header-only)

add_executable(rotkit_bench_registration registration_bench.cpp tool_rotkit.cpp)
target_link_libraries(rotkit_bench_registration PRIVATE rotkit::estimate rotkit::data)
if(TARGET nanoflann::nanoflann)
  target_link_libraries(rotkit_bench_registration PRIVATE nanoflann::nanoflann)
endif()
target_compile_definitions(rotkit_bench_registration PRIVATE
  ROTKIT_DEFAULT_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")
# Beside rotkit-bench, where `rotkit bench registration` looks (<build>/bench).
set_target_properties(rotkit_bench_registration PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
rotkit_target_warnings(rotkit_bench_registration)

if(PCL_FOUND)
  message(STATUS "rotkit_bench_registration: PCL ${PCL_VERSION} peer")
  target_sources(rotkit_bench_registration PRIVATE tool_pcl.cpp)
  # GCC 12 flags Eigen's SSE loads of 3-vectors inlined from PCL's headers (-Warray-bounds): not ours.
  set_source_files_properties(tool_pcl.cpp PROPERTIES COMPILE_OPTIONS -Wno-array-bounds)
  target_include_directories(rotkit_bench_registration SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
  target_link_libraries(rotkit_bench_registration PRIVATE ${PCL_LIBRARIES})
  target_compile_definitions(rotkit_bench_registration PRIVATE ROTKIT_BENCH_HAVE_PCL)
else()
  message(STATUS "rotkit_bench_registration: PCL peer skipped: install libpcl-dev")
endif()
if(Open3D_FOUND)
  message(STATUS "rotkit_bench_registration: Open3D ${Open3D_VERSION} peer")
  target_sources(rotkit_bench_registration PRIVATE tool_open3d.cpp)
  target_link_libraries(rotkit_bench_registration PRIVATE Open3D::Open3D)
  target_compile_definitions(rotkit_bench_registration PRIVATE ROTKIT_BENCH_HAVE_OPEN3D)
else()
  message(STATUS "rotkit_bench_registration: Open3D peer skipped: install libopen3d-dev")
endif()
if(OpenMP_CXX_FOUND)
  # omp_set_num_threads: the thread count of Open3D's (OpenMP) loops.
  target_link_libraries(rotkit_bench_registration PRIVATE OpenMP::OpenMP_CXX)
  target_compile_definitions(rotkit_bench_registration PRIVATE ROTKIT_BENCH_HAVE_OPENMP)
endif()

# A few seconds, rotkit alone: the program runs and rotkit recovers the
# synthetic transforms (15 degrees, every local method; 150 degrees, global).
add_test(NAME bench.registration_smoke COMMAND rotkit_bench_registration --smoke)
