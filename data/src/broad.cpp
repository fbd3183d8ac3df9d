#include "rotkit/data/broad.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <utility>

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

int ImuColumns::width() const {
  int w = std::max(t, movement);
  for (int k = 0; k < 3; ++k) w = std::max({w, gyr[k], acc[k], mag[k], pos[k]});
  for (int k = 0; k < 4; ++k) w = std::max(w, q[k]);
  return w + 1;
}

ImuColumns parse_imu_columns(const std::string& spec, const std::vector<std::string>& header) {
  ImuColumns c;
  // field name -> slot; BROAD's names beside the short ones.
  const std::vector<std::pair<std::vector<const char*>, int*>> fields = {
      {{"t", "t_s"}, &c.t},
      {{"gyr_x"}, &c.gyr[0]}, {{"gyr_y"}, &c.gyr[1]}, {{"gyr_z"}, &c.gyr[2]},
      {{"acc_x"}, &c.acc[0]}, {{"acc_y"}, &c.acc[1]}, {{"acc_z"}, &c.acc[2]},
      {{"mag_x"}, &c.mag[0]}, {{"mag_y"}, &c.mag[1]}, {{"mag_z"}, &c.mag[2]},
      {{"qw", "opt_qw"}, &c.q[0]}, {{"qx", "opt_qx"}, &c.q[1]}, {{"qy", "opt_qy"}, &c.q[2]}, {{"qz", "opt_qz"}, &c.q[3]},
      {{"px", "opt_px"}, &c.pos[0]}, {{"py", "opt_py"}, &c.pos[1]}, {{"pz", "opt_pz"}, &c.pos[2]},
      {{"movement"}, &c.movement},
  };
  std::map<int, std::string> used;  // column -> field
  std::size_t start = 0;
  if (spec.empty()) throw InvalidInput("column mapping: empty (expected t=COL,gyr_x=COL,...)");
  while (start <= spec.size()) {
    const std::size_t comma = std::min(spec.find(',', start), spec.size());
    const std::string item = spec.substr(start, comma - start);
    start = comma + 1;
    const std::size_t eq = item.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == item.size()) {
      throw InvalidInput("column mapping: " + quote_for_message(item) + " is not FIELD=COLUMN");
    }
    const std::string key = item.substr(0, eq), value = item.substr(eq + 1);
    int* slot = nullptr;
    std::string field;
    for (const auto& f : fields) {
      for (const char* name : f.first) {
        if (key == name) slot = f.second, field = f.first.front();
      }
    }
    if (slot == nullptr) {
      throw InvalidInput("column mapping: unknown field " + quote_for_message(key) +
                         " (expected t, gyr_x, gyr_y, gyr_z, acc_x.., mag_x.., qw, qx, qy, qz, px, py, pz, movement)");
    }
    if (*slot >= 0) throw InvalidInput("column mapping: field " + field + " is given twice");
    int column = -1;
    if (value.find_first_not_of("0123456789") == std::string::npos && value.size() <= 6) {
      column = std::stoi(value);
    } else {
      const auto it = std::find(header.begin(), header.end(), value);
      if (it == header.end()) {
        throw InvalidInput("column mapping: " + field + "=" + quote_for_message(value) +
                           (header.empty() ? ": the file has no header line, give a 0-based column index"
                                           : ": no column of that name in the header"));
      }
      column = static_cast<int>(it - header.begin());
    }
    if (used.count(column)) {
      throw InvalidInput("column mapping: fields " + used[column] + " and " + field + " both name column " +
                         std::to_string(column));
    }
    used[column] = field;
    *slot = column;
  }
  auto group = [](const int* cols, int n, const char* name, bool required) {
    int given = 0;
    for (int k = 0; k < n; ++k) given += cols[k] >= 0 ? 1 : 0;
    if (given == 0 && required) throw InvalidInput(std::string("column mapping: needs ") + name);
    if (given != 0 && given != n) throw InvalidInput(std::string("column mapping: ") + name + " needs all its columns");
  };
  if (c.t < 0) throw InvalidInput("column mapping: needs t (the time column)");
  group(c.gyr, 3, "gyr_x, gyr_y, gyr_z", true);
  group(c.acc, 3, "acc_x, acc_y, acc_z", false);
  group(c.mag, 3, "mag_x, mag_y, mag_z", false);
  group(c.q, 4, "qw, qx, qy, qz", false);
  group(c.pos, 3, "px, py, pz", false);
  return c;
}

BroadReader::BroadReader(std::unique_ptr<NumberTableReader> table, Options options)
    : table_(std::move(table)), options_(options) {}

std::unique_ptr<BroadReader> BroadReader::open(const std::string& path, Options options) {
  NumberTableReader::Options table_options;
  table_options.allow_header = true;
  table_options.allow_non_finite = true;  // NaN marks missing optical data; checked per column below
  table_options.lenient = options.lenient;
  if (!(options.time_scale > 0) || !std::isfinite(options.time_scale)) {
    throw InvalidInput("BROAD reader: the time scale must be finite and > 0");
  }
  std::unique_ptr<BroadReader> reader(new BroadReader(NumberTableReader::open(path, table_options), options));
  reader->mapped_ = !options.columns.empty();
  return reader;
}

bool BroadReader::next_mapped(BroadSample& s) {
  while (table_->next(row_)) {
    const std::size_t line = row_.line;
    const std::size_t index = index_++;
    if (!header_checked_) {
      header_checked_ = true;
      try {
        columns_ = parse_imu_columns(options_.columns, table_->header());
      } catch (const InvalidInput& e) {
        table_->fail(table_->header_line() ? table_->header_line() : line, e.what());
      }
    }
    const auto& v = row_.values;
    const int width = columns_.width();
    if (static_cast<int>(v.size()) < width) {
      table_->reject(line, (row_.unterminated ? "truncated last line: " : "") + std::string("the column mapping needs ") +
                               std::to_string(width) + " columns, found " + std::to_string(v.size()));
      continue;
    }
    auto finite = [&](int col, const char* what) {
      if (std::isfinite(v[col])) return true;
      table_->reject(line, "column " + std::to_string(col) + " (" + what + ") is not finite");
      return false;
    };
    if (!finite(columns_.t, "t") || !finite(columns_.gyr[0], "gyr_x") || !finite(columns_.gyr[1], "gyr_y") ||
        !finite(columns_.gyr[2], "gyr_z")) {
      continue;
    }
    // An optional 3-vector group: all finite, or (NaN somewhere) missing.
    auto vec3 = [&](const int* cols, Eigen::Vector3d* out) {
      if (cols[0] < 0) return false;
      const Eigen::Vector3d x(v[cols[0]], v[cols[1]], v[cols[2]]);
      if (!x.allFinite()) return false;
      *out = x;
      return true;
    };
    s = BroadSample();
    s.line = line;
    s.index = index;
    s.time_s = v[columns_.t] * options_.time_scale;
    s.gyr = Eigen::Vector3d(v[columns_.gyr[0]], v[columns_.gyr[1]], v[columns_.gyr[2]]);
    s.has_acc = vec3(columns_.acc, &s.acc);
    s.has_mag = vec3(columns_.mag, &s.mag);
    s.has_optical_position = vec3(columns_.pos, &s.optical_position);
    if (columns_.movement >= 0) {
      const double m = v[columns_.movement];
      if (m != 0.0 && m != 1.0) {
        table_->reject(line, "column " + std::to_string(columns_.movement) + " (movement) is " +
                                 quote_for_message(table_->field_text(columns_.movement)) +
                                 ", expected 0 (still) or 1 (moving)");
        continue;
      }
      s.movement = static_cast<int>(m);
    }
    if (columns_.q[0] >= 0) {
      int nan_q = 0;
      for (int k = 0; k < 4; ++k) nan_q += std::isnan(v[columns_.q[k]]) ? 1 : 0;
      if (nan_q != 0 && nan_q != 4) {
        table_->reject(line, "the quaternion is partly NaN (all four or none)");
        continue;
      }
      s.has_optical = nan_q == 0;
      if (s.has_optical) {
        try {
          s.optical = canonical(checked_unit_quaternion(
              Eigen::Quaterniond(v[columns_.q[0]], v[columns_.q[1]], v[columns_.q[2]], v[columns_.q[3]]),
              options_.quaternion_tolerance, "quaternion"));
        } catch (const ParseError&) {
          throw;
        } catch (const InvalidInput& e) {
          table_->reject(line, e.what());
          continue;
        }
      }
    }
    return true;
  }
  return false;
}

bool BroadReader::next(BroadSample& s) {
  if (mapped_) return next_mapped(s);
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
    s.time_s = v[0] * options_.time_scale;
    s.gyr = Eigen::Vector3d(v[1], v[2], v[3]);
    s.acc = Eigen::Vector3d(v[4], v[5], v[6]);
    s.mag = Eigen::Vector3d(v[7], v[8], v[9]);
    s.movement = static_cast<int>(v[17]);
    s.has_acc = s.has_mag = true;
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
