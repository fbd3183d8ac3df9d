#include "rotkit/bench/report.h"
#include "rotkit/core/error.h"

#include <dirent.h>
#include <sys/stat.h>
#include <sys/utsname.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>
#include <system_error>
#include <thread>

#include <csignal>

namespace rotkit {
namespace bench {

std::string fmt(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

namespace {

// Significant-digit formatting for tables: 3 digits, no exponent for
// ordinary magnitudes.
std::string cell_number(double v) {
  if (!std::isfinite(v)) return "-";
  const double a = std::abs(v);
  if (a != 0 && (a < 1e-3 || a >= 1e6)) return fmt("%.2e", v);
  if (a >= 100) return fmt("%.0f", v);
  if (a >= 10) return fmt("%.1f", v);
  if (a >= 1) return fmt("%.2f", v);
  return fmt("%.3g", v);
}

std::string axis_label(const std::string& sweep) {
  if (sweep == "noise") return "sigma (deg)";
  if (sweep == "n") return "N";
  return "outlier fraction";
}

double axis_value(const Record& r, const std::string& sweep) {
  if (sweep == "noise") return r.sigma_deg;
  if (sweep == "n") return static_cast<double>(r.n);
  return r.outlier_fraction;
}

std::string axis_text(double v, const std::string& sweep) {
  if (sweep == "n") {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.0f", v);
    return buf;
  }
  return fmt("%g", v);
}

[[noreturn]] void throw_cannot_write(const std::string& path, int error) {
  throw std::system_error(error, std::generic_category(), path + ": cannot write");
}

std::string read_first(const std::string& cmd) {
  std::string out;
  if (FILE* p = ::popen(cmd.c_str(), "r")) {
    char buf[256];
    while (std::fgets(buf, sizeof buf, p)) out += buf;
    ::pclose(p);
  }
  while (!out.empty() && (out.back() == '\n' || out.back() == ' ')) out.pop_back();
  return out;
}

}  // namespace

std::string json_number(double v) {
  if (!std::isfinite(v)) return "null";
  return fmt("%.10g", v);
}
std::string json_number(const std::optional<double>& v) { return v ? json_number(*v) : "null"; }

std::string json_string(const std::string& s) { return rotkit::json_string_literal(s); }

std::string record_json(const Record& r) {
  std::ostringstream o;
  o << "{\"task\": " << json_string(to_string(r.task)) << ", \"sweep\": " << json_string(r.sweep)
    << ", \"method\": " << json_string(r.method) << ", \"peer\": " << (r.peer ? "true" : "false")
    << ", \"peer_of\": " << (r.peer ? json_string(r.peer_of) : "null") << ", \"noise\": " << json_string(to_string(r.noise))
    << ", \"sigma_deg\": " << json_number(r.sigma_deg) << ", \"noise_sigma\": " << json_number(r.noise_sigma)
    << ", \"n\": " << r.n << ", \"outlier_fraction\": " << json_number(r.outlier_fraction)
    << ", \"trials\": " << r.trials << ", \"failures\": " << r.failures
    << ", \"rms_error_deg\": " << json_number(r.rms_error_deg) << ", \"mean_error_deg\": " << json_number(r.mean_error_deg)
    << ", \"median_error_deg\": " << json_number(r.median_error_deg)
    << ", \"p95_error_deg\": " << json_number(r.p95_error_deg) << ", \"max_error_deg\": " << json_number(r.max_error_deg)
    << ", \"limit_deg\": " << json_number(r.limit_deg) << ", \"ratio\": " << json_number(r.ratio)
    << ", \"seconds_per_solve\": " << json_number(r.seconds_per_solve)
    << ", \"seconds_rotation_only\": " << json_number(r.seconds_rotation_only) << "}";
  return o.str();
}

std::string records_json(const std::vector<Record>& records) {
  std::string out = "[\n";
  for (std::size_t i = 0; i < records.size(); ++i) {
    out += "  " + record_json(records[i]) + (i + 1 < records.size() ? ",\n" : "\n");
  }
  return out + "]\n";
}

std::string records_csv(const std::vector<Record>& records) {
  std::ostringstream o;
  o << "task,sweep,method,peer,peer_of,noise,sigma_deg,noise_sigma,n,outlier_fraction,trials,failures,"
       "rms_error_deg,mean_error_deg,median_error_deg,p95_error_deg,max_error_deg,limit_deg,ratio,seconds_per_solve,"
       "seconds_rotation_only\n";
  auto num = [](double v) { return std::isfinite(v) ? fmt("%.10g", v) : std::string(); };
  auto opt = [&](const std::optional<double>& v) { return v ? num(*v) : std::string(); };
  for (const Record& r : records) {
    o << to_string(r.task) << ',' << r.sweep << ',' << r.method << ',' << (r.peer ? 1 : 0) << ',' << r.peer_of << ','
      << to_string(r.noise) << ',' << num(r.sigma_deg) << ',' << num(r.noise_sigma) << ',' << r.n << ','
      << num(r.outlier_fraction) << ',' << r.trials << ',' << r.failures << ',' << num(r.rms_error_deg) << ','
      << num(r.mean_error_deg) << ',' << num(r.median_error_deg) << ',' << num(r.p95_error_deg) << ','
      << num(r.max_error_deg) << ',' << opt(r.limit_deg) << ',' << opt(r.ratio) << ',' << num(r.seconds_per_solve)
      << ',' << num(r.seconds_rotation_only) << '\n';
  }
  return o.str();
}

MachineInfo machine_info() {
  MachineInfo m;
  const std::time_t now = std::time(nullptr);
  char buf[64];
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M UTC", std::gmtime(&now));
  m.date_utc = buf;
  std::ifstream cpuinfo("/proc/cpuinfo");
  std::string line;
  while (std::getline(cpuinfo, line)) {
    if (line.rfind("model name", 0) == 0) {
      const auto colon = line.find(':');
      if (colon != std::string::npos) m.cpu_model = line.substr(colon + 2);
      break;
    }
  }
  if (m.cpu_model.empty()) m.cpu_model = "unknown";
  const long n = ::sysconf(_SC_NPROCESSORS_ONLN);
  m.cpus = n > 0 ? static_cast<int>(n) : static_cast<int>(std::thread::hardware_concurrency());
  const std::string nproc = read_first("nproc 2>/dev/null");
  if (!nproc.empty()) m.cpus = std::atoi(nproc.c_str());
  struct utsname u {};
  if (::uname(&u) == 0) m.kernel = std::string(u.sysname) + " " + u.release + " " + u.machine;
#if defined(__clang__)
  m.compiler = std::string("clang ") + __clang_version__;
#elif defined(__GNUC__)
  m.compiler = std::string("gcc ") + __VERSION__;
#endif
  return m;
}

std::string machine_markdown(const MachineInfo& m) {
  return "Generated " + m.date_utc + " on " + m.cpu_model + " (" + std::to_string(m.cpus) + " logical CPUs, `nproc`), " +
         m.kernel + ", " + m.compiler + ", Release build, single-threaded.\n";
}

std::string machine_json(const MachineInfo& m) {
  return "{\"date_utc\": " + json_string(m.date_utc) + ", \"cpu_model\": " + json_string(m.cpu_model) +
         ", \"cpus\": " + std::to_string(m.cpus) + ", \"kernel\": " + json_string(m.kernel) +
         ", \"compiler\": " + json_string(m.compiler) + "}";
}

std::string sweep_table(const std::vector<Record>& records, Task task, const std::string& sweep, NoiseKind noise,
                        const std::string& value) {
  std::vector<const Record*> rows;
  std::set<double> axis;
  std::vector<std::string> methods;
  for (const Record& r : records) {
    if (r.task != task || r.sweep != sweep || r.noise != noise) continue;
    rows.push_back(&r);
    axis.insert(axis_value(r, sweep));
    if (std::find(methods.begin(), methods.end(), r.method) == methods.end()) methods.push_back(r.method);
  }
  if (rows.empty()) return "";
  std::map<std::pair<std::string, double>, const Record*> at;
  std::map<double, std::optional<double>> limit;
  for (const Record* r : rows) {
    at[{r->method, axis_value(*r, sweep)}] = r;
    if (r->limit_deg && !limit[axis_value(*r, sweep)]) limit[axis_value(*r, sweep)] = r->limit_deg;
  }
  std::ostringstream o;
  o << "| method \\ " << axis_label(sweep) << " |";
  for (double a : axis) o << ' ' << axis_text(a, sweep) << " |";
  o << "\n|---|";
  for (std::size_t i = 0; i < axis.size(); ++i) o << "---:|";
  o << '\n';
  const bool seconds = value == "seconds" || value == "seconds_rotation_only";
  auto value_of = [&](const Record& r) -> double {
    if (value == "ratio") return r.ratio ? *r.ratio : std::nan("");
    if (value == "median") return r.median_error_deg;
    if (value == "p95") return r.p95_error_deg;
    if (value == "seconds") return r.seconds_per_solve;
    if (value == "seconds_rotation_only") return r.seconds_rotation_only;
    return r.rms_error_deg;
  };
  // The trials of each column: those of rotkit's methods (every method of a
  // cell sees the same problems); a row with another count says so in its cells.
  std::map<double, int> trials;
  for (const Record* r : rows) {
    if (!r->peer) trials[axis_value(*r, sweep)] = std::max(trials[axis_value(*r, sweep)], r->trials + r->failures);
  }
  bool any_limit = false;
  for (const auto& kv : limit) any_limit = any_limit || kv.second.has_value();
  if (value == "rms") {
    o << "| *trials* |";
    for (double a : axis) o << ' ' << (trials.count(a) ? "*" + std::to_string(trials[a]) + "*" : "-") << " |";
    o << '\n';
  }
  if (any_limit && value != "ratio" && !seconds) {
    o << "| *limit* |";
    for (double a : axis) o << ' ' << (limit[a] ? "*" + cell_number(*limit[a]) + "*" : "-") << " |";
    o << '\n';
  }
  int method_rows = 0;
  for (const std::string& m : methods) {
    std::ostringstream row;
    bool any_value = false;
    row << "| " << m << " |";
    for (double a : axis) {
      const auto it = at.find({m, a});
      if (it == at.end()) {
        row << " |";
        continue;
      }
      const Record& r = *it->second;
      const double v = value_of(r);
      any_value = any_value || std::isfinite(v);
      std::string text = seconds ? (std::isfinite(v) ? fmt("%.3g", v) : "-") : cell_number(v);
      if (r.failures > 0) text += " (" + std::to_string(r.failures) + " failed)";
      const int all = r.trials + r.failures;
      if (!seconds && trials.count(a) && all != trials[a]) text += " (" + std::to_string(all) + " trials)";
      row << ' ' << text << " |";
    }
    // A time table leaves out the methods it has no figure for (e.g. the fits
    // in a rotation-only table).
    if (seconds && !any_value) continue;
    o << row.str() << '\n';
    ++method_rows;
  }
  return method_rows > 0 ? o.str() : std::string();
}

std::string breakdown_table(const std::vector<Breakdown>& breakdowns) {
  if (breakdowns.empty()) return "";
  std::ostringstream o;
  o << "| task | method | breakdown point |\n|---|---|---:|\n";
  for (const Breakdown& b : breakdowns) {
    o << "| " << to_string(b.task) << " | " << b.method << " | "
      << (b.fraction ? fmt("%g", *b.fraction) : "> " + fmt("%g", b.largest_swept)) << " |\n";
  }
  return o.str();
}

// ---- files -------------------------------------------------------------------

std::vector<std::string> make_dirs(const std::string& path) {
  std::vector<std::string> created;
  std::string partial;
  std::stringstream ss(path);
  std::string part;
  if (!path.empty() && path[0] == '/') partial = "/";
  int error = 0;
  while (std::getline(ss, part, '/')) {
    if (part.empty()) continue;
    partial += part + "/";
    if (::mkdir(partial.c_str(), 0777) == 0) {  // the umask decides, as for mkdir(1)
      created.push_back(partial);
    } else if (errno != EEXIST) {
      error = errno;
      break;
    }
  }
  struct stat st {};
  if (error == 0 && ::stat(path.c_str(), &st) != 0) error = errno;
  if (error == 0 && !S_ISDIR(st.st_mode)) error = ENOTDIR;
  if (error != 0) {
    remove_created_dirs(created);
    throw_cannot_write(path, error);
  }
  return created;
}

void remove_created_dirs(const std::vector<std::string>& created) {
  for (auto it = created.rbegin(); it != created.rend(); ++it) ::rmdir(it->c_str());
}

int run_shell(const std::string& command, const std::atomic<bool>* stop) {
  const pid_t pid = ::fork();
  if (pid < 0) return -1;
  if (pid == 0) {
    ::execl("/bin/sh", "sh", "-c", command.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  int status = 0;
  for (;;) {
    const pid_t r = ::waitpid(pid, &status, WNOHANG);
    if (r == pid) return status;
    if (r < 0 && errno != EINTR) return -1;
    if (stop && stop->load()) {
      ::kill(pid, SIGTERM);
      ::waitpid(pid, &status, 0);
      return -1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

std::string read_text_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

bool file_exists(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0;
}

void remove_tree(const std::string& path) {
  if (DIR* d = ::opendir(path.c_str())) {
    while (const dirent* e = ::readdir(d)) {
      const std::string name = e->d_name;
      if (name == "." || name == "..") continue;
      const std::string child = path + "/" + name;
      struct stat st {};
      if (::lstat(child.c_str(), &st) == 0 && S_ISDIR(st.st_mode)) {
        remove_tree(child);
      } else {
        std::remove(child.c_str());
      }
    }
    ::closedir(d);
  }
  ::rmdir(path.c_str());
}

StagingDir::StagingDir(const std::string& out_dir) : out_dir_(out_dir) {
  created_dirs_ = make_dirs(out_dir_);
  path_ = out_dir_ + "/.staging-" + std::to_string(::getpid());
  remove_tree(path_);
  if (::mkdir(path_.c_str(), 0755) != 0) {
    const int error = errno;
    remove_created_dirs(created_dirs_);
    throw_cannot_write(out_dir_, error);
  }
}

StagingDir::~StagingDir() {
  if (committed_) return;
  remove_tree(path_);
  // A run that made the report folder and then failed or was interrupted
  // leaves no empty folder behind (rmdir removes only empty ones).
  remove_created_dirs(created_dirs_);
}

void StagingDir::write(const std::string& name, const std::string& text) const {
  std::FILE* f = std::fopen(file(name).c_str(), "wb");
  if (!f) throw_cannot_write(file(name), errno);
  const bool written = std::fwrite(text.data(), 1, text.size(), f) == text.size();
  const int write_error = errno;
  if (std::fclose(f) != 0 || !written) throw_cannot_write(file(name), written ? errno : write_error);
}

void StagingDir::commit() {
  std::vector<std::string> names;
  if (DIR* d = ::opendir(path_.c_str())) {
    while (const dirent* e = ::readdir(d)) {
      const std::string name = e->d_name;
      if (name != "." && name != "..") names.push_back(name);
    }
    ::closedir(d);
  }
  // The report last: whoever sees it sees everything it links to.
  std::sort(names.begin(), names.end(), [](const std::string& a, const std::string& b) {
    const bool ra = a == "report.md", rb = b == "report.md";
    return ra != rb ? rb : a < b;
  });
  for (const std::string& name : names) {
    if (std::rename(file(name).c_str(), (out_dir_ + "/" + name).c_str()) != 0) throw_cannot_write(out_dir_ + "/" + name, errno);
  }
  remove_tree(path_);
  committed_ = true;
}

std::string assemble_report(const std::string& out_dir, const std::string& scorecard_path) {
  // The scorecard link: the one given where it exists, else one written into
  // this folder (`rotkit bench scorecard` with its default folder), else none.
  std::string scorecard;
  if (!scorecard_path.empty() && file_exists(out_dir + "/" + scorecard_path)) {
    scorecard = scorecard_path;
  } else if (file_exists(out_dir + "/scorecard.md")) {
    scorecard = "scorecard.md";
  }
  std::ostringstream o;
  o << "# rotkit benchmarks\n\n"
       "Generated by `rotkit bench accuracy`, `rotkit bench speed` and `rotkit bench scorecard` "
       "(each section states when and where it ran); do not edit by hand.\n\n"
       "Sections: " +
           std::string(file_exists(out_dir + "/summary.md") ? "[summary](#summary) · " : "") +
           "[accuracy](#accuracy) · [real data](#real-data) · [speed](#speed)" +
           (scorecard.empty() ? "" : " · [representation scorecard](" + scorecard + ")") +
           (file_exists(out_dir + "/graph.md") ? " · [multiple rotation averaging](graph.md) (`rotkit bench graph`)"
                                               : "") +
           (file_exists(out_dir + "/registration.md")
                ? " · [point-cloud registration](registration.md) (`rotkit bench registration`)"
                : "") +
           "\n\n";
  bool any = false;
  for (const char* section : {"summary.md", "accuracy.md", "real_data.md", "speed.md"}) {
    const std::string path = out_dir + "/" + section;
    if (!file_exists(path)) continue;
    o << read_text_file(path) << "\n";
    any = true;
  }
  if (!any) o << "No section has been generated yet.\n";
  const std::string target = out_dir + "/report.md";
  const std::string temp = target + ".tmp-" + std::to_string(::getpid());
  {
    std::ofstream out(temp, std::ios::binary | std::ios::trunc);
    out << o.str();
    out.flush();
    if (!out) {
      const int error = errno != 0 ? errno : EIO;
      std::remove(temp.c_str());
      throw_cannot_write(target, error);
    }
  }
  if (std::rename(temp.c_str(), target.c_str()) != 0) {
    const int error = errno;
    std::remove(temp.c_str());
    throw_cannot_write(target, error);
  }
  return target;
}

}  // namespace bench
}  // namespace rotkit
