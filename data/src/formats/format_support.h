// What the format definitions under data/src/formats/ share (not installed):
// the row and token reader bases, the line writer base, and the file
// formats' rotation tolerance. The tokenizing and number parsing themselves
// are text_source.h and number_table.h.
#pragma once

#include <cstddef>
#include <memory>
#include <ostream>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "rotkit/core/error.h"
#include "rotkit/data/formats.h"
#include "rotkit/data/number_table.h"
#include "rotkit/data/point_cloud.h"
#include "rotkit/data/rotation_reader.h"
#include "rotkit/data/rotation_writer.h"
#include "rotkit/data/text_source.h"

namespace rotkit {
namespace data {
namespace formats {

// ---- readers ------------------------------------------------------------------

// Formats with a fixed text precision (4 to 9 significant digits in the real
// files: TUM RGB-D has 4 decimals) are accepted up to this distance from a
// unit quaternion / rotation matrix, or the caller's looser tolerance.
constexpr double kFileRotationTolerance = 1e-3;

double file_tolerance(const RotationReaderOptions& o);

// Back to the defaults without rebuilding the 6x6 information on every row
// (a hot path at 10^7 rows).
void reset(RotationSample& s);

// "[truncated last line: ]WHAT_NEEDS [at least ]N numbers, found M"; the
// caller's phrase carries its own verb ("quat needs", "time and quat need").
std::string count_message(const std::string& what_needs, std::size_t need, std::size_t found, bool unterminated,
                          bool at_least);

// Runs `make` (which may throw InvalidInput) and hands its message to
// `reject` (a FILE:LINE error, or a skipped row when lenient). False when
// rejected. Parse errors of the text itself pass through.
template <typename Make, typename Reject>
bool run_checked(Make&& make, Reject&& reject) {
  try {
    make();
    return true;
  } catch (const ParseError&) {
    throw;
  } catch (const InvalidInput& e) {
    reject(e.what());
    return false;
  }
}

// A quaternion (w, x, y, z) as printed in a file: unit to the file's
// precision (file_tolerance), returned canonical; InvalidInput otherwise.
Eigen::Quaterniond file_quaternion(double w, double x, double y, double z, const RotationReaderOptions& o);

// Number-table formats (csv, tum, euroc, kitti): one record per row of numbers.
class TableRotationReader : public RotationReader {
 public:
  TableRotationReader(const std::string& path, const RotationReaderOptions& options);
  const std::string& source() const override { return table_->source(); }
  std::size_t line() const override { return table_->line(); }
  std::size_t skipped_rows() const override { return table_->skipped(); }
  const std::vector<std::string>& skipped_messages() const override { return table_->skipped_messages(); }

 protected:
  template <typename F>
  bool checked(F&& make) {
    return run_checked(make, [&](const char* what) { table_->reject(row_.line, what); });
  }
  // The next row of `need` numbers (`at_least` need: more are ignored); rows
  // of another count are rejected with count_message(what_needs, ...). The
  // sample is reset to its defaults and stamped with the row's line.
  bool next_row(RotationSample& sample, std::size_t need, const std::string& what_needs, bool at_least = false);

  std::unique_ptr<NumberTableReader> table_;
  RotationReaderOptions options_;
  NumberRow row_;
};

// Token formats (colmap, g2o, toro, egs): records of white-space separated
// fields, '#' comment lines. The lines come from number_table.h's blocks
// (read ahead on a second core for large inputs) without the number scan;
// the tokens are views into the current line, no copies.
class TokenRotationReader : public RotationReader {
 public:
  TokenRotationReader(const std::string& path, const RotationReaderOptions& options);
  const std::string& source() const override { return table_->source(); }
  std::size_t line() const override { return table_->line(); }
  std::size_t skipped_rows() const override { return bad_.skipped(); }
  const std::vector<std::string>& skipped_messages() const override { return bad_.messages(); }

 protected:
  // Next line that is neither blank nor a '#' comment, split at white space.
  // Blank means white space only in the one sense of is_ascii_space, the
  // same as the splitter's, so a record always has a first token.
  bool next_record();
  // The next line whatever it holds (COLMAP's POINTS2D line, possibly blank
  // or starting with '#'); false at the end of input. Invalidates tokens_.
  bool next_raw_line(std::string_view* text);
  // Token k, or "" past the end (callers check field_count() first; this
  // keeps a missing field a rejected row, never an out-of-bounds read).
  std::string_view token(std::size_t k) const { return k < tokens_.size() ? tokens_[k] : std::string_view(); }
  // tokens_[first, first + n) as finite numbers; false (row rejected) otherwise.
  bool numbers(std::size_t first, std::size_t n, double* out);
  // A non-negative int64 id; digits beyond int64 are refused (never wrapped).
  bool integer(std::size_t k, long long* out, const char* what);
  // Any int64 (graph vertex ids: arbitrary, negative ones included).
  bool signed_integer(std::size_t k, long long* out, const char* what);
  bool field_count(std::size_t need, const std::string& what, bool at_least = false);
  template <typename F>
  bool checked(F&& make) {
    return run_checked(make, [&](const char* what) { bad_.reject(line(), what); });
  }

  std::unique_ptr<NumberTableReader> table_;
  RotationReaderOptions options_;
  BadRowPolicy bad_;
  // The current record's line (a view into the block, valid until the next
  // read) and its tokens.
  std::string_view text_;
  std::vector<std::string_view> tokens_;
  bool unterminated_ = false;
};

// Pose-graph formats (g2o, toro): which part to deliver, decided by the first
// record in `automatic` mode.
class GraphRotationReader : public TokenRotationReader {
 public:
  GraphRotationReader(const std::string& path, const RotationReaderOptions& options);

 protected:
  // true when a record of this kind is delivered.
  bool wanted(bool is_edge);
  // Edge information given in the file's error convention (translation,
  // rotation) with `rotation_scale` = d(file's rotation error)/d(e): stored
  // in rotkit's convention, and the weight 3 / trace(Sigma_rot).
  bool set_information(RotationSample& s, const double* upper21, double rotation_scale);
  // A planar edge (g2o EDGE_SE2, TORO EDGE2): the 3x3 information of its
  // error (x, y, theta), theta being the angle of a rotation about z, i.e. e_z
  // exactly. It goes on (t_x, t_y, e_z) of the 6x6 information; the axes a
  // planar measurement does not constrain (t_z and the tilts e_x, e_y) get
  // the theta entry on the diagonal, uncoupled. Any positive value there
  // leaves planar solutions unchanged (the tilt residuals of rotations about
  // z are zero); the same value makes the rotation information isotropic
  // for an uncoupled edge, so chordal weights equal theta's own.
  bool set_planar_information(RotationSample& s, const Eigen::Matrix3d& info_xy_theta);
  // A planar pose x y theta: Rz(theta) = (cos(theta/2), 0, 0, sin(theta/2))
  // (unit for any finite theta), the position (x, y, 0).
  RotationSample planar_pose(const double* x_y_theta) const;
  // The record's ids and kind set, then delivered into `out` when wanted.
  bool deliver_vertex(RotationSample& s, long long id, RotationSample& out);
  bool deliver_edge(RotationSample& s, long long from, long long to, RotationSample& out);
  GraphElements want_;
};

// ---- writers ------------------------------------------------------------------

// Every number a writer puts in a file: the readers refuse inf and NaN, so
// a value that is not finite (a translation that overflowed when moved to
// another frame, an information entry doubled past DBL_MAX) is refused
// here rather than written into a file that cannot be read back.
std::string finite_text(double v);

// "g2o, toro, egs or csv": the formats whose writers take edges.
std::string edge_writer_names();

class LineWriter : public RotationWriter {
 public:
  LineWriter(std::ostream& out, const RotationWriterOptions& options) : out_(out), options_(options) {}

 protected:
  double time_of(const RotationSample& s) const;
  Eigen::Vector3d translation_of(const RotationSample& s) const {
    return s.has_translation ? s.translation : Eigen::Vector3d::Zero();
  }
  // Throws InvalidInput for an edge: `format` writes absolute poses only.
  void require_pose(const RotationSample& s, const char* format) const;
  void put(std::string& line, double v, char sep) {
    if (!line.empty()) line += sep;
    line += finite_text(v);
  }
  void emit(std::string& line) {
    line += '\n';
    out_ << line;
    line.clear();
    ++count_;
  }
  std::ostream& out_;
  RotationWriterOptions options_;
  std::string line_;
  bool header_done_ = false;
};

// The edge's information, or weight * identity (rotkit's convention) when it has none.
Eigen::Matrix<double, 6, 6> information_of(const RotationSample& s);
// " I11 I12 ... I66": the 21 upper-triangle entries, row-major, with the
// rotation rows and columns scaled by `rotation_scale`.
void put_upper_triangle(std::string& line, const Eigen::Matrix<double, 6, 6>& info, double rotation_scale);

// A reader / writer factory of the registry for reader or writer class T.
template <class T>
std::unique_ptr<RotationReader> open_reader(const std::string& path, const RotationReaderOptions& options) {
  return std::make_unique<T>(path, options);
}
template <class T>
std::unique_ptr<RotationWriter> make_writer(std::ostream& out, const RotationWriterOptions& options) {
  return std::make_unique<T>(out, options);
}

// ---- point clouds -------------------------------------------------------------

// Values per point row: far more than any real cloud (PCL's largest
// descriptors, FPFH 33 / SHOT 352 values, fit easily), small enough that the
// column sums cannot overflow and a hostile COUNT is refused, not allocated.
constexpr long long kMaxValuesPerRow = 1 << 20;

// The position of `name` in `fields`, or -1.
int index_of(const std::vector<std::string>& fields, const std::string& name);

// " x y z\n" rows of `points`, shortest exact numbers (format_exact).
void write_point_rows(std::ostream& out, const Eigen::Matrix3Xd& points);

// ---- the registry's entries (one definition file each) ------------------------

FileFormat csv_format();
FileFormat tum_format();
FileFormat euroc_format();
FileFormat kitti_format();
FileFormat colmap_format();
FileFormat g2o_format();
FileFormat toro_format();
FileFormat egs_format();
FileFormat broad_format();
FileFormat xyz_format();
FileFormat pcd_format();
FileFormat ply_format();

}  // namespace formats
}  // namespace data
}  // namespace rotkit
