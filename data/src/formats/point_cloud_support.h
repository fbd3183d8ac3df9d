// What the point-cloud format definitions (pcd.cpp, ply.cpp, xyz.cpp) share
// beyond format_support.h: value types, the binary value encoding, and the
// checks and text rows of the writers (point_cloud_binary.cpp).
#pragma once

#include <cstdint>
#include <ostream>
#include <string>

#include "format_support.h"
#include "rotkit/core/point_cloud.h"
#include "rotkit/data/point_cloud.h"

namespace rotkit {
namespace data {
namespace formats {

/// The value at `p` as a double (integers exactly up to 2^53).
double decode_scalar(const std::uint8_t* p, PointScalar type, bool big_endian);
/// Appends `v` as `type` (the writers use float32 / float64 only).
void encode_scalar(std::string& out, double v, PointScalar type, bool big_endian);

/// Throws InvalidInput unless every coordinate (and normal) is finite and the
/// normals, when given, are one per point; `format` names the writer.
void check_writable(const PointCloud& cloud, const char* format);
/// Throws InvalidInput naming `format` and the encodings it writes when
/// `encoding` is not one of them.
void refuse_encoding(const char* format, PointCloudEncoding encoding, const char* writes);

/// Text rows "x y z[ nx ny nz]\n", 17 significant digits (9 when single).
void write_text_rows(std::ostream& out, const PointCloud& cloud, bool single_precision);

/// Case-insensitive position of `name` in `fields`, or -1.
int index_of_name(const std::vector<std::string>& fields, const char* name);

}  // namespace formats
}  // namespace data
}  // namespace rotkit
