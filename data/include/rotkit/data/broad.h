// The BROAD IMU CSV (Laidig, Caruso, Cereatti, Seel, "BROAD - A benchmark for
// robust inertial orientation estimation", Data 6(7), 2021; CC-BY-4.0) and a
// detector of its still segments.
//
// Columns (header line required to match): t_s, gyr_x, gyr_y, gyr_z (rad/s),
// acc_x, acc_y, acc_z (m/s^2), mag_x, mag_y, mag_z (uT), opt_qw, opt_qx,
// opt_qy, opt_qz, opt_px, opt_py, opt_pz (m), movement (0 still / 1 moving,
// as labelled by the dataset; any other value is an error). All vectors are in the IMU (sensor) frame
// except the optical pose: opt_q is wxyz and rotates sensor-frame vectors
// into the optical (ENU-like) world frame, v_world = R(opt_q) v_sensor, which
// is rotkit's convention as written.
//
// Missing optical data: the motion-capture system loses the markers at times
// (in trial 05 the first 1159 samples, 7 more near sample 1183 and the last
// 843): those rows carry NaN in all four opt_q columns (and usually opt_p).
// They are valid rows with has_optical = false; a NaN anywhere else (or in
// only some of the four quaternion columns) is an error.
//
// Other IMU recordings: a column mapping (BroadReader::Options::columns,
// `rotkit still-segments --columns`) reads any CSV of numbers whose rows hold
// a time and the gyroscope, optionally the accelerometer, magnetometer, an
// orientation quaternion (the reference the still segments are averaged
// from) and a position; and read_broad_hdf5() reads BROAD's HDF5 files.
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "rotkit/data/number_table.h"

namespace rotkit {
namespace data {

struct BroadSample {
  std::size_t line = 0;   ///< 1-based line in the file
  std::size_t index = 0;  ///< 0-based data row
  double time_s = 0;
  Eigen::Vector3d gyr = Eigen::Vector3d::Zero();  ///< rad/s, sensor frame
  Eigen::Vector3d acc = Eigen::Vector3d::Zero();  ///< m/s^2, sensor frame (specific force: +g up at rest)
  Eigen::Vector3d mag = Eigen::Vector3d::Zero();  ///< uT, sensor frame
  bool has_acc = true;  ///< false when a column mapping has no accelerometer
  bool has_mag = true;  ///< false when a column mapping has no magnetometer
  bool has_optical = false;
  Eigen::Quaterniond optical = Eigen::Quaterniond::Identity();  ///< sensor -> world, canonical
  bool has_optical_position = false;
  Eigen::Vector3d optical_position = Eigen::Vector3d::Zero();
  int movement = 0;
};

/// Where each field of an IMU table is: 0-based columns, -1 when absent.
/// Required: t and gyr (3); all-or-none: acc (3), mag (3), q (4, w x y z),
/// pos (3); optional: movement (0 still / 1 moving).
struct ImuColumns {
  int t = -1;
  int gyr[3] = {-1, -1, -1};
  int acc[3] = {-1, -1, -1};
  int mag[3] = {-1, -1, -1};
  int q[4] = {-1, -1, -1, -1};  ///< qw, qx, qy, qz
  int pos[3] = {-1, -1, -1};
  int movement = -1;
  /// Columns a row must have at least (the largest index + 1).
  int width() const;
};

/// Parses a mapping "t=0,gyr_x=1,gyr_y=2,gyr_z=3,qw=t_qw,..." into columns:
/// each value is a 0-based column index or a name of `header` (the file's
/// header line; exact match). Field names: t, gyr_x gyr_y gyr_z, acc_x ..,
/// mag_x .., qw qx qy qz, px py pz, movement; BROAD's own names (t_s,
/// opt_qw, opt_px, ...) are accepted too. Throws InvalidInput naming the
/// field: unknown field or column name, a field given twice, two fields on one
/// column, a required field missing, a group given in part.
ImuColumns parse_imu_columns(const std::string& spec, const std::vector<std::string>& header);

/// Streams a BROAD CSV (or .csv.gz). Throws ParseError("FILE:LINE: what"), or
/// with `lenient` skips and counts bad rows.
class BroadReader {
 public:
  struct Options {
    bool lenient = false;
    /// Accepted | |opt_q| - 1 |; the file has 9 significant digits.
    double quaternion_tolerance = 1e-3;
    /// A column mapping (parse_imu_columns' spec) for any IMU CSV instead of
    /// BROAD's header; "" for BROAD. With a mapping the header line is
    /// optional (needed only for names in the spec); NaN is accepted in the
    /// optional groups (a group with a NaN is missing on that row: all four
    /// quaternion entries NaN, or the row is refused) and refused in t, gyr.
    std::string columns;
    /// Seconds per unit of the time column (1e-9 for nanoseconds).
    double time_scale = 1;
  };
  static std::unique_ptr<BroadReader> open(const std::string& path, Options options);
  static std::unique_ptr<BroadReader> open(const std::string& path) { return open(path, Options{}); }
  bool next(BroadSample& sample);
  const std::string& source() const { return table_->source(); }
  std::size_t line() const { return table_->line(); }
  std::size_t skipped() const { return table_->skipped(); }
  const std::vector<std::string>& skipped_messages() const { return table_->skipped_messages(); }

  static constexpr int kColumns = 18;
  /// The expected header names, in order.
  static const std::vector<std::string>& column_names();

 private:
  explicit BroadReader(std::unique_ptr<NumberTableReader> table, Options options);
  std::unique_ptr<NumberTableReader> table_;
  Options options_;
  NumberRow row_;
  std::size_t index_ = 0;
  bool header_checked_ = false;
  bool mapped_ = false;
  ImuColumns columns_;
  bool next_mapped(BroadSample& sample);
};

/// Reads a whole BROAD file.
std::vector<BroadSample> read_broad(const std::string& path, BroadReader::Options options = {});

/// Whether this build reads HDF5 (libhdf5, found when rotkit was configured).
bool have_hdf5();

/// Reads a BROAD HDF5 file (the dataset's data_hdf5/*.hdf5): datasets
/// imu_gyr, imu_acc, imu_mag (N x 3), opt_quat (N x 4, w x y z, NaN rows
/// where the markers were lost), opt_pos (N x 3, optional), movement (N,
/// optional) and the root attribute sampling_rate (Hz): sample i is at
/// t = i / sampling_rate (the CSV's t_s). The same samples as the CSV, the
/// same checks (`lenient` skips bad rows). Errors: InvalidInput
/// "FILE: dataset NAME: what" (row k for a bad value: 0-based); built
/// without HDF5: InvalidInput saying so.
std::vector<BroadSample> read_broad_hdf5(const std::string& path, BroadReader::Options options = {});

/// Whether `path` looks like HDF5 by its name (.hdf5, .h5).
bool is_hdf5_path(const std::string& path);

/// A still segment: samples [begin, end) (0-based data-row indices).
struct StillSegment {
  std::size_t begin = 0;
  std::size_t end = 0;
  double t_begin_s = 0;  ///< time of sample `begin`
  double t_end_s = 0;    ///< time of sample end - 1
  std::size_t size() const { return end - begin; }
};

struct StillSegmentOptions {
  /// A sample is still when |gyr| < this (rad/s).
  double gyro_threshold_rad_s = 0.05;
  /// A run of still samples is a segment when (count * sample period) > this.
  /// The sample period is the median time step of the run (285.7 Hz in BROAD).
  double min_duration_s = 2.0;
  /// A time step larger than this ends a run (excerpts that join pieces of a
  /// recording, like data/samples/broad_trial05_excerpt.csv, have such gaps).
  double max_gap_s = 0.05;
};

/// Streaming detector: add() every sample in order, then finish(). Memory is
/// O(number of segments). With the defaults it reproduces the segments that
/// ../shared/data/SOURCES.md lists for trial 05: [0,10068), [19461,21655),
/// [28884,35613), [42016,44908), [51053,59212).
class StillSegmentDetector {
 public:
  explicit StillSegmentDetector(StillSegmentOptions options = {}) : options_(options) {}
  void add(std::size_t index, double time_s, const Eigen::Vector3d& gyr);
  std::vector<StillSegment> finish();

 private:
  void close_run();
  StillSegmentOptions options_;
  std::vector<StillSegment> segments_;
  bool in_run_ = false;
  StillSegment run_;
  std::size_t run_count_ = 0;
  double last_time_ = 0;
  bool have_last_ = false;
  std::size_t last_index_ = 0;
};

std::vector<StillSegment> detect_still_segments(const std::vector<BroadSample>& samples,
                                                StillSegmentOptions options = {});

}  // namespace data
}  // namespace rotkit
