// Point clouds for rotation fitting and registration: PCD (PCL), PLY, and
// XYZ / CSV text, the point-cloud formats of formats.h (one definition each:
// data/src/formats/pcd.cpp, ply.cpp, xyz.cpp; the binary decoding is
// data/src/point_cloud_binary.cpp). Readers stream point by point;
// coordinates are taken as given (no frame change).
//
// PCD (PCL 0.5 to 0.7): DATA ascii, binary and binary_compressed (LZF, the
// fields stored one after the other). FIELDS must name x y z; SIZE and TYPE
// (required for binary data) may be F4 F8 I1 I2 I4 I8 U1 U2 U4 U8; COUNT > 1
// fields (and PCL's "_" padding) are passed over, x y z and the normals must
// have COUNT 1. Binary data is little-endian, as PCL writes it. WIDTH x HEIGHT
// must equal POINTS; the data must hold exactly POINTS points (a shorter or
// longer file is an error: the header lies). Points with a NaN coordinate are
// PCL's invalid points (organized clouds): skipped and counted in skipped().
// PLY: format ascii 1.0, binary_little_endian 1.0 or binary_big_endian 1.0;
// every scalar type name (char uchar short ushort int uint float double and
// int8 ... float64); the vertex element with scalar properties x, y, z;
// elements before the vertices (with list properties too) are passed over,
// those after (faces) not read. A vertex with a NaN coordinate is an error.
// XYZ / CSV (.xyz .txt .csv, .pts): at least 3 numbers per row (x y z first),
// commas and/or white space, the same count on every row; '#' lines are
// comments; a first row without any number is a header: when it names x, y,
// z (and nx, ny, nz or normal_x, normal_y, normal_z) those columns are read,
// otherwise it is a title and the first data row sets the count. A first row
// of one whole number is a PTS file's point count (checked at the end).
//
// Normals: PCD normal_x normal_y normal_z, PLY nx ny nz, a text header's
// names. Each is normalized to unit length. When a valid point has a
// non-finite or zero normal (PCL writes NaN normals where a point had too few
// neighbours), read_point_cloud_with_normals drops the normals of the whole
// cloud and says so (PointCloudReadReport::dropped_normals): a registration
// then estimates them, instead of a file with a few such points being
// unreadable.
//
// Errors (ParseError): FILE:LINE for the header and text rows; for binary
// data, FILE:LINE of the DATA / end_header line with "point K, field F" or
// "byte offset B" in the message (K 0-based; B from the first data byte).
// A huge declared count is never allocated from: memory follows the bytes
// actually read (a compressed PCD's declared sizes are checked against the
// header and the bytes present before its buffer is allocated).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <ostream>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "rotkit/core/point_cloud.h"
#include "rotkit/data/formats.h"
#include "rotkit/data/text_source.h"

namespace rotkit {
namespace data {

class NumberTableReader;

/// The point-cloud format called `name` (xyz, pcd, ply: the formats of
/// formats.h with a point-cloud reader); throws InvalidInput naming them.
const FileFormat& parse_point_cloud_format(std::string_view name);
/// From the file name's extension (.pcd, .ply, .xyz .txt .csv; anything else: xyz).
const FileFormat& point_cloud_format_of(const std::string& path);

/// How the points of a file are stored.
enum class PointCloudEncoding {
  ascii,              ///< text rows (every format)
  binary,             ///< little-endian records (PCD "binary", PLY "binary_little_endian")
  binary_big_endian,  ///< PLY "binary_big_endian"
  binary_compressed,  ///< PCD "binary_compressed": LZF over the fields stored one after the other
};
/// "ascii", "binary", "binary_big_endian", "binary_compressed".
const char* to_string(PointCloudEncoding encoding);
/// The encoding called `name` (the names of to_string; "binary_little_endian"
/// too); throws InvalidInput naming them.
PointCloudEncoding parse_point_cloud_encoding(std::string_view name);

/// A binary value type: PCD TYPE/SIZE (I1 U1 I2 U2 I4 U4 I8 U8 F4 F8) and
/// PLY's type names.
enum class PointScalar : std::uint8_t { int8, uint8, int16, uint16, int32, uint32, int64, uint64, float32, float64 };
/// Bytes of one value.
std::size_t scalar_bytes(PointScalar type);

/// One field (PCD) or property (PLY) of a point record, in file order.
struct PointField {
  std::string name;
  PointScalar type = PointScalar::float64;
  std::size_t count = 1;  ///< PCD COUNT (values of this field per point)
  bool list = false;      ///< PLY list property (elements other than the vertices only)
  PointScalar list_count_type = PointScalar::uint8;
};

/// A PLY element before the vertices, passed over (binary: record by record).
struct PointElementSkip {
  std::string name;
  std::size_t rows = 0;
  std::vector<PointField> properties;
};

/// How a cloud's rows are laid out: what its format's header says (the
/// format definitions under data/src/formats/ fill it in).
struct PointCloudLayout {
  std::vector<std::string> fields;   ///< PCD FIELDS / PLY vertex properties, in file order
  std::size_t columns = 0;           ///< text: values per row; 0: the first row's count (at least 3)
  std::size_t ix = 0, iy = 1, iz = 2;  ///< text: the columns of x, y, z
  bool has_normals = false;          ///< the file has normal fields (inx, iny, inz)
  std::size_t inx = 0, iny = 0, inz = 0;  ///< text: their columns
  bool counted = false;              ///< the header declares the number of rows (checked at the end)
  std::size_t declared = 0;          ///< that number (PCD POINTS, PLY vertex count)
  bool exact_count = false;          ///< PCD: nothing may follow the declared points (PLY: faces may)
  std::string declared_by;           ///< who declares the count in messages ("" = "the header declares"; PTS: "line 1 declares")
  std::size_t rows_before = 0;       ///< text PLY: rows of elements before the vertices, passed over
  bool comment_lines = false;        ///< '#' lines are comments (xyz)
  bool header_row = false;           ///< xyz: a first row without numbers names the columns
  bool nan_is_invalid_point = false; ///< NaN coordinates are PCL's invalid points: skipped and counted (pcd)

  // Binary data (encoding != ascii).
  PointCloudEncoding encoding = PointCloudEncoding::ascii;
  std::size_t header_line = 0;            ///< the DATA / end_header line, for binary errors
  std::vector<PointField> record;         ///< the point record's fields, in file order
  std::vector<PointElementSkip> elements_before;  ///< PLY elements before the vertices
  /// Field of the record holding x, y, z, nx, ny, nz (indices into `record`).
  std::size_t fx = 0, fy = 1, fz = 2, fnx = 0, fny = 0, fnz = 0;
};

/// One point and its normal as a reader delivers them.
struct CloudPoint {
  Eigen::Vector3d point;
  /// The file's normal, as stored (not normalized; NaN when the file has none).
  Eigen::Vector3d normal;
};

class PointCloudReader {
 public:
  /// Opens and reads the header. Throws ParseError for a bad header,
  /// InvalidInput for a format without a point-cloud reader.
  static std::unique_ptr<PointCloudReader> open(const std::string& path, const FileFormat& format,
                                                bool lenient = false);
  static std::unique_ptr<PointCloudReader> open(const std::string& path, std::string_view format,
                                                bool lenient = false);
  /// The rows after a header already read into `layout`.
  PointCloudReader(std::unique_ptr<TextLineReader> lines, PointCloudLayout layout, bool lenient);
  ~PointCloudReader();
  /// The next point; false at the end (after checking the declared count).
  bool next(Eigen::Vector3d& point);
  /// The next point with its normal (NaN when has_normals() is false).
  bool next(CloudPoint& point);
  /// Points the header declares (PCD POINTS, PLY vertex count); 0 for xyz.
  std::size_t declared_points() const { return layout_.declared; }
  /// PCD invalid (NaN) points and, when lenient, bad rows.
  std::size_t skipped() const { return skipped_nan_ + bad_.skipped(); }
  /// PCD invalid (NaN) points alone.
  std::size_t invalid_points() const { return skipped_nan_; }
  /// Lenient mode: the first messages of the bad rows skipped.
  const std::vector<std::string>& skipped_messages() const { return bad_.messages(); }
  const std::string& source() const { return lines_->source(); }
  /// Line of the last row read (text) or of the header's end (binary).
  std::size_t line() const;
  /// The FIELDS (PCD) or vertex properties (PLY) in file order.
  const std::vector<std::string>& fields() const { return layout_.fields; }
  /// The file has normals (PCD normal_x..., PLY nx ny nz, a header's names).
  bool has_normals() const { return layout_.has_normals; }
  PointCloudEncoding encoding() const { return layout_.encoding; }
  /// How text rows are read (number_table.h's blocks): parsing threads (0:
  /// automatic, as NumberTableReader::Options::threads) and bytes per block
  /// (0: the default; tests make it small so that block boundaries fall
  /// between and inside every pair of rows). Rows, lines and messages are the
  /// same for every choice. Takes effect only before the first next().
  void set_text_reading(unsigned threads, std::size_t block_bytes) {
    text_threads_ = threads;
    text_block_bytes_ = block_bytes;
  }

  class Binary;  // the binary decoding (point_cloud_binary.cpp)

 private:
  bool next_text(CloudPoint& point);
  std::unique_ptr<TextLineReader> lines_;
  // Text rows: the blocks of number_table.h after the header (created at
  // the first row, when lines_ holds only the header's lines).
  std::unique_ptr<NumberTableReader> table_;
  std::vector<double> values_;
  unsigned text_threads_ = 0;
  std::size_t text_block_bytes_ = 0;
  PointCloudLayout layout_;
  BadRowPolicy bad_;
  std::unique_ptr<Binary> binary_;
  std::size_t rows_ = 0;  // data rows read (valid or not)
  std::size_t skipped_nan_ = 0;
  bool finished_ = false;
};

/// Reads every point as the columns of a 3xN matrix.
Eigen::Matrix3Xd read_point_cloud(const std::string& path, const FileFormat& format);
Eigen::Matrix3Xd read_point_cloud(const std::string& path, std::string_view format);
Eigen::Matrix3Xd read_point_cloud(const std::string& path);  ///< format from the extension

/// What read_point_cloud_with_normals saw besides the points.
struct PointCloudReadReport {
  std::string source;
  PointCloudEncoding encoding = PointCloudEncoding::ascii;
  std::size_t declared_points = 0;  ///< PCD POINTS / PLY vertex count (0: xyz)
  std::size_t invalid_points = 0;   ///< PCD NaN points, skipped
  bool file_has_normals = false;    ///< the file has normal fields
  /// Valid points whose normal was NaN, infinite or zero; when > 0 the cloud
  /// has no normals (all are dropped, see the file comment).
  std::size_t dropped_normals = 0;
  /// "" or one line for a user: why the normals were dropped.
  std::string note;
};

/// Reads the points and, when the file has them, the unit normals.
PointCloud read_point_cloud_with_normals(const std::string& path, const FileFormat& format,
                                         PointCloudReadReport* report = nullptr);
PointCloud read_point_cloud_with_normals(const std::string& path, std::string_view format,
                                         PointCloudReadReport* report = nullptr);
PointCloud read_point_cloud_with_normals(const std::string& path);  ///< format from the extension

/// How write_point_cloud encodes.
struct PointCloudWriteOptions {
  /// ascii (every format), binary (pcd, ply), binary_compressed (pcd),
  /// binary_big_endian (ply); another combination is InvalidInput.
  PointCloudEncoding encoding = PointCloudEncoding::ascii;
  /// float (PCD F4, PLY float; text: the shortest that reads back as that
  /// float) instead of double (F8, double; text: shortest exact).
  bool single_precision = false;
};

/// Writes a cloud (ASCII, each double in the shortest text that reads back
/// exactly, unless `options` say otherwise); with normals when the cloud has them (PCD normal_x normal_y
/// normal_z, PLY nx ny nz, xyz: a header row "x y z nx ny nz"). Throws
/// InvalidInput for a non-finite coordinate or normal, or normals whose
/// count is not the points'.
void write_point_cloud(std::ostream& out, const PointCloud& cloud, const FileFormat& format,
                       const PointCloudWriteOptions& options = {});
void write_point_cloud(std::ostream& out, const Eigen::Matrix3Xd& points, const FileFormat& format,
                       const PointCloudWriteOptions& options = {});
void write_point_cloud(std::ostream& out, const Eigen::Matrix3Xd& points, std::string_view format,
                       const PointCloudWriteOptions& options = {});

/// LZF (liblzf's format, PCD binary_compressed): exposed for tests and the
/// fuzzers. Decompresses `in` into exactly `expected_size` bytes; throws
/// InvalidInput("byte offset B of the compressed data: what") when the
/// stream is malformed (a run or back-reference past either buffer) or
/// gives another size.
std::vector<std::uint8_t> lzf_decompress(const std::uint8_t* in, std::size_t size, std::size_t expected_size);
/// A valid LZF stream of `in` (greedy, 3-byte hash matches).
std::vector<std::uint8_t> lzf_compress(const std::uint8_t* in, std::size_t size);

}  // namespace data
}  // namespace rotkit
