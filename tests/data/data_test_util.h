// Helpers of the data tests: scratch files, quaternion matchers.
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <streambuf>
#include <string>
#include <utility>

#include <Eigen/Geometry>

#include "rotkit/core/error.h"
#include "scratch.h"

namespace rotkit_data_test {

inline constexpr double kPi = 3.14159265358979323846;

/// The shipped excerpt of BROAD trial 05 (data/samples).
inline const std::string kBroadSample = std::string(ROTKIT_SOURCE_DIR) + "/data/samples/broad_trial05_excerpt.csv";

/// The message of the rotkit::Error that `f` throws, "(no error)" when it throws none.
template <typename F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const rotkit::Error& e) {
    return e.what();
  }
  return "(no error)";
}

inline std::string scratch(const std::string& name) {
  return rotkit_test::scratch_path("data_" + name);
}

inline std::string write_text(const std::string& name, const std::string& text) {
  const std::string path = scratch(name);
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

inline std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// Angle between two rotations, sign-invariant (q and -q are one rotation).
inline double angle_between(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  const Eigen::Quaterniond d = a.normalized().conjugate() * b.normalized();
  return 2.0 * std::atan2(d.vec().norm(), std::abs(d.w()));
}

inline std::string shared_data(const std::string& rel) { return std::string(ROTKIT_SHARED_DATA_DIR) + "/" + rel; }

inline bool exists(const std::string& path) { return std::ifstream(path).good(); }

#define ROTKIT_REQUIRE_FILE(path)                                                                      \
  do {                                                                                                 \
    if (!rotkit_data_test::exists(path)) GTEST_SKIP() << (path) << " is absent: shared data not here"; \
  } while (0)

// A stream whose device fails after `good` bytes (an EIO in the middle of a
// file): istream catches the exception and sets badbit.
class FailingBuffer : public std::streambuf {
 public:
  explicit FailingBuffer(std::string good) : good_(std::move(good)) { setg(&good_[0], &good_[0], &good_[0] + good_.size()); }

 protected:
  int_type underflow() override { throw std::ios_base::failure("simulated EIO"); }

 private:
  std::string good_;
};

}  // namespace rotkit_data_test
