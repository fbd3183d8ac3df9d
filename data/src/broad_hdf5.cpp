// read_broad_hdf5(): BROAD's HDF5 files through the HDF5 C API (libhdf5,
// optional at build time: ROTKIT_DATA_HAVE_HDF5). The layout (checked on the
// dataset's data_hdf5/*.hdf5 files): root attribute sampling_rate (Hz) and
// the datasets imu_gyr, imu_acc, imu_mag, opt_pos (N x 3 double), opt_quat
// (N x 4 double, w x y z) and movement (N, a 1-byte boolean enum).
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "rotkit/core/error.h"
#include "rotkit/core/quaternion.h"
#include "rotkit/data/broad.h"

#ifdef ROTKIT_DATA_HAVE_HDF5
#include <hdf5.h>
#endif

namespace rotkit {
namespace data {

bool is_hdf5_path(const std::string& path) {
  auto ends_with = [&](const char* suffix) {
    const std::string s(suffix);
    if (path.size() < s.size()) return false;
    return std::equal(s.rbegin(), s.rend(), path.rbegin(),
                      [](char a, char b) { return a == static_cast<char>(std::tolower(static_cast<unsigned char>(b))); });
  };
  return ends_with(".hdf5") || ends_with(".h5");
}

#ifndef ROTKIT_DATA_HAVE_HDF5

bool have_hdf5() { return false; }

std::vector<BroadSample> read_broad_hdf5(const std::string& path, BroadReader::Options) {
  throw InvalidInput(path + ": this rotkit was built without HDF5 (install libhdf5-dev and rebuild), "
                     "or convert the file to BROAD's CSV");
}

#else

bool have_hdf5() { return true; }

namespace {

// Closes an HDF5 handle on every path out (hid_t is a plain integer).
class Handle {
 public:
  Handle(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  ~Handle() {
    if (id_ >= 0) close_(id_);
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  hid_t get() const { return id_; }
  bool ok() const { return id_ >= 0; }

 private:
  hid_t id_;
  herr_t (*close_)(hid_t);
};

// The library's own error stack printing is off: rotkit's message says
// what and where instead. Restored when done.
class QuietErrors {
 public:
  QuietErrors() {
    H5Eget_auto2(H5E_DEFAULT, &func_, &data_);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
  ~QuietErrors() { H5Eset_auto2(H5E_DEFAULT, func_, data_); }

 private:
  H5E_auto2_t func_ = nullptr;
  void* data_ = nullptr;
};

struct Table {
  std::vector<double> values;  // row-major, rows x cols
  hsize_t rows = 0;
  bool present = false;
};

// A rows x `cols` double dataset (cols 1: rank 1 or N x 1). Absent and not
// required: present = false.
Table read_doubles(hid_t file, const std::string& path, const char* name, int cols, bool required, hsize_t file_bytes) {
  Table t;
  if (H5Lexists(file, name, H5P_DEFAULT) <= 0) {
    if (required) throw InvalidInput(path + ": dataset " + name + " is missing (a BROAD HDF5 file has it)");
    return t;
  }
  Handle ds(H5Dopen2(file, name, H5P_DEFAULT), H5Dclose);
  if (!ds.ok()) throw InvalidInput(path + ": dataset " + name + " cannot be opened");
  Handle space(H5Dget_space(ds.get()), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(space.get());
  hsize_t dims[2] = {0, 1};
  if (rank < 1 || rank > 2 || H5Sget_simple_extent_dims(space.get(), dims, nullptr) < 0) {
    throw InvalidInput(path + ": dataset " + name + " has rank " + std::to_string(rank) + ", expected 1 or 2");
  }
  if (static_cast<int>(rank == 1 ? 1 : dims[1]) != cols) {
    throw InvalidInput(path + ": dataset " + name + " has " + std::to_string(rank == 1 ? 1 : dims[1]) +
                       " columns, expected " + std::to_string(cols));
  }
  Handle type(H5Dget_type(ds.get()), H5Tclose);
  const H5T_class_t cls = H5Tget_class(type.get());
  if (cls != H5T_FLOAT && cls != H5T_INTEGER && cls != H5T_ENUM) {
    throw InvalidInput(path + ": dataset " + name + " does not hold numbers");
  }
  // Bounded memory: a dataset may be compressed (BROAD's are, about 2:1), so
  // its size is not the file's; more than 100x the file's bytes, or 2^28
  // values (2 GiB), is a header that lies, refused before allocating.
  const hsize_t bytes = dims[0] * static_cast<hsize_t>(cols) * sizeof(double);
  if (dims[0] > (hsize_t(1) << 28) / static_cast<hsize_t>(cols) || bytes > 100 * file_bytes + (hsize_t(1) << 20)) {
    throw InvalidInput(path + ": dataset " + name + " claims " + std::to_string(dims[0]) +
                       " rows, far more than the file can hold");
  }
  t.rows = dims[0];
  t.values.resize(static_cast<std::size_t>(dims[0]) * cols);
  if (cls == H5T_ENUM) {
    // BROAD's movement: a 1-byte boolean enum (FALSE 0, TRUE 1); read as its
    // raw base integers.
    if (H5Tget_size(type.get()) != 1) throw InvalidInput(path + ": dataset " + name + ": an enum of more than 1 byte");
    std::vector<unsigned char> raw(t.values.size());
    if (H5Dread(ds.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, raw.data()) < 0) {
      throw InvalidInput(path + ": dataset " + name + " cannot be read");
    }
    std::copy(raw.begin(), raw.end(), t.values.begin());
  } else if (!t.values.empty() &&
             H5Dread(ds.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, t.values.data()) < 0) {
    throw InvalidInput(path + ": dataset " + name + " cannot be read");
  }
  t.present = true;
  return t;
}

double sampling_rate(hid_t file, const std::string& path) {
  if (H5Aexists(file, "sampling_rate") <= 0) {
    throw InvalidInput(path + ": the root attribute sampling_rate (Hz) is missing: the sample times are unknown");
  }
  Handle attr(H5Aopen(file, "sampling_rate", H5P_DEFAULT), H5Aclose);
  Handle space(H5Aget_space(attr.get()), H5Sclose);
  double rate = 0;
  if (!attr.ok() || H5Sget_simple_extent_npoints(space.get()) != 1 ||
      H5Aread(attr.get(), H5T_NATIVE_DOUBLE, &rate) < 0) {
    throw InvalidInput(path + ": the attribute sampling_rate is not one number");
  }
  if (!(rate > 0) || !std::isfinite(rate)) {
    throw InvalidInput(path + ": sampling_rate " + std::to_string(rate) + " Hz is not a positive number");
  }
  return rate;
}

}  // namespace

std::vector<BroadSample> read_broad_hdf5(const std::string& path, BroadReader::Options options) {
  const QuietErrors quiet;
  if (H5Fis_hdf5(path.c_str()) <= 0) throw InvalidInput(path + ": not an HDF5 file (or it cannot be read)");
  Handle file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!file.ok()) throw InvalidInput(path + ": cannot open as HDF5 (truncated or damaged?)");
  const double rate = sampling_rate(file.get(), path);
  hsize_t file_bytes = 0;
  if (H5Fget_filesize(file.get(), &file_bytes) < 0) throw InvalidInput(path + ": cannot tell the file's size");
  const Table gyr = read_doubles(file.get(), path, "imu_gyr", 3, true, file_bytes);
  const Table acc = read_doubles(file.get(), path, "imu_acc", 3, true, file_bytes);
  const Table mag = read_doubles(file.get(), path, "imu_mag", 3, true, file_bytes);
  const Table quat = read_doubles(file.get(), path, "opt_quat", 4, true, file_bytes);
  const Table pos = read_doubles(file.get(), path, "opt_pos", 3, false, file_bytes);
  const Table movement = read_doubles(file.get(), path, "movement", 1, false, file_bytes);
  const hsize_t n = gyr.rows;
  for (const auto* t : {&acc, &mag, &quat, &pos, &movement}) {
    if (t->present && t->rows != n) {
      throw InvalidInput(path + ": the datasets have different lengths (imu_gyr " + std::to_string(n) + " rows, another " +
                         std::to_string(t->rows) + ")");
    }
  }
  std::vector<BroadSample> out;
  out.reserve(static_cast<std::size_t>(n));
  std::size_t skipped = 0;
  std::string first_problem;
  for (std::size_t i = 0; i < n; ++i) {
    auto bad = [&](const std::string& what) {
      const std::string message = path + ": row " + std::to_string(i) + ": " + what;
      if (!options.lenient) throw InvalidInput(message);
      if (skipped++ == 0) first_problem = message;
    };
    BroadSample s;
    s.line = 0;  // no lines in HDF5: `index` is the row
    s.index = i;
    s.time_s = static_cast<double>(i) / rate;
    s.gyr = Eigen::Vector3d(&gyr.values[3 * i]);
    s.acc = Eigen::Vector3d(&acc.values[3 * i]);
    s.mag = Eigen::Vector3d(&mag.values[3 * i]);
    if (!s.gyr.allFinite() || !s.acc.allFinite() || !s.mag.allFinite()) {
      bad("imu_gyr, imu_acc or imu_mag is not finite; only the optical datasets may be NaN");
      continue;
    }
    const double* q = &quat.values[4 * i];
    const int nan_q = std::isnan(q[0]) + std::isnan(q[1]) + std::isnan(q[2]) + std::isnan(q[3]);
    if (nan_q != 0 && nan_q != 4) {
      bad("opt_quat is partly NaN (all four or none)");
      continue;
    }
    s.has_optical = nan_q == 0;
    if (s.has_optical) {
      try {
        s.optical = canonical(checked_unit_quaternion(Eigen::Quaterniond(q[0], q[1], q[2], q[3]),
                                                      options.quaternion_tolerance, "opt_quat"));
      } catch (const InvalidInput& e) {
        bad(e.what());
        continue;
      }
    }
    if (pos.present) {
      const Eigen::Vector3d p(&pos.values[3 * i]);
      s.has_optical_position = p.allFinite();
      if (s.has_optical_position) s.optical_position = p;
    }
    if (movement.present) {
      const double m = movement.values[i];
      if (m != 0.0 && m != 1.0) {
        bad("movement is " + std::to_string(m) + ", expected 0 (still) or 1 (moving)");
        continue;
      }
      s.movement = static_cast<int>(m);
    }
    out.push_back(s);
  }
  return out;
}

#endif

}  // namespace data
}  // namespace rotkit
