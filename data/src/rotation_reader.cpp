// open_rotation_reader(): the options checked against the format's traits,
// then the format's own reader (data/src/formats/, through the registry).
#include "rotkit/data/rotation_reader.h"

#include "rotkit/core/error.h"

namespace rotkit {
namespace data {

GraphElements parse_graph_elements(std::string_view name) {
  if (name == "auto") return GraphElements::automatic;
  if (name == "vertices") return GraphElements::vertices;
  if (name == "edges") return GraphElements::edges;
  throw InvalidInput("unknown graph part " + quote_for_message(name) + " (expected auto, vertices or edges)");
}

std::unique_ptr<RotationReader> open_rotation_reader(const std::string& path, const FileFormat& format,
                                                     const RotationReaderOptions& options) {
  if (format.rotation_reader == nullptr) {
    return open_rotation_reader(path, std::string_view(format.name), options);  // throws: names the readers
  }
  const FormatTraits& traits = format.traits;
  if (!traits.relative_rotations && options.graph != GraphElements::automatic) {
    throw InvalidInput("the graph part (vertices or edges) applies to " +
                       file_format_list(FormatUse::read_rotations, [](const FormatTraits& t) { return t.relative_rotations; }) + ", not " +
                       format.name);
  }
  if (!traits.caller_columns && (options.weights || options.times)) {
    throw InvalidInput("weight and time columns are options of the " +
                       file_format_list(FormatUse::read_rotations, [](const FormatTraits& t) { return t.caller_columns; }) + " format; " +
                       format.name + " has its own columns");
  }
  if (!traits.orientations && options.graph == GraphElements::vertices) {
    throw InvalidInput(path + ": " + format.name +
                       " files hold relative rotations (edges) only, no vertex orientations");
  }
  return format.rotation_reader(path, options);
}

std::unique_ptr<RotationReader> open_rotation_reader(const std::string& path, std::string_view format,
                                                     const RotationReaderOptions& options) {
  return open_rotation_reader(path, file_format(format, FormatUse::read_rotations), options);
}

std::vector<RotationSample> read_rotations(const std::string& path, const FileFormat& format,
                                           const RotationReaderOptions& options) {
  auto reader = open_rotation_reader(path, format, options);
  std::vector<RotationSample> out;
  RotationSample s;
  while (reader->next(s)) out.push_back(s);
  return out;
}

std::vector<RotationSample> read_rotations(const std::string& path, std::string_view format,
                                           const RotationReaderOptions& options) {
  return read_rotations(path, file_format(format, FormatUse::read_rotations), options);
}

}  // namespace data
}  // namespace rotkit
