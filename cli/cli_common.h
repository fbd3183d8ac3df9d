// Shared plumbing of the rotkit command line: option parsing, input sources,
// atomic output files, number formatting, a small JSON writer.
//
// Exit codes (CONVENTIONS.md): 0 success, 2 bad input or usage, 1 internal
// failure. No output file is ever left half written: AtomicOutput writes to a
// temporary file beside the target and renames it only on commit().
#pragma once

#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <ostream>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace rotkit {
namespace cli {

/// Bad usage (unknown option, missing value): exit 2 with a hint to --help.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Declared options of one subcommand, for parsing and for --help.
struct OptionSpec {
  std::string name;         ///< "--method"
  std::string value_name;   ///< "" for a flag, else e.g. "NAME"
  std::string help;
  std::string default_value;
};

class Args {
 public:
  /// Parses argv after the subcommand name. "--opt value" and "--opt=value";
  /// a lone "-" is a positional (standard input). Throws UsageError for an
  /// undeclared option or a missing value. Sets help() for -h/--help.
  Args(int argc, char** argv, const std::vector<OptionSpec>& specs, int max_positionals = 1);

  bool help() const { return help_; }
  bool has(const std::string& name) const { return values_.count(name) > 0; }
  /// The value, the declared default, or "" when neither.
  std::string get(const std::string& name) const;
  /// Parses the value as a number; UsageError naming the option otherwise.
  double get_double(const std::string& name) const;
  long long get_int(const std::string& name) const;
  const std::vector<std::string>& positionals() const { return positionals_; }
  /// The one input path ("-" when none was given).
  std::string input() const { return positionals_.empty() ? "-" : positionals_[0]; }

 private:
  std::map<std::string, std::string> values_;
  std::map<std::string, std::string> defaults_;
  std::vector<std::string> positionals_;
  bool help_ = false;
};

/// Prints "usage" and the option table.
void print_help(std::ostream& out, const std::string& usage, const std::string& description,
                const std::vector<OptionSpec>& specs);

/// Output to a file (atomically: temp file + rename on commit) or to stdout
/// for "" or "-". If destroyed without commit(), the temp file is removed and
/// the target is untouched.
class AtomicOutput {
 public:
  explicit AtomicOutput(const std::string& path);
  ~AtomicOutput();
  AtomicOutput(const AtomicOutput&) = delete;
  AtomicOutput& operator=(const AtomicOutput&) = delete;
  std::ostream& stream();
  /// Flushes, checks for write errors, renames into place. Throws on failure.
  void commit();

 private:
  std::string path_;
  std::string temp_path_;
  std::unique_ptr<std::ofstream> file_;
  bool committed_ = false;
};

/// %.17g: enough digits to read every double back exactly.
std::string format_double(double v);

/// A minimal JSON object writer for the subcommands' one-object outputs.
class JsonObject {
 public:
  JsonObject& add(const std::string& key, double v);
  JsonObject& add(const std::string& key, long long v);
  JsonObject& add(const std::string& key, int v) { return add(key, static_cast<long long>(v)); }
  JsonObject& add(const std::string& key, std::size_t v) { return add(key, static_cast<long long>(v)); }
  JsonObject& add(const std::string& key, bool v);
  JsonObject& add(const std::string& key, const std::string& v);
  JsonObject& add(const std::string& key, const char* v) { return add(key, std::string(v)); }
  JsonObject& add_null(const std::string& key);
  JsonObject& add(const std::string& key, const std::vector<double>& v);
  JsonObject& add(const std::string& key, const std::vector<long long>& v);
  /// Nested rows: a matrix as [[row0], [row1], ...].
  JsonObject& add(const std::string& key, const Eigen::MatrixXd& m);
  JsonObject& add_raw(const std::string& key, const std::string& json);
  std::string str() const;

 private:
  std::vector<std::pair<std::string, std::string>> fields_;
};

std::string json_escape(const std::string& s);
/// JSON number or null for a non-finite value.
std::string json_number(double v);

}  // namespace cli
}  // namespace rotkit
