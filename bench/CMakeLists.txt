# Benchmark programs (Google Benchmark), peers timed in the same run.

# The machinery of `rotkit bench` (accuracy sweeps, scorecard, report) and its
# program rotkit-bench; the CLI adds it first.
if(NOT TARGET rotkit-bench)
  add_subdirectory(accuracy)
endif()

# rotkit core vs Eigen (compose, rotate, quat<->matrix, exp, log, slerp), ratio table at the end.
add_executable(rotkit_bench_core core_speed.cpp)
target_link_libraries(rotkit_bench_core PRIVATE rotkit::core benchmark::benchmark)
rotkit_target_warnings(rotkit_bench_core)

# rotkit::estimate: Wahba accuracy against Shuster's covariance; Kabsch per point beside
# Eigen's umeyama, OpenGV's threept_arun and scipy's align_vectors; Wahba solves of 10.
add_executable(rotkit_bench_estimate estimate_fit_bench.cpp)
target_link_libraries(rotkit_bench_estimate PRIVATE rotkit::estimate rotkit_opengv_wrapper)
target_compile_definitions(rotkit_bench_estimate PRIVATE ROTKIT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
rotkit_target_warnings(rotkit_bench_estimate)

# rotkit::average: RMS error of every mean over the Cramer-Rao bound (N = 10, 100, 1000;
# sigma = 0.5, 2, 10 deg), and speed per sample beside an Eigen-only loop and scipy's
# Rotation.mean (bench/scripts/average_scipy_mean.py).
add_executable(rotkit_bench_average_accuracy average_accuracy.cpp)
target_link_libraries(rotkit_bench_average_accuracy PRIVATE rotkit::average)
rotkit_target_warnings(rotkit_bench_average_accuracy)
add_executable(rotkit_bench_average_speed average_speed.cpp)
target_link_libraries(rotkit_bench_average_speed PRIVATE rotkit::average)
target_compile_definitions(rotkit_bench_average_speed PRIVATE ROTKIT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
rotkit_target_warnings(rotkit_bench_average_speed)

# rotkit::estimate's trajectory evaluation (association, SE(3) alignment, APE, RPE) on 1e6 poses.
add_executable(rotkit_bench_trajectory_evaluation trajectory_evaluation_bench.cpp)
target_link_libraries(rotkit_bench_trajectory_evaluation PRIVATE rotkit::estimate)
rotkit_target_warnings(rotkit_bench_trajectory_evaluation)

# core's batched residual kernels (AVX2 + FMA and baseline) beside so3::log_quat, libm atan2 and
# Eigen's AngleAxisd loops, at n = 1e3, 1e5, 1e6; ns per sample and ratios.
add_executable(rotkit_bench_residual residual_speed.cpp)
target_link_libraries(rotkit_bench_residual PRIVATE rotkit::core benchmark::benchmark)
rotkit_target_warnings(rotkit_bench_residual)

# Cross-checks of the surprising peer ratios (Eigen::umeyama, OpenGV): separate plain-chrono programs.
add_subdirectory(crosscheck)

# rotkit::data's number-table and csv readers (file, stdin, pipe; 1 and 2 threads) in MB/s beside a
# std::ifstream >> double loop, std::from_chars over memory, numpy.loadtxt and pandas.read_csv
# (bench/parse_speed_peers.py, when installed), with ratios.
add_executable(rotkit_bench_parse_speed parse_speed.cpp)
target_link_libraries(rotkit_bench_parse_speed PRIVATE rotkit::data)
target_compile_definitions(rotkit_bench_parse_speed PRIVATE ROTKIT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
rotkit_target_warnings(rotkit_bench_parse_speed)

# Point-cloud registration (rotkit::estimate) beside PCL and Open3D when installed (optional peers), in one
# process on the same clouds; `rotkit bench registration` runs it (docs/benchmarks/registration.md).
add_subdirectory(registration)
