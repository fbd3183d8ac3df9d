// Shared plumbing of the rotkit command line: option parsing, input sources,
// atomic output files, number formatting, a small JSON writer.
//
// Exit codes (CONVENTIONS.md): 0 success, 2 bad input or usage, 1 internal
// failure. No output file is ever left half written: AtomicOutput writes a
// regular file through a temporary file in the target's folder and renames it
// only on commit(); the temporary file is removed on every failure and on
// SIGINT, SIGTERM, SIGHUP and SIGPIPE.
#pragma once

#include <signal.h>
#include <sys/types.h>

#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <ostream>
#include <set>
#include <sstream>
#include <stdexcept>
#include <streambuf>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "rotkit/data/formats.h"
#include "rotkit/data/rotation_reader.h"

namespace rotkit {
namespace cli {

/// Bad usage (unknown option, missing value): exit 2 with a hint to --help.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// An output that cannot be written (missing or unwritable folder, full disk,
/// closed standard output): exit 2 with the system's reason.
class OutputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A user-supplied value for a message: core's quote_for_message (every byte
/// outside printable ASCII as \xNN, so a terminal never sees raw control,
/// escape or bidirectional-override sequences from argv, and the message stays
/// one line), shown up to 200 bytes, then "... (N bytes)".
std::string cli_quote(const std::string& value);
/// The same escaping without the quotes, for a path that starts a message
/// ("PATH: cannot write: ...").
std::string cli_printable(const std::string& value);

/// The folder of the running executable (/proc/self/exe), "" when unknown:
/// what the tool finds beside itself (the bench harness, the Python package)
/// is found from here at run time, never from paths compiled in.
std::string executable_directory();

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
  /// a lone "-" is a positional (standard input); "--" ends the options, so
  /// every later argument is a positional (a file named "-x" or "--help").
  /// Throws UsageError for an undeclared option or a missing value. Sets
  /// help() for -h/--help. A repeated option keeps its last value.
  Args(int argc, char** argv, const std::vector<OptionSpec>& specs, int max_positionals = 1);

  bool help() const { return help_; }
  bool has(const std::string& name) const { return values_.count(name) > 0; }
  /// The value, the declared default, or "" when neither.
  std::string get(const std::string& name) const;
  /// Parses the value as a finite number; UsageError naming the option otherwise.
  double get_double(const std::string& name) const;
  /// As get_double, and the value must lie in the interval from lo to hi
  /// (each end open or closed); the UsageError states the interval.
  double get_double_in(const std::string& name, double lo, double hi, bool lo_open = false,
                       bool hi_open = false) const;
  /// A whole number in [lo, hi] (no wrap-around: out-of-range text is an error).
  long long get_int_in(const std::string& name, long long lo, long long hi) const;
  const std::vector<std::string>& positionals() const { return positionals_; }
  /// The one input path ("-" when none was given).
  std::string input() const { return positionals_.empty() ? "-" : positionals_[0]; }

 private:
  std::map<std::string, std::string> values_;
  std::map<std::string, std::string> defaults_;
  std::vector<std::string> positionals_;
  bool help_ = false;
};

/// Levenshtein's edit distance (insertions, deletions, substitutions).
std::size_t edit_distance(const std::string& a, const std::string& b);
/// The one name of `names` that `typed` is a likely typo of (a few edits
/// away, or a prefix of it alone), "" when none or two are as close: the
/// "did you mean --method?" of unknown options and subcommands.
std::string closest_name(const std::string& typed, const std::vector<std::string>& names);

// ---- the input rule of every command that reads rotations -----------------------

/// The largest --tolerance: beyond it "projecting" would turn a matrix that is
/// no rotation into one.
constexpr double kMaxInputTolerance = 0.1;
/// `--tolerance TOL`, one definition for every command that reads rotations
/// (the same default as the library's and Python's, core's kUnitNormTolerance):
/// a quaternion within TOL of unit norm, or a matrix within TOL of
/// orthonormal, is normalized or projected; farther, the row is refused
/// (FILE:LINE). The file formats (all but csv) accept at least 1e-3 whatever
/// TOL (rotation_reader.h: they are written with 4 to 9 digits).
OptionSpec tolerance_option();
/// The value of --tolerance, a UsageError outside [0, kMaxInputTolerance].
double input_tolerance(const Args& args);
/// `--lenient`: skip bad rows instead of stopping at the first.
OptionSpec lenient_option();
/// "rotkit COMMAND: N rows of FILE skipped, the first: FILE:LINE: why" on
/// standard error when the reader skipped any (lenient mode, BROAD rows
/// without optical data); nothing otherwise. The JSON outputs carry
/// skipped_rows as well, 0 included.
void report_skipped_rows(const std::string& command, const data::RotationReader& reader);

/// Prints "usage" and the option table.
void print_help(std::ostream& out, const std::string& usage, const std::string& description,
                const std::vector<OptionSpec>& specs);

// ---- file formats: the registry of rotkit::data (formats.h) ---------------------

/// The format named by `option` (its value or default) that serves `use`;
/// UsageError "OPTION: unknown format 'X' (expected a, b, c)" otherwise.
const data::FileFormat& format_option(const Args& args, const char* option, data::FormatUse use);
/// "csv|tum|...": the formats that serve `use`, for an option's help.
std::string format_names(data::FormatUse use);
/// "  NAME    summary" lines (wrapped, indented) of the formats that serve
/// `use`, for a description; formats whose columns the caller chooses (csv)
/// are left out when `fixed_layout_only`.
std::string format_summaries(data::FormatUse use, bool fixed_layout_only);
/// "a, b and c" (or "a, b or c"): the formats that serve `use` and `has`.
std::string format_list(data::FormatUse use, bool (*has)(const data::FormatTraits&), const char* last_separator);

/// Returns `path` when it can be opened for reading ("-", standard input,
/// always can); otherwise throws InvalidInput "PATH: cannot read: <reason>"
/// with the system's reason (no such file, permission denied, is a directory).
/// Checked before a reader opens the file so that the message says why.
std::string readable_input(const std::string& path);

/// A std::streambuf over a file descriptor that remembers the first write
/// error (errno), so that the message can say why a write failed (a
/// std::ofstream only knows that it failed).
class FdStreambuf : public std::streambuf {
 public:
  explicit FdStreambuf(int fd);
  /// Writes what is buffered; false when this or an earlier write failed.
  bool drain();
  /// errno of the first failed write, 0 when none failed.
  int error() const { return error_; }

 protected:
  int_type overflow(int_type ch) override;
  int sync() override { return drain() ? 0 : -1; }

 private:
  bool write_all(const char* p, std::size_t n);
  int fd_;
  int error_ = 0;
  char buffer_[1 << 16];
};

/// Standard output: main() routes std::cout through this, flushes it at the
/// end of every subcommand and reports a failed write (full disk, closed
/// pipe) as "error writing to standard output: <reason>".
FdStreambuf& stdout_buffer();
/// Throws OutputError when a write to standard output failed.
void check_stdout();

/// Output to a file or to standard output ("" or "-").
/// - A regular file (new or existing) is written atomically: a temporary file
///   in the target's folder, renamed onto the target by commit(). An existing
///   file keeps its mode and owner.
/// - A symbolic link is followed to its final target, which is written as
///   above; the link itself stays.
/// - Anything else (FIFO, character or block device such as /dev/null or
///   /dev/stdout) is written through directly and never replaced.
/// If destroyed without commit(), the temporary file is removed and the
/// target is untouched. Errors are OutputError "PATH: cannot write: <reason>".
class AtomicOutput {
 public:
  explicit AtomicOutput(const std::string& path);
  ~AtomicOutput();
  AtomicOutput(const AtomicOutput&) = delete;
  AtomicOutput& operator=(const AtomicOutput&) = delete;
  std::ostream& stream() { return *stream_; }
  /// finish() then publish(). Throws on failure.
  void commit();

  // The two halves of commit(), for OutputSet.
  /// Flushes and closes (fsync for a temporary file); throws on a write error.
  void finish();
  /// Renames the temporary file onto the target (nothing for direct writes).
  void publish();
  /// Whether publish() replaces a file (so that OutputSet can roll it back).
  bool replaces_file() const { return !temp_path_.empty(); }
  /// The file publish() writes (symbolic links followed).
  const std::string& target() const { return target_; }
  /// Whether the target existed as a regular file when this was opened.
  bool target_existed() const { return target_existed_; }
  /// The temporary file ("" for standard output and direct writes).
  const std::string& temp_path() const { return temp_path_; }

 private:
  [[noreturn]] void fail(int error) const;
  std::string path_;      ///< as given, for messages
  std::string target_;    ///< the final file (symbolic links resolved)
  std::string temp_path_; ///< "" for standard output and direct writes
  int temp_slot_ = -1;    ///< in the signal-cleanup registry
  int fd_ = -1;
  bool target_existed_ = false;
  bool finished_ = false;
  bool committed_ = false;
  std::unique_ptr<FdStreambuf> buffer_;
  std::unique_ptr<std::ostream> file_stream_;
  std::ostream* stream_ = nullptr;
};

/// Several outputs that appear together or not at all (a data file and its
/// ground truth; a report and its sections): commit() first finishes every
/// temporary file (any write error: nothing is renamed), then renames them
/// all with SIGINT/SIGTERM/SIGHUP held back, and if a rename fails puts back
/// what the earlier ones replaced (from a hard link to each replaced file,
/// where the file system allows one).
class OutputSet {
 public:
  /// The output's stream stays valid for the life of the set.
  AtomicOutput& add(const std::string& path);
  void commit();

 private:
  std::vector<std::unique_ptr<AtomicOutput>> outputs_;
};

/// Remembers a temporary path to be unlinked if the process is killed by
/// SIGINT, SIGTERM, SIGHUP or SIGPIPE (the handler unlinks every registered
/// path, async-signal-safely, then re-raises the signal with its default
/// action). Returns the slot for forget_temp_path(). 64 slots: a run holds a
/// handful of temporary files at a time.
int remember_temp_path(const std::string& path);
void forget_temp_path(int slot);

/// Holds SIGINT, SIGTERM, SIGHUP and SIGPIPE back for its lifetime (they are
/// delivered when it ends), for steps that must not be cut in half.
class SignalHold {
 public:
  SignalHold();
  ~SignalHold();
  SignalHold(const SignalHold&) = delete;
  SignalHold& operator=(const SignalHold&) = delete;

 private:
  sigset_t old_;
};

/// The shortest text that reads back as exactly `v` (std::to_chars' shortest
/// round trip), "0" for -0, nan / inf / -inf: every number the CLI prints.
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
