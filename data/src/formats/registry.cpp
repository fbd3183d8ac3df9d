// The format registry (formats.h): the one list of rotkit::data's formats.
// Each entry comes from its definition file in this folder.
#include <string>

#include "format_support.h"
#include "rotkit/core/registry.h"

namespace rotkit {
namespace data {

const std::vector<FileFormat>& file_formats() {
  // The order of help texts and of data/README.md's table.
  static const std::vector<FileFormat> table = {
      formats::csv_format(),   formats::tum_format(), formats::euroc_format(), formats::kitti_format(),
      formats::colmap_format(), formats::g2o_format(), formats::toro_format(),  formats::egs_format(),
      formats::broad_format(), formats::xyz_format(), formats::pcd_format(),   formats::ply_format(),
  };
  return table;
}

const char* to_string(RotationLayout layout) {
  switch (layout) {
    case RotationLayout::none: return "none";
    case RotationLayout::chosen_by_caller: return "chosen by the caller";
    case RotationLayout::quaternion_wxyz: return "quaternion wxyz";
    case RotationLayout::quaternion_xyzw: return "quaternion xyzw";
    case RotationLayout::matrix_row_major: return "3x3 matrix row-major";
    case RotationLayout::roll_pitch_yaw: return "roll pitch yaw";
  }
  return "?";
}

bool operator==(const FileFormat& a, const FileFormat& b) { return std::string_view(a.name) == b.name; }
bool operator!=(const FileFormat& a, const FileFormat& b) { return !(a == b); }

bool serves(const FileFormat& format, FormatUse use) {
  switch (use) {
    case FormatUse::any: return true;
    case FormatUse::read_rotations: return format.rotation_reader != nullptr;
    case FormatUse::write_rotations: return format.rotation_writer != nullptr;
    case FormatUse::read_point_clouds: return format.point_cloud_reader != nullptr;
    case FormatUse::write_point_clouds: return format.point_cloud_writer != nullptr;
  }
  return false;
}

std::vector<FileFormat> file_formats(FormatUse use) {
  std::vector<FileFormat> out;
  for (const FileFormat& f : file_formats()) {
    if (serves(f, use)) out.push_back(f);
  }
  return out;
}

namespace {
const char* missing(FormatUse use) {
  switch (use) {
    case FormatUse::read_rotations: return "has no rotation reader";
    case FormatUse::write_rotations: return "has no rotation writer";
    case FormatUse::read_point_clouds: return "has no point-cloud reader";
    case FormatUse::write_point_clouds: return "has no point-cloud writer";
    case FormatUse::any: break;
  }
  return "cannot be used so";
}
}  // namespace

const FileFormat& file_format(std::string_view name, FormatUse use) {
  const FileFormat* format = find_in_registry(file_formats(), name);
  if (format != nullptr && serves(*format, use)) return *format;
  const std::vector<FileFormat> usable = file_formats(use);
  if (format != nullptr) {
    throw InvalidInput("format " + quote_for_message(name) + " " + missing(use) + " (expected " +
                       registry_names(usable) + ")");
  }
  lookup_in_registry(usable, name, "format");  // throws, naming every usable format
  throw InvalidInput("unknown format");        // not reached
}

std::string file_format_names(FormatUse use, const char* separator) {
  return registry_names(file_formats(use), separator);
}

std::string file_format_list(FormatUse use, bool (*has)(const FormatTraits&), const char* last_separator) {
  std::vector<const char*> names;
  for (const FileFormat& f : file_formats()) {
    if (serves(f, use) && has(f.traits)) names.push_back(f.name);
  }
  std::string out;
  for (std::size_t k = 0; k < names.size(); ++k) {
    if (k > 0) out += k + 1 == names.size() ? last_separator : ", ";
    out += names[k];
  }
  return out;
}

const FileFormat* file_format_of_path(const std::string& path, FormatUse use) {
  std::string p = path;
  if (p.size() > 3 && p.compare(p.size() - 3, 3, ".gz") == 0) p.resize(p.size() - 3);
  for (const FileFormat& f : file_formats()) {
    if (!serves(f, use)) continue;
    const std::vector<std::string> endings = split_whitespace(f.extensions);
    for (const std::string& e : endings) {
      if (p.size() >= e.size() && p.compare(p.size() - e.size(), e.size(), e) == 0) return &f;
    }
  }
  return nullptr;
}

}  // namespace data
}  // namespace rotkit
