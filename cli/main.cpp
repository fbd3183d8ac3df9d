// rotkit: the command-line tool. `rotkit SUBCOMMAND --help` for each.
#include <algorithm>
#include <cstring>
#include <exception>
#include <iostream>
#include <string>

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
    {"fit", "fit the rotation (+ t, scale) mapping source points/directions to targets", rotkit::cli::run_fit},
    {"convert", "convert rotations between representations and file formats", rotkit::cli::run_convert},
    {"interpolate", "interpolate keyframe rotations (slerp, nlerp, squad, spline)", rotkit::cli::run_interpolate},
    {"generate", "synthetic data with ground truth (orientations, points, vectors, graph)", rotkit::cli::run_generate},
    {"bench", "accuracy and speed benchmarks, the measured scorecard (generated report)", rotkit::cli::run_bench},
};

void print_usage(std::ostream& out) {
  out << "usage: rotkit SUBCOMMAND [OPTIONS] [FILE|-]\n\nsubcommands:\n";
  for (const auto& s : kSubcommands) {
    out << "  " << s.name << std::string(static_cast<std::size_t>(std::max(2, 17 - static_cast<int>(std::strlen(s.name)))), ' ') << s.summary << "\n";
  }
  out << "\n`rotkit SUBCOMMAND --help` describes each. Exit codes: 0 success, 2 bad input or usage,"
         " 1 internal failure.\n";
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    print_usage(std::cerr);
    return 2;
  }
  const std::string name = argv[1];
  if (name == "-h" || name == "--help" || name == "help") {
    print_usage(std::cout);
    return 0;
  }
  for (const auto& s : kSubcommands) {
    if (name != s.name) continue;
    try {
      return s.run(argc - 2, argv + 2);
    } catch (const rotkit::cli::UsageError& e) {
      std::cerr << "rotkit " << name << ": " << e.what() << " (see rotkit " << name << " --help)\n";
      return 2;
    } catch (const rotkit::InvalidInput& e) {
      std::cerr << e.what() << "\n";
      return 2;
    } catch (const std::exception& e) {
      std::cerr << "rotkit " << name << ": internal error: " << e.what() << "\n";
      return 1;
    }
  }
  std::cerr << "rotkit: unknown subcommand '" << name << "'\n";
  print_usage(std::cerr);
  return 2;
}
