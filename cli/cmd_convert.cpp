// rotkit convert: one rotation per input record, from one representation or
// file format to another.
#include <iostream>
#include <string>
#include <vector>

#include "cli_common.h"
#include "commands.h"
#include "rotkit/core/error.h"
#include "rotkit/core/representation.h"
#include "rotkit/data/rotation_reader.h"
#include "rotkit/data/rotation_writer.h"

namespace rotkit {
namespace cli {

namespace {
const std::vector<OptionSpec> kOptions = {
    {"--from", "REP", "csv input representation: quat, matrix, rotvec, axis-angle, mrp, euler:SEQ", ""},
    {"--to", "REP", "csv output representation (same names)", ""},
    {"--format", "FMT", "input format: csv|tum|euroc|kitti|colmap|g2o|toro|egs|broad", "csv"},
    {"--to-format", "FMT", "output format: csv|tum|euroc|kitti|colmap|g2o|toro|egs", "csv"},
    {"--graph", "PART", "g2o, toro, egs input: auto, vertices or edges", "auto"},
    {"--times", "", "csv: a time column before the rotation (input and output)", ""},
    {"--weights", "", "csv: a weight column after the rotation (input and output)", ""},
    {"--order", "ORDER", "csv quaternion component order, wxyz or xyzw (input and output)", "wxyz"},
    {"--degrees", "", "angles of euler, rotvec and axis-angle in degrees (input and output)", ""},
    {"--tolerance", "TOL",
     "accepted | |q| - 1 | and ||R^T R - I||_F, in [0, 0.1] (the file formats accept at least 1e-3); inside "
     "it input is projected",
     "1e-6"},
    {"--lenient", "", "skip bad rows (counted on standard error) instead of stopping at the first", ""},
    {"-o", "FILE", "write to FILE (atomically) instead of standard output", ""},
};
const char* kDescription =
    "Reads one rotation per record and writes one per record, 17 significant digits.\n"
    "\n"
    "csv (the default on both sides): numbers separated by commas or white space, '#' starts\n"
    "a comment line, a header line is allowed; [time,] rotation [,weight] with --times and\n"
    "--weights. matrix is 9 numbers, row-major; axis-angle is x y z angle; euler:SEQ uses\n"
    "scipy's names (upper case intrinsic, lower case extrinsic: euler:ZYX, euler:xyz).\n"
    "Quaternions are written canonical (w >= 0).\n"
    "\n"
    "File formats (--format, --to-format), and what their rotation is in rotkit's convention\n"
    "(p_world = R p_body):\n"
    "  tum     t tx ty tz qx qy qz qw; camera -> world (as written)\n"
    "  euroc   timestamp_ns,px,py,pz,qw,qx,qy,qz[,...]; body -> world (as written)\n"
    "  kitti   3x4 [R|t] row-major; camera -> world (as written)\n"
    "  colmap  images.txt IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME + POINTS2D line; the\n"
    "          file's (Q, T) map world -> camera: rotkit takes conj(Q) (camera -> world) and\n"
    "          the centre -R(Q)^T T, and writes them back the same way\n"
    "  g2o     VERTEX_SE3:QUAT id x y z qx qy qz qw (body -> world) and EDGE_SE3:QUAT i j ...\n"
    "          + 21 information entries (R_ij = R_i^T R_j)\n"
    "  toro    VERTEX3 id x y z roll pitch yaw, EDGE3 i j ... + 21 information entries;\n"
    "          R = Rz(yaw) Ry(pitch) Rx(roll)\n"
    "  egs     1DSfM EGs.txt i j R_ij(9, row-major) t_ij(3), R_ij = between(C_i, C_j)\n"
    "  broad   BROAD IMU CSV: the optical quaternion (sensor -> world); rows without optical\n"
    "          data (NaN) are skipped and counted on standard error (input only)\n"
    "Graph files give their vertices or their edges (--graph; auto: what the first record\n"
    "is). Edges go to g2o, toro, egs and csv only; poses go to every format but egs.\n"
    "Fields the input lacks are filled, and said here: no time -> the record's index (tum,\n"
    "euroc); no position -> 0 0 0; no id -> the index (colmap: index + 1, CAMERA_ID 1, NAME\n"
    "image_<id>); edges without information -> weight * identity. A pose written as TUM and\n"
    "read back, or as COLMAP and read back, is the same pose.\n"
    "\n"
    "A record that is not a rotation (quaternion of norm 0, NaN, norm off 1 by more than the\n"
    "tolerance; matrix not orthonormal or det < 0) or a malformed line stops the run with\n"
    "FILE:LINE: what is wrong, exit 2, and no output file (or is skipped with --lenient).";

RepresentationOptions representation_options(const Args& args) {
  RepresentationOptions options;
  try {
    options.order = parse_quat_order(args.get("--order"));
  } catch (const InvalidInput& e) {
    throw UsageError(e.what());
  }
  options.unit = args.has("--degrees") ? AngleUnit::degrees : AngleUnit::radians;
  // Beyond 0.1 "projecting" would turn a matrix that is no rotation into one.
  options.tolerance = args.get_double_in("--tolerance", 0.0, 0.1);
  return options;
}

Representation representation(const Args& args, const char* option) {
  try {
    return Representation::parse(args.get(option));
  } catch (const InvalidInput& e) {
    throw UsageError(e.what());
  }
}

data::RotationFormat format(const Args& args, const char* option) {
  try {
    return data::parse_rotation_format(args.get(option));
  } catch (const InvalidInput& e) {
    throw UsageError(std::string(option) + ": " + e.what());
  }
}
}  // namespace

int run_convert(int argc, char** argv) {
  const Args args(argc, argv, kOptions);
  if (args.help()) {
    print_help(std::cout,
               "rotkit convert --from REP --to REP [options] [FILE|-]\n"
               "       rotkit convert --format FMT --to-format FMT [options] [FILE|-]",
               kDescription, kOptions);
    return 0;
  }
  const data::RotationFormat in_format = format(args, "--format");
  const data::RotationFormat out_format = format(args, "--to-format");
  if (!data::has_rotation_writer(out_format)) throw UsageError("--to-format broad: BROAD is read, not written");
  const bool csv_in = in_format == data::RotationFormat::csv;
  const bool csv_out = out_format == data::RotationFormat::csv;
  if (csv_in && !args.has("--from")) throw UsageError("--from is required for csv input");
  if (csv_out && !args.has("--to")) throw UsageError("--to is required for csv output");
  if (!csv_in && args.has("--from")) throw UsageError(std::string("--from is for csv input; ") + data::to_string(in_format) + " fixes its own layout");
  if (!csv_out && args.has("--to")) throw UsageError(std::string("--to is for csv output; ") + data::to_string(out_format) + " fixes its own layout");
  if (!csv_in && !csv_out && (args.has("--times") || args.has("--weights"))) {
    throw UsageError("--times and --weights are csv columns; neither side is csv");
  }

  data::RotationReaderOptions read_options;
  read_options.values = representation_options(args);
  if (csv_in) {
    read_options.representation = representation(args, "--from");
    read_options.times = args.has("--times");
    read_options.weights = args.has("--weights");
  }
  try {
    read_options.graph = data::parse_graph_elements(args.get("--graph"));
  } catch (const InvalidInput& e) {
    throw UsageError(e.what());
  }
  const bool graph_in = in_format == data::RotationFormat::g2o || in_format == data::RotationFormat::toro ||
                        in_format == data::RotationFormat::egs;
  if (!graph_in && args.has("--graph")) throw UsageError("--graph applies to g2o, toro and egs input");
  read_options.lenient = args.has("--lenient");

  data::RotationWriterOptions write_options;
  write_options.values = read_options.values;
  if (csv_out) {
    write_options.representation = representation(args, "--to");
    write_options.times = args.has("--times");
    write_options.weights = args.has("--weights");
  }

  auto reader = data::open_rotation_reader(readable_input(args.input()), in_format, read_options);
  AtomicOutput output(args.get("-o"));
  auto writer = data::make_rotation_writer(output.stream(), out_format, write_options);
  data::RotationSample sample;
  while (reader->next(sample)) {
    try {
      writer->write(sample);
    } catch (const ParseError&) {
      throw;
    } catch (const InvalidInput& e) {
      // The writer names the sample's line; say which file.
      throw InvalidInput(reader->source() + ": " + e.what());
    }
  }
  if (reader->skipped_rows() > 0) {
    std::cerr << "rotkit convert: " << reader->skipped_rows() << " rows skipped";
    const auto& messages = reader->skipped_messages();
    if (!messages.empty()) std::cerr << ", the first: " << messages.front();
    std::cerr << "\n";
  }
  output.commit();
  return 0;
}

}  // namespace cli
}  // namespace rotkit
