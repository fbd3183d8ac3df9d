#include "cli_common.h"

#include <fcntl.h>
#include <pthread.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <iomanip>
#include <iostream>

#include "rotkit/core/error.h"
#include "rotkit/core/quaternion.h"

namespace rotkit {
namespace cli {

// ---- messages -----------------------------------------------------------------

// Option values may be long (a path, a list): they are shown up to 200 bytes,
// longer than a file field in a reader's message.
constexpr std::size_t kMessageBytes = 200;

std::string cli_quote(const std::string& value) { return quote_for_message(value, kMessageBytes); }
std::string cli_printable(const std::string& value) { return printable_for_message(value, kMessageBytes); }

// ---- options ------------------------------------------------------------------

std::size_t edit_distance(const std::string& a, const std::string& b) {
  // Levenshtein's distance by the two-row dynamic programme: O(|a| |b|) time,
  // O(|b|) memory (option names are a few dozen bytes).
  std::vector<std::size_t> previous(b.size() + 1), current(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) previous[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    current[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t substitution = previous[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1);
      current[j] = std::min({previous[j] + 1, current[j - 1] + 1, substitution});
    }
    std::swap(previous, current);
  }
  return previous[b.size()];
}

std::string closest_name(const std::string& typed, const std::vector<std::string>& names) {
  // Close enough to be a typo: at most a third of the longer name (and at
  // least 1, at most 3) edits away, e.g. --metod -> --method, --tolerence ->
  // --tolerance; anything farther is a different word and gets no guess. A
  // prefix of exactly one name (--meth) is suggested too.
  std::string best;
  std::size_t best_distance = static_cast<std::size_t>(-1);
  bool tie = false;
  for (const std::string& name : names) {
    const std::size_t d = edit_distance(typed, name);
    if (d < best_distance) {
      best = name;
      best_distance = d;
      tie = false;
    } else if (d == best_distance) {
      tie = true;
    }
  }
  const std::size_t longer = std::max(typed.size(), best.size());
  const std::size_t limit = std::min<std::size_t>(3, std::max<std::size_t>(1, longer / 3));
  if (!best.empty() && !tie && best_distance <= limit) return best;
  std::string prefixed;
  for (const std::string& name : names) {
    if (typed.size() >= 3 && name.compare(0, typed.size(), typed) == 0) {
      if (!prefixed.empty()) return "";
      prefixed = name;
    }
  }
  return prefixed;
}

namespace {
// "unknown option '--metod' (did you mean --method?)"
std::string unknown_option(const std::string& typed, const std::vector<OptionSpec>& specs, const char* note) {
  std::vector<std::string> names = {"--help"};
  for (const auto& spec : specs) names.push_back(spec.name);
  const std::string guess = closest_name(typed, names);
  return "unknown option " + cli_quote(typed) + (guess.empty() ? std::string() : " (did you mean " + guess + "?)") +
         note;
}
}  // namespace

Args::Args(int argc, char** argv, const std::vector<OptionSpec>& specs, int max_positionals) {
  std::map<std::string, const OptionSpec*> by_name;
  for (const auto& s : specs) {
    by_name[s.name] = &s;
    if (!s.default_value.empty()) defaults_[s.name] = s.default_value;
  }
  bool options_ended = false;
  for (int i = 0; i < argc; ++i) {
    std::string a = argv[i];
    if (options_ended) {
      positionals_.push_back(a);
      continue;
    }
    if (a == "--") {  // POSIX utility syntax guideline 10: the end of the options
      options_ended = true;
      continue;
    }
    if (a == "-h" || a == "--help") {
      help_ = true;
      continue;
    }
    if (a.size() > 2 && a.compare(0, 2, "--") == 0) {
      std::string value;
      bool inline_value = false;
      const auto eq = a.find('=');
      if (eq != std::string::npos) {
        value = a.substr(eq + 1);
        a = a.substr(0, eq);
        inline_value = true;
      }
      const auto it = by_name.find(a);
      if (it == by_name.end()) throw UsageError(unknown_option(a, specs, ""));
      if (it->second->value_name.empty()) {
        if (inline_value) throw UsageError(a + " takes no value");
        values_[a] = "1";
      } else {
        if (!inline_value) {
          if (i + 1 >= argc) throw UsageError(a + " needs a value (" + it->second->value_name + ")");
          value = argv[++i];
        }
        values_[a] = value;
      }
      continue;
    }
    if (a.size() > 1 && a[0] == '-') {
      // Short options are the declared ones with a one-letter alias, e.g. -o.
      const auto it = by_name.find(a);
      if (it == by_name.end()) {
        throw UsageError(unknown_option(a, specs, " (a file of that name: put -- before it)"));
      }
      if (it->second->value_name.empty()) {
        values_[a] = "1";
      } else {
        if (i + 1 >= argc) throw UsageError(a + " needs a value (" + it->second->value_name + ")");
        values_[a] = argv[++i];
      }
      continue;
    }
    positionals_.push_back(a);
  }
  if (static_cast<int>(positionals_.size()) > max_positionals) {
    throw UsageError("too many arguments: " + cli_quote(positionals_.back()));
  }
}

std::string Args::get(const std::string& name) const {
  auto it = values_.find(name);
  if (it != values_.end()) return it->second;
  auto d = defaults_.find(name);
  return d != defaults_.end() ? d->second : std::string();
}

namespace {
bool parse_finite(const std::string& s, double* v) {
  char* end = nullptr;
  errno = 0;
  *v = std::strtod(s.c_str(), &end);
  return !s.empty() && end == s.c_str() + s.size() && std::isfinite(*v);
}
}  // namespace

double Args::get_double(const std::string& name) const {
  const std::string s = get(name);
  double v = 0;
  if (!parse_finite(s, &v)) throw UsageError(name + " needs a finite number, not " + cli_quote(s));
  return v;
}

double Args::get_double_in(const std::string& name, double lo, double hi, bool lo_open, bool hi_open) const {
  const std::string s = get(name);
  double v = 0;
  const bool ok = parse_finite(s, &v) && (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
  if (!ok) {
    throw UsageError(name + " must be a number in " + (lo_open ? "(" : "[") + format_number(lo) + ", " +
                     format_number(hi) + (hi_open ? ")" : "]") + ", not " + cli_quote(s));
  }
  return v;
}

long long Args::get_int_in(const std::string& name, long long lo, long long hi) const {
  const std::string s = get(name);
  char* end = nullptr;
  errno = 0;
  const long long v = std::strtoll(s.c_str(), &end, 10);
  if (s.empty() || end != s.c_str() + s.size() || errno == ERANGE || v < lo || v > hi) {
    throw UsageError(name + " must be a whole number in [" + std::to_string(lo) + ", " + std::to_string(hi) +
                     "], not " + cli_quote(s));
  }
  return v;
}

OptionSpec tolerance_option() {
  return {"--tolerance", "TOL",
          "accepted | |q| - 1 | of a quaternion and ||R^T R - I||_F of a matrix, in [0, 0.1]; inside it the input "
          "is normalized or projected, outside it the row is refused (file formats written with few digits: at "
          "least 1e-3)",
          format_double(kUnitNormTolerance)};
}

double input_tolerance(const Args& args) {
  // Beyond 0.1 "projecting" would turn a matrix that is no rotation into one.
  return args.get_double_in("--tolerance", 0.0, kMaxInputTolerance);
}

OptionSpec lenient_option() {
  return {"--lenient", "", "skip bad rows (counted on standard error and in the JSON) instead of stopping at the first",
          ""};
}

void report_skipped_rows(const std::string& command, const data::RotationReader& reader) {
  const std::size_t skipped = reader.skipped_rows();
  if (skipped == 0) return;
  std::cerr << "rotkit " << command << ": " << skipped << (skipped == 1 ? " row" : " rows") << " of "
            << cli_printable(reader.source()) << " skipped";
  const auto& messages = reader.skipped_messages();
  if (!messages.empty()) std::cerr << ", the first: " << messages.front();
  std::cerr << "\n";
}

void print_help(std::ostream& out, const std::string& usage, const std::string& description,
                const std::vector<OptionSpec>& specs) {
  out << "usage: " << usage << "\n\n" << description << "\n\noptions:\n";
  for (const auto& s : specs) {
    std::string left = "  " + s.name + (s.value_name.empty() ? "" : " " + s.value_name);
    out << std::left << std::setw(30) << left << " " << s.help;
    if (!s.default_value.empty()) out << " (default " << s.default_value << ")";
    out << "\n";
  }
  out << std::left << std::setw(30) << "  -h, --help" << " this help\n";
  out << std::left << std::setw(30) << "  --" << " end of the options: what follows is FILE, even if it starts with -\n";
}

// ---- file formats -------------------------------------------------------------

const data::FileFormat& format_option(const Args& args, const char* option, data::FormatUse use) {
  try {
    return data::file_format(args.get(option), use);
  } catch (const InvalidInput& e) {
    throw UsageError(std::string(option) + ": " + e.what());
  }
}

std::string format_names(data::FormatUse use) { return data::file_format_names(use, "|"); }

std::string format_summaries(data::FormatUse use, bool fixed_layout_only) {
  constexpr std::size_t kIndent = 10, kWidth = 90;
  std::string out;
  for (const data::FileFormat& f : data::file_formats(use)) {
    if (fixed_layout_only && f.traits.caller_columns) continue;
    std::string line = "  " + std::string(f.name);
    line.resize(std::max(line.size() + 1, kIndent), ' ');
    // Words of the summary, wrapped at kWidth onto indented lines.
    std::istringstream words(f.summary);
    std::string word;
    bool first = true;
    while (words >> word) {
      if (!first && line.size() + 1 + word.size() > kWidth) {
        out += line + "\n";
        line = std::string(kIndent, ' ');
        first = true;
      }
      line += (first ? "" : " ") + word;
      first = false;
    }
    out += line + "\n";
  }
  if (!out.empty()) out.pop_back();
  return out;
}

std::string format_list(data::FormatUse use, bool (*has)(const data::FormatTraits&), const char* last_separator) {
  return data::file_format_list(use, has, last_separator);
}

// ---- input --------------------------------------------------------------------

std::string readable_input(const std::string& path) {
  if (path == "-") return path;
  const auto fail = [&](int error) {
    throw InvalidInput(cli_printable(path) + ": cannot read: " + std::strerror(error));
  };
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) fail(errno);
  if (S_ISDIR(st.st_mode)) fail(EISDIR);
  // Opening a FIFO would wait for its writer (and a reader must not consume
  // it): only regular files are opened here.
  if (S_ISREG(st.st_mode)) {
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) fail(errno);
    ::close(fd);
  }
  return path;
}

// ---- signal cleanup of temporary files ------------------------------------------

namespace {

constexpr int kTempSlots = 64;
// Heap copies of the paths, made before they are published here: the signal
// handler only reads the pointers and calls unlink(2), both async-signal-safe.
std::atomic<char*> g_temp_paths[kTempSlots];
static_assert(std::atomic<char*>::is_always_lock_free, "the signal handler needs lock-free pointers");

const int kCleanupSignals[] = {SIGINT, SIGTERM, SIGHUP, SIGPIPE};

extern "C" void unlink_temps_and_reraise(int sig) {
  const int saved_errno = errno;
  for (auto& slot : g_temp_paths) {
    if (const char* p = slot.load()) ::unlink(p);
  }
  errno = saved_errno;
  // SA_RESETHAND has restored the default action and the signal is blocked
  // while this runs: it is delivered, and ends the process, on return.
  ::raise(sig);
}

void install_cleanup_handlers() {
  for (const int sig : kCleanupSignals) {
    struct sigaction old {};
    if (::sigaction(sig, nullptr, &old) != 0) continue;
    // An ignored signal cannot end the process; a handler of someone else's
    // (`rotkit bench` sets a stop flag and unwinds) cleans up by unwinding.
    if ((old.sa_flags & SA_SIGINFO) != 0 || old.sa_handler != SIG_DFL) continue;
    struct sigaction sa {};
    sa.sa_handler = unlink_temps_and_reraise;
    sigemptyset(&sa.sa_mask);
    for (const int other : kCleanupSignals) sigaddset(&sa.sa_mask, other);
    sa.sa_flags = SA_RESETHAND;
    ::sigaction(sig, &sa, nullptr);
  }
}

}  // namespace

int remember_temp_path(const std::string& path) {
  install_cleanup_handlers();
  char* copy = ::strdup(path.c_str());
  if (!copy) throw std::bad_alloc();
  for (int k = 0; k < kTempSlots; ++k) {
    char* expected = nullptr;
    if (g_temp_paths[k].compare_exchange_strong(expected, copy)) return k;
  }
  std::free(copy);
  throw std::runtime_error("more than 64 temporary files at once");
}

void forget_temp_path(int slot) {
  if (slot < 0 || slot >= kTempSlots) return;
  std::free(g_temp_paths[slot].exchange(nullptr));
}

SignalHold::SignalHold() {
  sigset_t set;
  sigemptyset(&set);
  for (const int sig : kCleanupSignals) sigaddset(&set, sig);
  ::pthread_sigmask(SIG_BLOCK, &set, &old_);
}

SignalHold::~SignalHold() { ::pthread_sigmask(SIG_SETMASK, &old_, nullptr); }

// ---- output -------------------------------------------------------------------

FdStreambuf::FdStreambuf(int fd) : fd_(fd) { setp(buffer_, buffer_ + sizeof buffer_); }

bool FdStreambuf::write_all(const char* p, std::size_t n) {
  while (n > 0) {
    const ssize_t written = ::write(fd_, p, n);
    if (written < 0) {
      if (errno == EINTR) continue;
      error_ = errno;
      return false;
    }
    p += written;
    n -= static_cast<std::size_t>(written);
  }
  return true;
}

bool FdStreambuf::drain() {
  const std::size_t n = static_cast<std::size_t>(pptr() - pbase());
  setp(buffer_, buffer_ + sizeof buffer_);
  if (error_ != 0) return false;  // after a failed write the rest is dropped
  return n == 0 || write_all(buffer_, n);
}

FdStreambuf::int_type FdStreambuf::overflow(int_type ch) {
  if (!drain()) return traits_type::eof();
  if (!traits_type::eq_int_type(ch, traits_type::eof())) {
    *pptr() = traits_type::to_char_type(ch);
    pbump(1);
  }
  return traits_type::not_eof(ch);
}

FdStreambuf& stdout_buffer() {
  // Never destroyed: std::cout is flushed at exit, after static destructors.
  static FdStreambuf* const buffer = new FdStreambuf(STDOUT_FILENO);
  return *buffer;
}

void check_stdout() {
  std::cout.flush();
  int error = 0;
  if (std::cout.rdbuf() == &stdout_buffer()) {
    if (!stdout_buffer().drain()) error = stdout_buffer().error();
  } else if (!std::cout) {
    error = EIO;
  }
  if (error == 0 && !std::cout) error = EIO;
  if (error != 0) throw OutputError(std::string("error writing to standard output: ") + std::strerror(error));
}

namespace {

std::string parent_dir(const std::string& path) {
  const auto slash = path.find_last_of('/');
  if (slash == std::string::npos) return ".";
  return slash == 0 ? "/" : path.substr(0, slash);
}

std::string base_name(const std::string& path) {
  const auto slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

// The descriptor N that /dev/stdout (1), /dev/stderr (2), /dev/fd/N,
// /proc/self/fd/N or /proc/PID/fd/N of this process names, -1 otherwise.
int named_descriptor(const std::string& path) {
  if (path == "/dev/stdout") return STDOUT_FILENO;
  if (path == "/dev/stderr") return STDERR_FILENO;
  const std::string own = "/proc/" + std::to_string(::getpid()) + "/fd/";
  for (const std::string& prefix : {std::string("/dev/fd/"), std::string("/proc/self/fd/"), own}) {
    const std::size_t n = prefix.size();
    if (path.compare(0, n, prefix) != 0 || path.size() == n || path.size() > n + 9) continue;
    int fd = 0;
    for (std::size_t i = n; i < path.size(); ++i) {
      if (path[i] < '0' || path[i] > '9') return -1;
      fd = fd * 10 + (path[i] - '0');
    }
    return fd;
  }
  return -1;
}

mode_t current_umask() {
  const mode_t mask = ::umask(0);
  ::umask(mask);
  return mask;
}

}  // namespace

void AtomicOutput::fail(int error) const {
  std::string reason = std::strerror(error);
  if (error == ENOENT || error == ENOTDIR) {
    // Name the folder that is missing (or is no folder), the first one up
    // the path that does not exist: "out/run1/mean.json: cannot write: No
    // such file or directory (the folder out does not exist)".
    const std::string& file = target_.empty() ? path_ : target_;
    std::string folder = parent_dir(file), missing;
    struct stat st {};
    while (folder != "." && folder != "/" && ::stat(folder.c_str(), &st) != 0 && errno == ENOENT) {
      missing = folder;
      folder = parent_dir(folder);
    }
    if (!missing.empty()) {
      reason += " (the folder " + cli_printable(missing) + " does not exist)";
    } else if (::stat(parent_dir(file).c_str(), &st) == 0 && !S_ISDIR(st.st_mode)) {
      reason += " (" + cli_printable(parent_dir(file)) + " is not a folder)";
    }
  }
  throw OutputError(cli_printable(path_) + ": cannot write: " + reason);
}

AtomicOutput::AtomicOutput(const std::string& path) : path_(path) {
  if (path_.empty() || path_ == "-") {
    stream_ = &std::cout;
    return;
  }
  if (path_.back() == '/') fail(EISDIR);
  // Follow symbolic links to the file they name (as the shell's `>` does), so
  // that the link stays a link and its target gets the new contents.
  target_ = path_;
  for (int hops = 0;; ++hops) {
    // /dev/stdout, /dev/fd/N, /proc/self/fd/N (or a link to one) name an open
    // file of this process: write into that very file description (its
    // offset, its O_APPEND), as the shell's >&N does. Following the link
    // would reach "pipe:[...]", or replace the file the shell opened.
    const int open_fd = named_descriptor(target_);
    if (open_fd >= 0) {
      const int flags = ::fcntl(open_fd, F_GETFL);
      if (flags < 0 || (flags & O_ACCMODE) == O_RDONLY) fail(EBADF);  // not open, or not for writing
      fd_ = ::fcntl(open_fd, F_DUPFD_CLOEXEC, 3);
      if (fd_ < 0) fail(errno);
      break;
    }
    struct stat link {};
    if (::lstat(target_.c_str(), &link) != 0) {
      if (errno == ENOENT) break;  // a new file (or a dangling link's target)
      fail(errno);
    }
    if (!S_ISLNK(link.st_mode)) break;
    if (hops >= 40) fail(ELOOP);  // as the kernel's MAXSYMLINKS
    // /proc's links are "magic": their text ("pipe:[123]", "/x (deleted)") is
    // no path; only open(2) of the name itself reaches the file.
    if (target_.compare(0, 6, "/proc/") == 0) {
      struct stat st {};
      if (::stat(path_.c_str(), &st) != 0) fail(errno);
      if (S_ISDIR(st.st_mode)) fail(EISDIR);
      fd_ = ::open(path_.c_str(), O_WRONLY | O_NOCTTY | O_CLOEXEC | (S_ISREG(st.st_mode) ? O_TRUNC : 0));
      if (fd_ < 0) fail(errno);
      buffer_ = std::make_unique<FdStreambuf>(fd_);
      file_stream_ = std::make_unique<std::ostream>(buffer_.get());
      stream_ = file_stream_.get();
      return;
    }
    std::string text(static_cast<std::size_t>(link.st_size > 0 ? link.st_size : 255) + 1, '\0');
    const ssize_t n = ::readlink(target_.c_str(), &text[0], text.size());
    if (n < 0) fail(errno);
    text.resize(static_cast<std::size_t>(n));
    target_ = !text.empty() && text[0] == '/' ? text : parent_dir(target_) + "/" + text;
  }
  struct stat st {};
  const bool exists = fd_ >= 0 || ::stat(target_.c_str(), &st) == 0;
  if (!exists && errno != ENOENT) fail(errno);
  if (fd_ >= 0) {
    // an open descriptor of ours (above)
  } else if (exists && S_ISDIR(st.st_mode)) {
    fail(EISDIR);
  } else if (exists && !S_ISREG(st.st_mode)) {
    // A FIFO, a device (/dev/null, /dev/stdout's tty) or a socket: write into
    // it; renaming a file over it would replace the node itself.
    fd_ = ::open(target_.c_str(), O_WRONLY | O_NOCTTY | O_CLOEXEC);
    if (fd_ < 0) fail(errno);
  } else {
    // As the shell's `>`: a file one may not write is not replaced either.
    if (exists && ::access(target_.c_str(), W_OK) != 0) fail(errno);
    target_existed_ = exists;
    // The temporary file lives in the target's folder: rename(2) is atomic
    // only within one file system. Its name stays under NAME_MAX.
    std::string name = base_name(target_);
    if (name.size() > 200) name.resize(200);
    std::string templ = parent_dir(target_) + "/." + name + ".tmp-XXXXXX";
    // The destructor does not run for a throwing constructor: remove the
    // temporary file here before any later throw.
    const auto abandon = [&](int error) {
      ::close(fd_);
      fd_ = -1;
      ::unlink(temp_path_.c_str());
      forget_temp_path(temp_slot_);
      temp_slot_ = -1;
      fail(error);
    };
    {
      const SignalHold hold;  // no window between creating and registering it
      fd_ = ::mkostemp(&templ[0], O_CLOEXEC);
      if (fd_ < 0) fail(errno);
      temp_path_ = templ;
      try {
        temp_slot_ = remember_temp_path(temp_path_);
      } catch (const std::exception&) {
        abandon(EMFILE);
      }
    }
    // mkstemp makes 0600: give the file the mode (and owner) the target has,
    // or that a new file would get from the umask.
    const mode_t mode = exists ? (st.st_mode & 07777) : (0666 & ~current_umask());
    if (::fchmod(fd_, mode) != 0) abandon(errno);
    if (exists && (st.st_uid != ::geteuid() || st.st_gid != ::getegid())) {
      // Only root may give a file away; others keep at least the group when
      // they belong to it (chown(2)). Failing that the file becomes ours, as
      // with any editor that saves by rename.
      if (::fchown(fd_, st.st_uid, st.st_gid) != 0) (void)!::fchown(fd_, static_cast<uid_t>(-1), st.st_gid);
    }
  }
  buffer_ = std::make_unique<FdStreambuf>(fd_);
  file_stream_ = std::make_unique<std::ostream>(buffer_.get());
  stream_ = file_stream_.get();
}

AtomicOutput::~AtomicOutput() {
  if (fd_ >= 0) ::close(fd_);
  if (!temp_path_.empty() && !committed_) ::unlink(temp_path_.c_str());
  forget_temp_path(temp_slot_);
}

void AtomicOutput::finish() {
  if (finished_) return;
  finished_ = true;
  if (!buffer_) {
    check_stdout();
    return;
  }
  file_stream_->flush();
  if (!buffer_->drain()) fail(buffer_->error());
  // The data must be on disk before the name points at it (else a crash
  // after the rename can leave an empty file under the target's name).
  if (!temp_path_.empty() && ::fsync(fd_) != 0) fail(errno);
  const int fd = fd_;
  fd_ = -1;
  if (::close(fd) != 0 && errno != EINTR) fail(errno);
}

void AtomicOutput::publish() {
  finish();
  if (committed_) return;
  if (!temp_path_.empty() && ::rename(temp_path_.c_str(), target_.c_str()) != 0) fail(errno);
  committed_ = true;
  forget_temp_path(temp_slot_);
  temp_slot_ = -1;
}

void AtomicOutput::commit() {
  finish();
  publish();
}

AtomicOutput& OutputSet::add(const std::string& path) {
  auto output = std::make_unique<AtomicOutput>(path);
  // Two outputs onto one file (FILE a link to FILE.truth): the second rename
  // would silently drop the first. The same folder (device, inode) and name.
  if (output->replaces_file()) {
    struct stat folder {};
    if (::stat(parent_dir(output->target()).c_str(), &folder) == 0) {
      for (const auto& other : outputs_) {
        struct stat other_folder {};
        if (other->replaces_file() && base_name(other->target()) == base_name(output->target()) &&
            ::stat(parent_dir(other->target()).c_str(), &other_folder) == 0 && other_folder.st_dev == folder.st_dev &&
            other_folder.st_ino == folder.st_ino) {
          throw OutputError(cli_printable(path) + ": cannot write: it is the same file as another output (" +
                            cli_printable(other->target()) + ")");
        }
      }
    }
  }
  outputs_.push_back(std::move(output));
  return *outputs_.back();
}

void OutputSet::commit() {
  // Every write error shows here, before any target is touched.
  for (auto& output : outputs_) output->finish();
  const SignalHold hold;  // all renames or, on a signal, all of them first
  struct Published {
    AtomicOutput* output;
    std::string backup;  // a hard link to the file it replaced, "" when none
  };
  std::vector<Published> published;
  try {
    for (auto& output : outputs_) {
      std::string backup;
      if (output->replaces_file() && output->target_existed()) {
        backup = output->temp_path() + ".old";
        if (::link(output->target().c_str(), backup.c_str()) != 0) backup.clear();
      }
      try {
        output->publish();
      } catch (...) {
        if (!backup.empty()) ::unlink(backup.c_str());
        throw;
      }
      published.push_back({output.get(), backup});
    }
  } catch (...) {
    // Put back what the renames so far replaced, newest first.
    for (auto it = published.rbegin(); it != published.rend(); ++it) {
      if (!it->backup.empty()) {
        ::rename(it->backup.c_str(), it->output->target().c_str());
      } else if (it->output->replaces_file() && !it->output->target_existed()) {
        ::unlink(it->output->target().c_str());
      }
    }
    throw;
  }
  for (const auto& p : published) {
    if (!p.backup.empty()) ::unlink(p.backup.c_str());
  }
}

std::string format_double(double v) {
  if (std::isfinite(v)) {
    char buf[32];
    // Shortest round trip (std::to_chars, no precision): 0.1 prints 0.1 and
    // reads back as the same double; -0 prints 0.
    const auto r = std::to_chars(buf, buf + sizeof buf, v == 0.0 ? 0.0 : v);
    return std::string(buf, r.ptr);
  }
  return std::isnan(v) ? "nan" : (v > 0 ? "inf" : "-inf");
}

std::string json_escape(const std::string& s) { return json_string_literal(s); }

std::string json_number(double v) { return std::isfinite(v) ? format_double(v) : "null"; }

JsonObject& JsonObject::add(const std::string& key, double v) {
  fields_.emplace_back(key, json_number(v));
  return *this;
}
JsonObject& JsonObject::add(const std::string& key, long long v) {
  fields_.emplace_back(key, std::to_string(v));
  return *this;
}
JsonObject& JsonObject::add(const std::string& key, bool v) {
  fields_.emplace_back(key, v ? "true" : "false");
  return *this;
}
JsonObject& JsonObject::add(const std::string& key, const std::string& v) {
  fields_.emplace_back(key, json_escape(v));
  return *this;
}
JsonObject& JsonObject::add_null(const std::string& key) {
  fields_.emplace_back(key, "null");
  return *this;
}
JsonObject& JsonObject::add(const std::string& key, const std::vector<double>& v) {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + json_number(v[i]);
  fields_.emplace_back(key, s + "]");
  return *this;
}
JsonObject& JsonObject::add(const std::string& key, const std::vector<long long>& v) {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + std::to_string(v[i]);
  fields_.emplace_back(key, s + "]");
  return *this;
}
JsonObject& JsonObject::add(const std::string& key, const Eigen::MatrixXd& m) {
  std::string s = "[";
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    s += r ? ", [" : "[";
    for (Eigen::Index c = 0; c < m.cols(); ++c) s += (c ? ", " : "") + json_number(m(r, c));
    s += "]";
  }
  fields_.emplace_back(key, s + "]");
  return *this;
}
JsonObject& JsonObject::add_raw(const std::string& key, const std::string& json) {
  fields_.emplace_back(key, json);
  return *this;
}
std::string JsonObject::str() const {
  std::string s = "{";
  for (std::size_t i = 0; i < fields_.size(); ++i) {
    s += (i ? ", " : "") + json_escape(fields_[i].first) + ": " + fields_[i].second;
  }
  return s + "}";
}

std::string executable_directory() {
  char buf[4096];
  const ssize_t n = ::readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n <= 0) return "";
  const std::string exe(buf, static_cast<std::size_t>(n));
  return exe.substr(0, exe.find_last_of('/'));
}

}  // namespace cli
}  // namespace rotkit
