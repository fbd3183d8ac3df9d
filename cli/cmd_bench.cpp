// rotkit bench accuracy|scorecard|speed|graph|registration: runs the benchmark harness, the
// separate program rotkit-bench (bench/accuracy/tool/main.cpp), with the same
// arguments. rotkit links none of the harness and carries no source-tree
// path: the harness is found at $ROTKIT_BENCH, else next to this executable
// (an install with the "bench" component), else in <build>/bench (this being
// <build>/cli/rotkit).
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <string>
#include <vector>

#include "cli_common.h"
#include "commands.h"
#include "rotkit/core/error.h"

namespace rotkit {
namespace cli {

namespace {

bool is_executable_file(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode) && ::access(path.c_str(), X_OK) == 0;
}

// The places searched, in order.
std::vector<std::string> harness_candidates() {
  if (const char* env = std::getenv("ROTKIT_BENCH"); env && *env) return {env};
  const std::string dir = executable_directory();
  if (dir.empty()) return {};
  return {dir + "/rotkit-bench", dir + "/../bench/rotkit-bench"};
}

// `rotkit bench registration`: the point-cloud registration benchmark is a
// program of its own (bench/registration: rotkit beside PCL and Open3D when
// installed), so that rotkit-bench links neither peer. Found as the harness.
int run_registration_bench(int argc, char** argv) {
  std::vector<std::string> candidates;
  if (const char* env = std::getenv("ROTKIT_BENCH_REGISTRATION"); env && *env) {
    candidates = {env};
  } else if (const std::string dir = executable_directory(); !dir.empty()) {
    candidates = {dir + "/rotkit_bench_registration", dir + "/../bench/rotkit_bench_registration"};
  }
  for (const std::string& program : candidates) {
    if (!is_executable_file(program)) continue;
    std::cout.flush();
    std::vector<char*> args{const_cast<char*>("rotkit bench registration")};
    for (int i = 0; i < argc; ++i) args.push_back(argv[i]);
    args.push_back(nullptr);
    ::execv(program.c_str(), args.data());
    throw InvalidInput("rotkit bench registration: cannot run " + cli_printable(program) + ": " + std::strerror(errno));
  }
  throw InvalidInput(
      "rotkit bench registration: the program rotkit_bench_registration is not here; it is built in a rotkit build "
      "tree (`cmake --build build --target rotkit_bench_registration`, then run build/cli/rotkit bench "
      "registration), or set ROTKIT_BENCH_REGISTRATION to its path.");
}

}  // namespace

int run_bench(int argc, char** argv) {
  if (argc >= 1 && std::string(argv[0]) == "registration") return run_registration_bench(argc - 1, argv + 1);
  const std::vector<std::string> candidates = harness_candidates();
  std::string harness;
  for (const std::string& c : candidates) {
    if (is_executable_file(c)) {
      harness = c;
      break;
    }
  }
  if (harness.empty()) {
    std::string looked;
    for (const std::string& c : candidates) looked += (looked.empty() ? "" : ", ") + cli_printable(c);
    throw InvalidInput(
        "rotkit bench: the benchmark harness rotkit-bench is not here (looked for " +
        (looked.empty() ? std::string("it next to this program") : looked) +
        "). It is built in a rotkit build tree (`cmake --build build --target rotkit-bench`, then run "
        "build/cli/rotkit bench) and installed beside rotkit only on request (`cmake --install build --component "
        "bench`); or set ROTKIT_BENCH to the program's path.");
  }
  std::cout.flush();
  // argv[0] "rotkit bench": the harness names itself so in its messages.
  std::vector<char*> args{const_cast<char*>("rotkit bench")};
  for (int i = 0; i < argc; ++i) args.push_back(argv[i]);
  args.push_back(nullptr);
  ::execv(harness.c_str(), args.data());
  throw InvalidInput("rotkit bench: cannot run " + cli_printable(harness) + ": " + std::strerror(errno));
}

}  // namespace cli
}  // namespace rotkit
