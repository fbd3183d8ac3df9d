// rotkit convert: one rotation per input row, from one representation to another.
#include <iostream>
#include <string>
#include <vector>

#include "cli_common.h"
#include "commands.h"
#include "rotkit/core/error.h"
#include "rotkit/core/representation.h"
#include "rotkit/data/number_table.h"

namespace rotkit {
namespace cli {

namespace {
const std::vector<OptionSpec> kOptions = {
    {"--from", "REP", "input representation: quat, matrix, rotvec, axis-angle, mrp, euler:SEQ", ""},
    {"--to", "REP", "output representation (same names)", ""},
    {"--order", "ORDER", "quaternion component order, wxyz or xyzw (input and output)", "wxyz"},
    {"--degrees", "", "angles of euler, rotvec and axis-angle in degrees (input and output)", ""},
    {"--tolerance", "TOL", "accepted | |q| - 1 | and ||R^T R - I||_F; inside it input is projected", "1e-6"},
    {"-o", "FILE", "write to FILE (atomically) instead of standard output", ""},
};
const char* kDescription =
    "Reads one rotation per row (numbers separated by commas or white space; '#' starts a\n"
    "comment line; a header line is allowed) and writes one CSV row per input row with 17\n"
    "significant digits. matrix is 9 numbers, row-major; axis-angle is x y z angle; euler:SEQ\n"
    "uses scipy's names (upper case intrinsic, lower case extrinsic: euler:ZYX, euler:xyz).\n"
    "Quaternions are written canonical (w >= 0). A row that is not a rotation (quaternion of\n"
    "norm 0, NaN, norm off 1 by more than the tolerance; matrix not orthonormal or det < 0)\n"
    "stops the run with FILE:LINE: what is wrong, exit 2, and no output file.";
}  // namespace

int run_convert(int argc, char** argv) {
  const Args args(argc, argv, kOptions);
  if (args.help()) {
    print_help(std::cout, "rotkit convert --from REP --to REP [options] [FILE|-]", kDescription, kOptions);
    return 0;
  }
  if (!args.has("--from") || !args.has("--to")) throw UsageError("--from and --to are required");
  Representation from, to;
  try {
    from = Representation::parse(args.get("--from"));
    to = Representation::parse(args.get("--to"));
  } catch (const InvalidInput& e) {
    throw UsageError(e.what());
  }
  RepresentationOptions options;
  try {
    options.order = parse_quat_order(args.get("--order"));
  } catch (const InvalidInput& e) {
    throw UsageError(e.what());
  }
  options.unit = args.has("--degrees") ? AngleUnit::degrees : AngleUnit::radians;
  options.tolerance = args.get_double("--tolerance");

  auto reader = data::NumberTableReader::open(args.input());
  AtomicOutput output(args.get("-o"));
  std::ostream& out = output.stream();
  data::NumberRow row;
  std::vector<double> values(to.size());
  std::string line;
  while (reader->next(row)) {
    if (static_cast<int>(row.values.size()) != from.size()) {
      reader->fail(row.line, from.name() + " needs " + std::to_string(from.size()) + " numbers, found " +
                                 std::to_string(row.values.size()));
    }
    Eigen::Quaterniond q;
    try {
      q = rotation_from_values(row.values.data(), from, options);
    } catch (const ParseError&) {
      throw;
    } catch (const InvalidInput& e) {
      reader->fail(row.line, e.what());
    }
    values_from_rotation(q, to, options, values.data());
    line.clear();
    for (std::size_t k = 0; k < values.size(); ++k) {
      if (k) line += ',';
      line += format_double(values[k]);
    }
    line += '\n';
    out << line;
  }
  output.commit();
  return 0;
}

}  // namespace cli
}  // namespace rotkit
