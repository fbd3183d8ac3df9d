// rotkit convert: one rotation per input record, from one representation or
// file format to another.
#include <cmath>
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
using data::FormatTraits;
using data::FormatUse;

bool caller_columns(const FormatTraits& t) { return t.caller_columns; }
bool graph(const FormatTraits& t) { return t.relative_rotations; }
bool takes_edges(const FormatTraits& t) { return t.relative_rotations || t.caller_columns; }
bool takes_poses(const FormatTraits& t) { return t.orientations; }
bool only_read(const data::FileFormat& f) { return !serves(f, FormatUse::write_rotations); }

const std::vector<OptionSpec>& options() {
  static const std::vector<OptionSpec> specs = {
      {"--from", "REP", "csv input representation: quat, matrix, rotvec, axis-angle, mrp, euler:SEQ", ""},
      {"--to", "REP", "csv output representation (same names)", ""},
      {"--format", "FMT", "input format: " + format_names(FormatUse::read_rotations), "csv"},
      {"--to-format", "FMT", "output format: " + format_names(FormatUse::write_rotations), "csv"},
      {"--graph", "PART", format_list(FormatUse::read_rotations, graph, ", ") + " input: auto, vertices or edges",
       "auto"},
      {"--times", "", "csv: a time column before the rotation (input and output)", ""},
      {"--weights", "", "csv: a weight column after the rotation (input and output)", ""},
      {"--order", "ORDER", "csv quaternion component order, wxyz or xyzw (input and output)", "wxyz"},
      {"--degrees", "", "angles of euler, rotvec and axis-angle in degrees (input and output)", ""},
      tolerance_option(),
      {"--times-file", "FILE",
       "input times, one per record in file order (KITTI's times.txt; any format, overrides its own times)", ""},
      {"--to-times-file", "FILE",
       "write each record's time to FILE, one per line (KITTI's times.txt), with the output", ""},
      lenient_option(),
      {"-o", "FILE", "write to FILE (atomically) instead of standard output", ""},
  };
  return specs;
}

std::string description() {
  std::string read_only;
  for (const data::FileFormat& f : data::file_formats(FormatUse::read_rotations)) {
    if (only_read(f)) read_only += (read_only.empty() ? "" : ", ") + std::string(f.name);
  }
  return "Reads one rotation per record and writes one per record, each number in the shortest\n"
         "text that reads back exactly (0.1, not 0.10000000000000001; never -0).\n"
         "\n"
         "csv (the default on both sides): numbers separated by commas or white space, '#' starts\n"
         "a comment line, a header line is allowed; [time,] rotation [,weight] with --times and\n"
         "--weights. matrix is 9 numbers, row-major; axis-angle is x y z angle; euler:SEQ uses\n"
         "scipy's names (upper case intrinsic, lower case extrinsic: euler:ZYX, euler:xyz).\n"
         "Quaternions are written canonical (w >= 0).\n"
         "\n"
         "File formats (--format, --to-format), and what their rotation is in rotkit's convention\n"
         "(p_world = R p_body):\n" +
         format_summaries(FormatUse::read_rotations, true) + "\n" +
         (read_only.empty() ? std::string() : "Read only, no writer: " + read_only + ".\n") +
         "Graph files give their vertices or their edges (--graph; auto: what the first record\n"
         "is). Edges go to " + format_list(FormatUse::write_rotations, takes_edges, " and ") +
         " only;\nposes go to " + format_list(FormatUse::write_rotations, takes_poses, " and ") + ".\n"
         "Fields the input lacks are filled, and said here: no time -> the record's index (tum,\n"
         "euroc); no position -> 0 0 0; no id -> the index (colmap: index + 1, CAMERA_ID 1, NAME\n"
         "image_<id>); edges without information -> weight * identity. A pose written as TUM and\n"
         "read back, or as COLMAP and read back, is the same pose.\n"
         "\n"
         "Times: kitti has no time column; its times are KITTI's times.txt, one number per pose:\n"
         "read with --times-file FILE, written with --to-times-file FILE (both files appear\n"
         "together or not at all). colmap carries a time in NAME: a name that is a number, whole\n"
         "or without its extension (1305031098.6758.png), is the image's time, and an image\n"
         "without a name is written named by its time, so tum -> colmap -> tum keeps t. When the\n"
         "output cannot hold the input's times, a warning says so.\n"
         "\n"
         "A record that is not a rotation (quaternion of norm 0, NaN, norm off 1 by more than the\n"
         "tolerance; matrix not orthonormal or det < 0) or a malformed line stops the run with\n"
         "FILE:LINE: what is wrong, exit 2, and no output file (or is skipped with --lenient).";
}

RepresentationOptions representation_options(const Args& args) {
  RepresentationOptions options;
  try {
    options.order = parse_quat_order(args.get("--order"));
  } catch (const InvalidInput& e) {
    throw UsageError(e.what());
  }
  options.unit = args.has("--degrees") ? AngleUnit::degrees : AngleUnit::radians;
  options.tolerance = input_tolerance(args);
  return options;
}

Representation representation(const Args& args, const char* option) {
  try {
    return Representation::parse(args.get(option));
  } catch (const InvalidInput& e) {
    throw UsageError(e.what());
  }
}

}  // namespace

int run_convert(int argc, char** argv) {
  const Args args(argc, argv, options());
  if (args.help()) {
    print_help(std::cout,
               "rotkit convert --from REP --to REP [options] [FILE|-]\n"
               "       rotkit convert --format FMT --to-format FMT [options] [FILE|-]",
               description(), options());
    return 0;
  }
  const data::FileFormat& in_format = format_option(args, "--format", FormatUse::read_rotations);
  const data::FileFormat& out_format = format_option(args, "--to-format", FormatUse::write_rotations);
  // csv: the caller chooses the columns; every other format fixes its own.
  const bool csv_in = in_format.traits.caller_columns;
  const bool csv_out = out_format.traits.caller_columns;
  if (csv_in && !args.has("--from")) throw UsageError(std::string("--from is required for ") + in_format.name + " input");
  if (csv_out && !args.has("--to")) throw UsageError(std::string("--to is required for ") + out_format.name + " output");
  const std::string csv = format_list(FormatUse::read_rotations, caller_columns, " and ");
  if (!csv_in && args.has("--from")) throw UsageError("--from is for " + csv + " input; " + in_format.name + " fixes its own layout");
  if (!csv_out && args.has("--to")) throw UsageError("--to is for " + csv + " output; " + out_format.name + " fixes its own layout");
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
  if (!in_format.traits.relative_rotations && args.has("--graph")) {
    throw UsageError("--graph applies to " + format_list(FormatUse::read_rotations, graph, " and ") + " input");
  }
  read_options.lenient = args.has("--lenient");
  read_options.times_path = args.get("--times-file");
  if (args.has("--times-file")) read_options.times_path = readable_input(read_options.times_path);

  data::RotationWriterOptions write_options;
  write_options.values = read_options.values;
  if (csv_out) {
    write_options.representation = representation(args, "--to");
    write_options.times = args.has("--times");
    write_options.weights = args.has("--weights");
  }

  auto reader = data::open_rotation_reader(readable_input(args.input()), in_format, read_options);
  // The poses and their times file appear together or not at all.
  OutputSet outputs;
  AtomicOutput& output = outputs.add(args.get("-o"));
  if (args.has("--to-times-file")) write_options.times_out = &outputs.add(args.get("--to-times-file")).stream();
  auto writer = data::make_rotation_writer(output.stream(), out_format, write_options);
  // Times the output cannot hold: said once, on standard error.
  const bool output_keeps_times = out_format.traits.times || (csv_out && write_options.times) ||
                                  write_options.times_out != nullptr;
  bool times_dropped = false;
  data::RotationSample sample;
  while (reader->next(sample)) {
    if (!output_keeps_times && !times_dropped && std::isfinite(sample.time) &&
        !(out_format.traits.times_in_names && sample.name.empty())) {
      times_dropped = true;
      std::cerr << "rotkit convert: warning: " << out_format.name
                << " has no time column: the input's times are not written (--to-times-file FILE keeps them)\n";
    }
    try {
      writer->write(sample);
    } catch (const ParseError&) {
      throw;
    } catch (const InvalidInput& e) {
      // The writer names the sample's line; say which file.
      throw InvalidInput(reader->source() + ": " + e.what());
    }
  }
  report_skipped_rows("convert", *reader);
  outputs.commit();
  return 0;
}

}  // namespace cli
}  // namespace rotkit
