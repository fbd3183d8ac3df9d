// The file formats of rotkit::data in one table: every format's name,
// usual file name endings, one-line summary, what its records hold, and the
// factories of its reader and writer. The command line's --format and
// --to-format (parsing and help), the Python bindings, the tests (round
// trips, the malformed corpus, the README's table) and the fuzz harnesses
// iterate over this table instead of keeping lists of their own.
//
// Adding a format: one definition file under data/src/formats/ (the reader,
// the writer, the FileFormat entry), one line in data/src/formats/registry.cpp
// (the table's order is the order of help texts and of data/README.md's
// table), the file in data/CMakeLists.txt, and its tests (a malformed file in
// tests/data/malformed/, its README row).
//
// Rotations delivered by every reader are canonical unit quaternions in
// rotkit's convention (active, p_world = R p_body; docs/conventions.md);
// rotation_reader.h says, format by format, what the file's own frames are.
#pragma once

#include <memory>
#include <ostream>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

namespace rotkit {
struct PointCloud;
namespace data {

class RotationReader;
struct RotationReaderOptions;
class RotationWriter;
struct RotationWriterOptions;
class PointCloudReader;
struct PointCloudWriteOptions;

/// How a record stores its rotation, when the format fixes it.
enum class RotationLayout {
  none,              ///< no rotation (point clouds)
  chosen_by_caller,  ///< csv: any representation and quaternion order (RotationReaderOptions)
  quaternion_wxyz,   ///< euroc, colmap, broad
  quaternion_xyzw,   ///< tum, g2o
  matrix_row_major,  ///< kitti (3x4 [R|t]), egs (R_ij)
  roll_pitch_yaw,    ///< toro: R = Rz(yaw) Ry(pitch) Rx(roll)
};

/// "none", "chosen by the caller", "quaternion wxyz", "quaternion xyzw",
/// "3x3 matrix row-major", "roll pitch yaw".
const char* to_string(RotationLayout layout);

/// What a format's records hold. A format may hold several (g2o: absolute
/// orientations with positions, and relative rotations with information).
struct FormatTraits {
  bool orientations = false;        ///< absolute rotations (csv rows, poses, graph vertices)
  bool positions = false;           ///< a translation with each rotation (poses, vertices; edges: t_ij)
  bool times = false;               ///< every record has a time, in a column the format fixes
  bool relative_rotations = false;  ///< edges i -> j of a pose graph (RotationReaderOptions::graph applies)
  bool information = false;         ///< edges carry a 6x6 information matrix
  bool ids = false;                 ///< record ids are written and read back (vertex / image ids)
  bool point_clouds = false;        ///< x y z points
  bool imu = false;                 ///< gyroscope and accelerometer readings (a sensor recording)
  /// The caller chooses the representation, the quaternion order and the
  /// optional time and weight columns (csv); every other format fixes its
  /// own layout (`rotation`).
  bool caller_columns = false;
  RotationLayout rotation = RotationLayout::none;
};

using RotationReaderFactory = std::unique_ptr<RotationReader> (*)(const std::string& path,
                                                                  const RotationReaderOptions& options);
using RotationWriterFactory = std::unique_ptr<RotationWriter> (*)(std::ostream& out,
                                                                  const RotationWriterOptions& options);
using PointCloudReaderFactory = std::unique_ptr<PointCloudReader> (*)(const std::string& path, bool lenient);
/// Writes the points (and normals, when the cloud has them) in the encoding
/// the options name (point_cloud.h); refuses an encoding the format lacks.
using PointCloudWriterFunction = void (*)(std::ostream& out, const PointCloud& cloud,
                                          const PointCloudWriteOptions& options);

/// One entry of the format registry. A null factory: the format is not read
/// (or not written) as that kind of data.
struct FileFormat {
  const char* name = "";        ///< the --format name and registry key
  const char* extensions = "";  ///< usual file name endings, space separated (".pcd"); "" when they vary
  const char* summary = "";     ///< one line: the record, its frames
  FormatTraits traits;
  RotationReaderFactory rotation_reader = nullptr;
  RotationWriterFactory rotation_writer = nullptr;
  PointCloudReaderFactory point_cloud_reader = nullptr;
  PointCloudWriterFunction point_cloud_writer = nullptr;
};

/// Formats are the same when their names are (names are unique in the table).
bool operator==(const FileFormat& a, const FileFormat& b);
bool operator!=(const FileFormat& a, const FileFormat& b);

/// What a format is asked for; selects a part of the table.
enum class FormatUse { any, read_rotations, write_rotations, read_point_clouds, write_point_clouds };

/// True when `format` has the factory `use` needs (any: always).
bool serves(const FileFormat& format, FormatUse use);

/// The registry: every format, in the order of help texts.
const std::vector<FileFormat>& file_formats();
/// The formats that serve `use`, in the registry's order (a copy: keep
/// pointers and references into file_formats() only).
std::vector<FileFormat> file_formats(FormatUse use);

/// The format called `name` that serves `use`. Throws InvalidInput
/// "unknown format 'NAME' (expected a, b, c)" naming every format that
/// serves `use`, or "format 'NAME' has no rotation writer (expected ...)"
/// when the format exists but cannot be used so.
const FileFormat& file_format(std::string_view name, FormatUse use = FormatUse::any);

/// "a|b|c": the names of the formats that serve `use`, for help texts.
std::string file_format_names(FormatUse use = FormatUse::any, const char* separator = "|");

/// "a, b and c" (`last_separator` before the last name): the formats that
/// serve `use` and whose traits satisfy `has`, in the registry's order; for
/// help texts and error messages.
std::string file_format_list(FormatUse use, bool (*has)(const FormatTraits&), const char* last_separator = " and ");

/// The format serving `use` whose extensions end `path` (a trailing ".gz"
/// ignored); nullptr when none does.
const FileFormat* file_format_of_path(const std::string& path, FormatUse use);

}  // namespace data
}  // namespace rotkit
