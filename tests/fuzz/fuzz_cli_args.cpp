// libFuzzer harness of the command line's option parser rotkit::cli::Args
// (cli/cli_common.cpp, compiled into this executable). The input is split at
// NUL bytes into argv. Properties: Args either throws UsageError or parses;
// then every declared option answers get() (value or default), get_double()
// (a finite number or UsageError), get_double_in() and get_int_in() (a number
// in the range or UsageError), flags read "1", and there are at most max_positionals
// positionals. Every word is also given to the option value parsers the
// subcommands use (--format, --order, --from/--to representations, Euler
// sequences, ranged numbers): each returns a valid value or throws
// InvalidInput / UsageError, and a ranged number is finite and inside its
// range.
//
// cli_common.cpp's json_escape calls rotkit::bench::json_string from
// bench/accuracy (report.cpp), which would drag the whole benchmark machinery
// (sweeps, peers, Ceres, OpenGV) into the harness: the stub below stands in
// for it, so JSON escaping is not fuzzed here, only Args.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "cli_common.h"
#include "rotkit/core/error.h"
#include "rotkit/core/euler.h"
#include "rotkit/core/quaternion.h"
#include "rotkit/core/representation.h"
#include "rotkit/data/rotation_reader.h"

namespace rotkit {
namespace bench {
std::string json_string(const std::string& s) { return "\"" + s + "\""; }
}  // namespace bench
}  // namespace rotkit

namespace {

[[noreturn]] void fail(const char* what) {
  std::fprintf(stderr, "rotkit fuzz property broken: %s\n", what);
  std::abort();
}

const std::vector<rotkit::cli::OptionSpec>& specs() {
  static const std::vector<rotkit::cli::OptionSpec> s = {
      {"--format", "NAME", "input format", "csv"},
      {"--n", "N", "rows", "100"},
      {"--noise-deg", "S", "noise", "1.0"},
      {"--tolerance", "T", "unit-norm tolerance", ""},
      {"--weights", "", "a flag", ""},
      {"--lenient", "", "a flag", ""},
      {"-o", "FILE", "output", ""},
  };
  return s;
}

// The value parsers of the subcommands' options, on one word.
void parse_values(const std::string& word) {
  try {
    (void)rotkit::data::file_format(word, rotkit::data::FormatUse::read_rotations);
  } catch (const rotkit::InvalidInput&) {
  }
  try {
    (void)rotkit::parse_quat_order(word);
  } catch (const rotkit::InvalidInput&) {
  }
  try {
    const rotkit::Representation r = rotkit::Representation::parse(word);
    if (r.size() < 1 || r.size() > 9) fail("a representation with an impossible size");
  } catch (const rotkit::InvalidInput&) {
  }
  try {
    (void)rotkit::EulerSequence::parse(word);
  } catch (const rotkit::InvalidInput&) {
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::vector<std::string> words;
  std::string cur;
  for (std::size_t k = 0; k < size && words.size() < 64; ++k) {
    if (data[k] == 0) {
      words.push_back(cur);
      cur.clear();
    } else {
      cur.push_back(static_cast<char>(data[k]));
    }
  }
  if (!cur.empty() || words.empty()) words.push_back(cur);
  std::vector<char*> argv;
  for (auto& w : words) argv.push_back(&w[0]);
  argv.push_back(nullptr);
  for (const auto& w : words) parse_values(w);
  const int max_positionals = size % 2 == 0 ? 1 : 2;
  try {
    const rotkit::cli::Args args(static_cast<int>(words.size()), argv.data(), specs(), max_positionals);
    if (static_cast<int>(args.positionals().size()) > max_positionals) fail("too many positionals accepted");
    if (args.positionals().empty() && args.input() != "-") fail("input() without positionals is not '-'");
    for (const auto& spec : specs()) {
      const std::string v = args.get(spec.name);
      if (!args.has(spec.name) && v != spec.default_value) fail("get() of an absent option is not its default");
      if (spec.value_name.empty() && args.has(spec.name) && v != "1") fail("a flag does not read 1");
      try {
        const double d = args.get_double(spec.name);
        if (!std::isfinite(d)) fail("get_double returned a non-finite number");
      } catch (const rotkit::cli::UsageError&) {
      }
      try {
        const double d = args.get_double_in(spec.name, -1.0, 180.0);
        if (!(d >= -1.0 && d <= 180.0)) fail("get_double_in returned a value outside its range");
      } catch (const rotkit::cli::UsageError&) {
      }
      try {
        const long long n = args.get_int_in(spec.name, 1, 1000000000);
        if (n < 1 || n > 1000000000) fail("get_int_in returned a value outside its range");
      } catch (const rotkit::cli::UsageError&) {
      }
    }
  } catch (const rotkit::cli::UsageError&) {
  }
  return 0;
}
