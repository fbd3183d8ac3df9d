// Streaming readers (and writers, rotation_writer.h) of rotations from the
// file formats users have. Every subcommand that reads rotations goes through
// open_rotation_reader(), so that `--format` works the same everywhere.
//
// The rotation delivered is always a canonical unit quaternion in rotkit's
// convention (active, p_world = R p_body; docs/conventions.md), whatever the
// file's own order and frame direction. The formats are the entries of the
// registry (formats.h, file_formats()), each with its summary of the record
// and its frames (data/README.md has them as a table; one definition file
// each under data/src/formats/). Two convert frames on reading: colmap's
// (Q, T) map world -> camera, so its rotation is conj(Q) and its translation
// the camera centre -R^T T; broad rows without optical data (NaN, marker
// not visible) are skipped and counted in skipped_rows().
//
// Quaternions and matrices of the file formats (all but csv) are accepted up
// to max(values.tolerance, 1e-3) from unit norm / orthonormality and then
// normalized or projected: the real files have 4 to 9 significant digits
// (TUM RGB-D ground truth has 4 decimals); anything farther is an error.
//
// Graph formats (traits.relative_rotations: g2o, toro, egs) hold vertices
// (absolute orientations) and edges (relative rotations with an information
// matrix). Which of the two a
// reader delivers is RotationReaderOptions::graph; the default `automatic`
// takes vertices when the first record of the file is a vertex and edges
// otherwise (egs has edges only). Edge samples carry from_id/to_id, the
// information matrix in rotkit's tangent convention (see RotationSample) and
// weight = 3 / trace(Sigma_rot), the inverse mean per-axis variance (rad^-2)
// of the edge rotation; egs edges have none and weigh 1.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "rotkit/core/representation.h"
#include "rotkit/data/formats.h"

namespace rotkit {
namespace data {

/// One rotation read from a file, with where it came from and what else the
/// format gives (time, position, ids, information). Fields a format does not
/// have keep their defaults (NaN time, has_translation false, ids -1).
struct RotationSample {
  std::size_t line = 0;  ///< 1-based line in the source
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
  double weight = 1.0;
  double time = std::numeric_limits<double>::quiet_NaN();  ///< seconds; NaN where the format has none
  /// EuRoC's exact integer nanoseconds (a double of ~1.4e18 ns loses digits);
  /// kNoTimeNs elsewhere. Writers of EuRoC prefer it over `time`.
  std::int64_t time_ns = kNoTimeNs;
  static constexpr std::int64_t kNoTimeNs = std::numeric_limits<std::int64_t>::min();

  /// Poses: the position of the body in the world, p_world = R p_body + t.
  /// COLMAP: the camera centre. Edges: t_ij of T_ij = T_i^-1 T_j.
  bool has_translation = false;
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  /// Vertex / image id (COLMAP IMAGE_ID, g2o vertex id); for edges the two ends.
  /// -1 means none unless the flags below say otherwise: graph ids are
  /// arbitrary int64 (negative ones included), so the graph readers set
  /// `edge` / `has_id` and samples built by hand with ids >= 0 need not.
  long long id = -1;
  long long from_id = -1;
  long long to_id = -1;
  bool edge = false;    ///< an edge from_id -> to_id whatever the ids' signs
  bool has_id = false;  ///< `id` is a vertex id even when negative
  bool is_edge() const { return edge || to_id >= 0; }
  bool has_vertex_id() const { return has_id || id >= 0; }
  /// COLMAP: CAMERA_ID and NAME.
  long long camera_id = -1;
  std::string name;

  /// Edges: 6x6 information of the error (translation, rotation), the
  /// rotation part in the right tangent space of R_ij in radians
  /// (R_ij_measured = R_ij exp(e), e ~ N(0, Sigma), information = Sigma^-1).
  /// g2o stores it for the error (t, q.vec) with q.vec ~ e/2, so its rotation
  /// rows and columns are halved on reading (doubled on writing); TORO's
  /// roll-pitch-yaw error equals e to first order and is taken as is.
  bool has_information = false;
  Eigen::Matrix<double, 6, 6> information = Eigen::Matrix<double, 6, 6>::Identity();
};

/// Which part of a pose graph a graph format's reader delivers. `both`:
/// vertices and edges in file order (read_pose_graph's one pass, so that
/// standard input and .gz files work; is_edge() tells them apart).
enum class GraphElements { automatic, vertices, edges, both };
/// "auto", "vertices" or "edges" (`both` is the library's, not a command-line
/// choice); throws InvalidInput otherwise.
GraphElements parse_graph_elements(std::string_view name);

struct RotationReaderOptions {
  /// csv: the representation of each row (default: a quaternion).
  Representation representation;
  /// Quaternion order, angle unit and unit-norm tolerance for csv rows; the
  /// tolerance applies to every format's quaternions and matrices.
  RepresentationOptions values;
  /// csv: one more column after the rotation is its weight (finite, >= 0).
  bool weights = false;
  /// csv: one column before the rotation is its time (finite).
  bool times = false;
  /// Graph formats (g2o, toro, egs): vertices or edges (see above).
  GraphElements graph = GraphElements::automatic;
  /// Skip and count bad rows (skipped_rows(), skipped_messages()) instead of
  /// stopping at the first with FILE:LINE: what.
  bool lenient = false;
  /// A side file of times, one number per record in file order (KITTI's
  /// times.txt; any format): the n-th time replaces the n-th delivered
  /// sample's `time` (also a time the file itself carries: COLMAP names).
  /// "" for none. Comment lines ('#') and a header line are allowed; a
  /// second column is an error. Fewer or more times than records: a
  /// ParseError naming the times file and its line (or the records' file
  /// and line when the times run out). Skipped rows (lenient, BROAD's
  /// missing optical data) are not delivered and take no time: the times
  /// file must list the delivered records only.
  std::string times_path;
  /// Text formats (csv, tum, euroc, kitti; the token formats colmap, g2o,
  /// toro, egs find their lines the same way): threads reading ahead
  /// (NumberTableReader::Options::threads: 0 = automatic, 1 = the caller's
  /// only). The samples are the same for every value.
  unsigned parse_threads = 0;
  /// Bytes per block of the text readers (0: the default). Tests make it
  /// small so that block boundaries fall inside and between every pair of
  /// lines; the samples and messages are the same for every value.
  std::size_t parse_block_bytes = 0;
};

class RotationReader {
 public:
  virtual ~RotationReader() = default;
  /// Next rotation; false at the end. Throws ParseError("FILE:LINE: what").
  virtual bool next(RotationSample& sample) = 0;
  virtual const std::string& source() const = 0;
  /// Line of the last line read (for "no data" errors at the end).
  virtual std::size_t line() const = 0;
  /// Rows skipped: bad rows in lenient mode, and rows a format marks as
  /// having no rotation (BROAD's NaN optical samples). skipped_messages()
  /// has the first few, FILE:LINE: why. (Records of the graph part not asked
  /// for, and g2o FIX lines, are validated and passed over, not counted.)
  virtual std::size_t skipped_rows() const { return 0; }
  virtual const std::vector<std::string>& skipped_messages() const {
    static const std::vector<std::string> none;
    return none;
  }
};

/// Opens `path` ("-" for standard input, "*.gz" decompressed) in the given
/// format (an entry of file_formats(), or its name). Throws InvalidInput when
/// it cannot be opened, the format has no rotation reader, or the options do
/// not fit the format (e.g. vertices of an egs file).
std::unique_ptr<RotationReader> open_rotation_reader(const std::string& path, const FileFormat& format,
                                                     const RotationReaderOptions& options);
std::unique_ptr<RotationReader> open_rotation_reader(const std::string& path, std::string_view format,
                                                     const RotationReaderOptions& options);

/// Reads every sample (convenience for small files and tests).
std::vector<RotationSample> read_rotations(const std::string& path, const FileFormat& format,
                                           const RotationReaderOptions& options = {});
std::vector<RotationSample> read_rotations(const std::string& path, std::string_view format,
                                           const RotationReaderOptions& options = {});

}  // namespace data
}  // namespace rotkit
