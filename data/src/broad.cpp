#include "rotkit/data/broad.h"

#include <cmath>

#include "rotkit/core/error.h"
#include "rotkit/core/quaternion.h"

namespace rotkit {
namespace data {

const std::vector<std::string>& BroadReader::column_names() {
  static const std::vector<std::string> names = {
      "t_s",    "gyr_x",  "gyr_y",  "gyr_z",  "acc_x",  "acc_y",  "acc_z",  "mag_x",  "mag_y",
      "mag_z",  "opt_qw", "opt_qx", "opt_qy", "opt_qz", "opt_px", "opt_py", "opt_pz", "movement"};
  return names;
}

BroadReader::BroadReader(std::unique_ptr<NumberTableReader> table, Options options)
    : table_(std::move(table)), options_(options) {}

std::unique_ptr<BroadReader> BroadReader::open(const std::string& path, Options options) {
  NumberTableReader::Options table_options;
  table_options.allow_header = true;
  table_options.allow_non_finite = true;  // NaN marks missing optical data; checked per column below
  table_options.lenient = options.lenient;
  return std::unique_ptr<BroadReader>(new BroadReader(NumberTableReader::open(path, table_options), options));
}

bool BroadReader::next(BroadSample& s) {
  while (table_->next(row_)) {
    const std::size_t line = row_.line;
    const std::size_t index = index_++;  // the data row, counted also when the row is rejected
    if (!header_checked_) {
      header_checked_ = true;
      const auto& header = table_->header();
      if (header.empty()) {
        table_->fail(line, "a BROAD CSV starts with the header line t_s,gyr_x,...,movement");
      }
      if (header != column_names()) {
        std::string expect;
        for (const auto& n : column_names()) expect += (expect.empty() ? "" : ",") + n;
        table_->fail(table_->header_line(), "unexpected BROAD header (expected " + expect + ")");
      }
    }
    const auto& v = row_.values;
    if (static_cast<int>(v.size()) != kColumns) {
      table_->reject(line, (row_.unterminated ? "truncated last line: " : "") + std::string("a BROAD row has ") +
                               std::to_string(kColumns) + " columns, found " + std::to_string(v.size()));
      continue;
    }
    bool ok = true;
    for (int k : {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 17}) {
      if (!std::isfinite(v[k])) {
        table_->reject(line, "column " + std::to_string(k + 1) + " (" + column_names()[k] +
                                 ") is not finite; only the optical columns may be NaN");
        ok = false;
        break;
      }
    }
    if (!ok) continue;
    // The dataset labels 0 (still) or 1 (moving); anything else is not a
    // label (and a huge value would not even convert to int).
    if (v[17] != 0.0 && v[17] != 1.0) {
      table_->reject(line, "column 18 (movement) is " + quote_for_message(table_->field_text(17)) +
                               ", expected 0 (still) or 1 (moving)");
      continue;
    }
    int nan_q = 0;
    for (int k = 10; k < 14; ++k) nan_q += std::isnan(v[k]) ? 1 : 0;
    if (nan_q != 0 && nan_q != 4) {
      table_->reject(line, "optical quaternion is partly NaN (all four or none)");
      continue;
    }
    s.has_optical = nan_q == 0;
    if (s.has_optical) {
      try {
        s.optical = canonical(checked_unit_quaternion(Eigen::Quaterniond(v[10], v[11], v[12], v[13]),
                                                      options_.quaternion_tolerance, "optical quaternion"));
      } catch (const ParseError&) {
        throw;
      } catch (const InvalidInput& e) {
        table_->reject(line, e.what());
        continue;
      }
    } else {
      s.optical = Eigen::Quaterniond::Identity();
    }
    s.has_optical_position = std::isfinite(v[14]) && std::isfinite(v[15]) && std::isfinite(v[16]);
    s.optical_position = s.has_optical_position ? Eigen::Vector3d(v[14], v[15], v[16]) : Eigen::Vector3d::Zero();
    s.line = line;
    s.index = index;
    s.time_s = v[0];
    s.gyr = Eigen::Vector3d(v[1], v[2], v[3]);
    s.acc = Eigen::Vector3d(v[4], v[5], v[6]);
    s.mag = Eigen::Vector3d(v[7], v[8], v[9]);
    s.movement = static_cast<int>(v[17]);
    return true;
  }
  return false;
}

std::vector<BroadSample> read_broad(const std::string& path, BroadReader::Options options) {
  auto reader = BroadReader::open(path, options);
  std::vector<BroadSample> out;
  BroadSample s;
  while (reader->next(s)) out.push_back(s);
  return out;
}

void StillSegmentDetector::close_run() {
  if (!in_run_) return;
  in_run_ = false;
  if (run_count_ < 2) return;
  // Duration of count samples at the run's mean sample period.
  const double period = (run_.t_end_s - run_.t_begin_s) / static_cast<double>(run_count_ - 1);
  if (static_cast<double>(run_count_) * period > options_.min_duration_s) segments_.push_back(run_);
}

void StillSegmentDetector::add(std::size_t index, double time_s, const Eigen::Vector3d& gyr) {
  const bool gap = have_last_ && (time_s - last_time_ > options_.max_gap_s || index != last_index_ + 1);
  if (gap) close_run();
  have_last_ = true;
  last_time_ = time_s;
  last_index_ = index;
  if (gyr.norm() < options_.gyro_threshold_rad_s) {
    if (!in_run_) {
      in_run_ = true;
      run_.begin = index;
      run_.t_begin_s = time_s;
      run_count_ = 0;
    }
    ++run_count_;
    run_.end = index + 1;
    run_.t_end_s = time_s;
  } else {
    close_run();
  }
}

std::vector<StillSegment> StillSegmentDetector::finish() {
  close_run();
  return std::move(segments_);
}

std::vector<StillSegment> detect_still_segments(const std::vector<BroadSample>& samples,
                                                StillSegmentOptions options) {
  StillSegmentDetector detector(options);
  for (const auto& s : samples) detector.add(s.index, s.time_s, s.gyr);
  return detector.finish();
}

}  // namespace data
}  // namespace rotkit
