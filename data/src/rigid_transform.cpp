#include "rotkit/data/rigid_transform.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

#include "rotkit/core/error.h"
#include "rotkit/core/projection.h"
#include "rotkit/data/number_table.h"
#include "rotkit/data/rotation_writer.h"

namespace rotkit {
namespace data {

void check_rigid_last_row(const double last_row[4]) {
  // A scaled or projective matrix is not silently taken apart.
  const double eps = 1e-12;
  if (!(std::abs(last_row[0]) <= eps && std::abs(last_row[1]) <= eps && std::abs(last_row[2]) <= eps &&
        std::abs(last_row[3] - 1.0) <= eps)) {
    throw InvalidInput("the last row of a 4x4 transform must be 0 0 0 1, got " + format_number(last_row[0]) + " " +
                       format_number(last_row[1]) + " " + format_number(last_row[2]) + " " +
                       format_number(last_row[3]));
  }
}

Eigen::Matrix4d to_matrix(const RigidTransform& transform) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = transform.rotation;
  m.topRightCorner<3, 1>() = transform.translation;
  return m;
}

void write_rigid_transform(std::ostream& out, const RigidTransform& transform, const std::string& comment) {
  if (!transform.rotation.allFinite() || !transform.translation.allFinite())
    throw InvalidInput("write_rigid_transform: the transform is not finite");
  if (!is_rotation(transform.rotation, kRotationTolerance))
    throw InvalidInput("write_rigid_transform: the rotation block is not a rotation matrix (within kRotationTolerance, as the reader checks)");
  std::string text;
  if (!comment.empty()) {
    std::string line = comment;
    std::replace(line.begin(), line.end(), '\n', ' ');
    std::replace(line.begin(), line.end(), '\r', ' ');
    text += "# " + line + "\n";
  }
  const Eigen::Matrix4d m = to_matrix(transform);
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) text += (c ? " " : "") + format_exact(m(r, c));
    text += "\n";
  }
  out << text;
}

RigidTransform read_rigid_transform(const std::string& path) {
  NumberTableReader::Options read_options;
  read_options.allow_header = false;
  const auto reader = NumberTableReader::open(path, read_options);
  std::vector<double> numbers;
  std::vector<std::size_t> lines;  // the line of each number
  const char* expected = "expected a 4x4 transform (16 numbers, row-major) or a 3x4 [R|t] (12)";
  NumberRow row;
  while (reader->next(row)) {
    for (const double v : row.values) {
      if (numbers.size() == 16) reader->fail(row.line, std::string("more than 16 numbers: ") + expected);
      numbers.push_back(v);
      lines.push_back(row.line);
    }
  }
  if (numbers.size() != 12 && numbers.size() != 16) {
    reader->fail(std::max<std::size_t>(reader->line(), 1), std::to_string(numbers.size()) + " numbers: " + expected);
  }
  Eigen::Matrix<double, 3, 4> top;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) top(r, c) = numbers[static_cast<std::size_t>(4 * r + c)];
  }
  if (numbers.size() == 16) {
    try {
      check_rigid_last_row(&numbers[12]);
    } catch (const InvalidInput& e) {
      reader->fail(lines[12], e.what());
    }
  }
  RigidTransform transform;
  try {
    transform.rotation = checked_rotation(Eigen::Matrix3d(top.leftCols<3>()), kRotationTolerance, "the rotation block");
  } catch (const InvalidInput& e) {
    reader->fail(lines[0], e.what());
  }
  transform.translation = top.col(3);
  return transform;
}

}  // namespace data
}  // namespace rotkit
