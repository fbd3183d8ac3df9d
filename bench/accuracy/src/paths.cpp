#include "rotkit/bench/paths.h"

#include <limits.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>

namespace rotkit {
namespace bench {

namespace {

bool is_file(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

std::string parent_of(const std::string& path) {
  const auto slash = path.find_last_of('/');
  if (slash == std::string::npos) return "";
  return slash == 0 ? "/" : path.substr(0, slash);
}

std::string env_or_empty(const char* name) {
  const char* value = std::getenv(name);
  return value ? value : "";
}

}  // namespace

PathEnvironment PathEnvironment::from_environment() {
  return {env_or_empty("ROTKIT_SOURCE_DIR"), env_or_empty("ROTKIT_SHARED_DATA_DIR")};
}

bool is_checkout(const std::string& dir) { return !dir.empty() && is_file(dir + "/scripts/bench_scipy_peer.py"); }

std::string HarnessPaths::scripts_dir() const { return checkout.empty() ? "" : checkout + "/scripts"; }

std::string HarnessPaths::full_broad_file() const {
  return shared_data + "/broad/05_undisturbed_slow_rotation_with_breaks_B.csv.gz";
}

std::string HarnessPaths::broad_file() const {
  const std::string shared = full_broad_file();
  if (is_file(shared)) return shared;
  if (!checkout.empty()) {
    const std::string sample = checkout + "/data/samples/broad_trial05_excerpt.csv";
    if (is_file(sample)) return sample;
  }
  return shared;  // absent: the run skips BROAD with a message naming it
}

std::string HarnessPaths::trajectory_dir() const { return shared_data + "/trajectories"; }

HarnessPaths locate_harness_paths(const std::string& cwd, const std::string& executable, const PathEnvironment& env) {
  HarnessPaths paths;
  paths.executable_dir = parent_of(executable);
  if (!env.source_dir.empty()) {
    paths.checkout = env.source_dir;
  } else if (is_checkout(cwd)) {
    paths.checkout = cwd;
  } else {
    for (std::string dir = paths.executable_dir; !dir.empty(); dir = parent_of(dir)) {
      if (is_checkout(dir)) {
        paths.checkout = dir;
        break;
      }
      if (dir == "/") break;
    }
  }
  if (!env.shared_data_dir.empty()) {
    paths.shared_data = env.shared_data_dir;
  } else {
    paths.shared_data = (paths.checkout.empty() ? std::string("..") : paths.checkout + "/..") + "/shared/data";
  }
  return paths;
}

HarnessPaths harness_paths() {
  char buf[PATH_MAX];
  std::string cwd = ::getcwd(buf, sizeof buf) ? buf : ".";
  std::string executable;
  const ssize_t n = ::readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n > 0) executable.assign(buf, static_cast<std::size_t>(n));
  return locate_harness_paths(cwd, executable, PathEnvironment::from_environment());
}

}  // namespace bench
}  // namespace rotkit
