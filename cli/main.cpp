// rotkit: the command-line tool. `rotkit help SUBCOMMAND` (= `rotkit SUBCOMMAND --help`)
// for each, `rotkit --version` for the version.
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <exception>
#include <new>
#include <iostream>
#include <string>
#include <vector>

#include "cli_common.h"
#include "commands.h"
#include "rotkit/core/error.h"

namespace {

struct Subcommand {
  const char* name;
  const char* summary;
  int (*run)(int, char**);
};

// One line per subcommand.
const Subcommand kSubcommands[] = {
    {"still-segments", "the main job: average every still segment of an IMU recording, compare the IMU attitude",
     rotkit::cli::run_still_segments},
    {"average", "average many readings of one rotation (chordal, quat-eigen, karcher, l1, robust)",
     rotkit::cli::run_average},
    {"average-graph", "multiple rotation averaging: every view's rotation from a graph of relative rotations",
     rotkit::cli::run_average_graph},
    {"fit", "fit the rotation (+ t, scale) mapping source points/directions to targets", rotkit::cli::run_fit},
    {"register", "register two point clouds without correspondences (ICP, generalized ICP, global)",
     rotkit::cli::run_register},
    {"convert", "convert rotations between representations and file formats", rotkit::cli::run_convert},
    {"interpolate", "interpolate keyframe rotations (slerp, nlerp, squad, spline)", rotkit::cli::run_interpolate},
    {"generate", "synthetic data with ground truth (orientations, points, vectors, graph)", rotkit::cli::run_generate},
    {"evaluate", "an estimated trajectory against ground truth: APE, RPE, KITTI drift (the evo workflow)",
     rotkit::cli::run_evaluate},
    {"bench", "accuracy and speed benchmarks, the measured scorecard, graph averaging (generated report)",
     rotkit::cli::run_bench},
};

void print_usage(std::ostream& out) {
  out << "usage: rotkit SUBCOMMAND [OPTIONS] [--] [FILE|-]\n       rotkit help SUBCOMMAND\n       rotkit --version\n\n"
         "subcommands:\n";
  for (const auto& s : kSubcommands) {
    out << "  " << s.name << std::string(static_cast<std::size_t>(std::max(2, 17 - static_cast<int>(std::strlen(s.name)))), ' ') << s.summary << "\n";
  }
  out << "\n`rotkit help SUBCOMMAND` (or `rotkit SUBCOMMAND --help`) describes each. `--` ends the options\n"
         "(a file named -x), `-o -` writes to standard output. Exit codes: 0 success, 2 bad input or\n"
         "usage, 1 internal failure.\n";
}

// Prints to standard output and checks the write (a closed pipe is exit 2).
template <typename Print>
int print_to_stdout(Print print) {
  print(std::cout);
  try {
    rotkit::cli::check_stdout();
  } catch (const rotkit::cli::OutputError& e) {
    std::cerr << "rotkit: " << e.what() << "\n";
    return 2;
  }
  return 0;
}

const Subcommand* find_subcommand(const std::string& name) {
  for (const auto& s : kSubcommands) {
    if (name == s.name) return &s;
  }
  return nullptr;
}

// "rotkit: unknown subcommand 'averge' (did you mean average?)" and the usage.
int unknown_subcommand(const std::string& name) {
  std::vector<std::string> names;
  for (const auto& s : kSubcommands) names.emplace_back(s.name);
  const std::string guess = rotkit::cli::closest_name(name, names);
  std::cerr << "rotkit: unknown subcommand " << rotkit::cli::cli_quote(name)
            << (guess.empty() ? std::string() : " (did you mean " + guess + "?)") << "\n";
  print_usage(std::cerr);
  return 2;
}

// A closed standard stream (`rotkit ... >&-`) would make the next open(2),
// an output's temporary file, fd 1: everything meant for standard output
// would land in that file. Hold the slot with /dev/null opened the wrong way
// round, so that writing to the closed stdout (or reading the closed stdin)
// still fails with EBADF, as it would have.
void hold_closed_standard_streams() {
  for (int fd = 0; fd <= 2; ++fd) {
    if (::fcntl(fd, F_GETFD) != -1 || errno != EBADF) continue;
    const int held = ::open("/dev/null", fd == 0 ? O_WRONLY : O_RDONLY);
    if (held >= 0 && held != fd) {
      ::dup2(held, fd);
      ::close(held);
    }
  }
}

// A row refused for its norm ("... not 1 (tolerance 1e-06)") when the user
// gave no --tolerance: say which option accepts it (the rule of every command
// that reads rotations, cli_common.h tolerance_option()).
std::string tolerance_hint(const std::string& message, int argc, char** argv) {
  if (message.find("(tolerance ") == std::string::npos) return "";
  for (int i = 0; i < argc; ++i) {
    if (std::strncmp(argv[i], "--tolerance", 11) == 0) return "";
  }
  return " [--tolerance TOL accepts rows up to TOL off; see --help]";
}

int run_subcommand(const Subcommand& s, int argc, char** argv) {
  const std::string name = s.name;
  try {
    const int code = s.run(argc, argv);
    // Every subcommand's standard output is checked here, once: a full disk
    // or a closed pipe is an error, never a silent exit 0.
    rotkit::cli::check_stdout();
    return code;
  } catch (const rotkit::cli::UsageError& e) {
    std::cerr << "rotkit " << name << ": " << e.what() << " (see rotkit " << name << " --help)\n";
    return 2;
  } catch (const rotkit::cli::OutputError& e) {
    std::cerr << "rotkit " << name << ": " << e.what() << "\n";
    return 2;
  } catch (const rotkit::InvalidInput& e) {
    std::cerr << e.what() << tolerance_hint(e.what(), argc, argv) << "\n";
    return 2;
  } catch (const std::bad_alloc&) {
    std::cerr << "rotkit " << name << ": out of memory\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "rotkit " << name << ": internal error: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace

int main(int argc, char** argv) {
  hold_closed_standard_streams();
  // std::cout through a buffer that remembers why a write failed.
  std::streambuf* const original_stdout = std::cout.rdbuf(&rotkit::cli::stdout_buffer());
  const int code = [&] {

    if (argc < 2) {
      print_usage(std::cerr);
      return 2;
    }
    const std::string name = argv[1];
    if (name == "-h" || name == "--help") return print_to_stdout(print_usage);
    if (name == "--version" || name == "-V") {
      // The project's version, from CMakeLists.txt's project(... VERSION ...).
      return print_to_stdout([](std::ostream& out) { out << "rotkit " << ROTKIT_VERSION << "\n"; });
    }
    if (name == "help") {
      // `rotkit help COMMAND` is `rotkit COMMAND --help`; `rotkit help` the usage.
      if (argc < 3) return print_to_stdout(print_usage);
      if (argc > 3) {
        std::cerr << "rotkit help: one SUBCOMMAND, not " << argc - 2 << " (rotkit help SUBCOMMAND)\n";
        return 2;
      }
      const std::string topic = argv[2];
      const Subcommand* s = find_subcommand(topic);
      if (!s) return unknown_subcommand(topic);
      char help_flag[] = "--help";
      char* help_argv[] = {help_flag, nullptr};
      return run_subcommand(*s, 1, help_argv);
    }
    if (const Subcommand* s = find_subcommand(name)) return run_subcommand(*s, argc - 2, argv + 2);
    return unknown_subcommand(name);
  }();
  // What is left was already reported (or is lost with a failed stdout).
  std::cout.flush();
  std::cout.rdbuf(original_stdout);
  return code;
}
