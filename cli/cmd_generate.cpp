// rotkit generate: synthetic data with ground truth, seeded and reproducible.
#include <algorithm>
#include <cmath>
#include <functional>
#include <iostream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "cli_common.h"
#include "commands.h"
#include "rotkit/core/error.h"
#include "rotkit/data/synthetic.h"

namespace rotkit {
namespace cli {

namespace {
const std::vector<OptionSpec> kOptions = {
    {"--n", "N", "orientations: rows, in [1, 1e9]; point pairs / vectors: rows, in [1, 1e7]; graph: nodes, in "
                 "[2, 1e6]", "100"},
    {"--noise-deg", "S", "angular noise in degrees, in [0, 180] (orientations, graph: see --noise-model; vectors: "
                         "sensor sigma)",
     "1"},
    {"--noise-model", "NAME", "orientations, graph: gaussian (per-axis sigma S), vmf (von Mises-Fisher on S^3, "
                              "kappa = 4/S^2), bounded (angle uniform in [0, S])",
     "gaussian"},
    {"--outliers", "F", "fraction of gross outliers in [0, 1] (uniform rotations / points / directions)", "0"},
    {"--seed", "K", "seed of the generator (std::mt19937_64), in [0, 2^63 - 1]", "1"},
    {"--weights", "", "orientations: per-sample weights 1/s^2, noise scaled by s uniform in [0.5, 2]", ""},
    {"--point-noise", "SIGMA", "points: Gaussian noise on each target coordinate, in [0, 1e6] (sources lie in "
                               "[-1,1]^3)", "0.01"},
    {"--layout", "NAME", "points: general, collinear or coplanar (degenerate layouts)", "general"},
    {"--no-translation", "", "points: t = 0 (else uniform in [-1,1]^3)", ""},
    {"--sigmas-deg", "S1,S2,..", "vectors: per-sensor sigmas in degrees, each in [0, 180], observation i from "
                                 "sensor i mod count (default: one sensor with --noise-deg)",
     ""},
    {"--edges", "M", "graph: total edges, spanning tree included, at most N(N-1)/2 and 1e7 (default 2N, or all "
                     "pairs when fewer)", ""},
    {"-o", "FILE", "write the data to FILE and the ground truth to FILE.truth (both atomically; required)", ""},
};

const char* kDescription =
    "KIND is orientations, points, vectors or graph. The same options and --seed give the\n"
    "same files. Rotations are body -> world (p_world = R p_body); noise is R exp(e).\n"
    "\n"
    "FILE layouts (a first '#' line names the generator; 17 significant digits):\n"
    "  orientations  w,x,y,z[,weight]: noisy readings of one orientation (rotkit average input)\n"
    "  points        x,y,z,x',y',z': target = R * source + t + noise (rotkit fit input)\n"
    "  vectors       x,y,z,x',y',z',weight: body direction, reference direction, reference =\n"
    "                R * body; the body direction has noise of its sensor's sigma orthogonal to\n"
    "                it; weight = 1/sigma^2 in rad^-2 (rotkit fit --weights with a Wahba method)\n"
    "  graph         g2o EDGE_SE3:QUAT i j 0 0 0 qx qy qz qw + 21 information entries: edge\n"
    "                rotation R_ij = R_i^T R_j exp(e) over a random spanning tree plus random\n"
    "                edges; information I/sigma^2 on the rotation (4/sigma^2 in g2o's q.vec units)\n"
    "\n"
    "FILE.truth layout: one `key values...` per line ('#' comments):\n"
    "  rotation_wxyz w x y z       the true rotation (orientations, points, vectors)\n"
    "  translation x y z           points\n"
    "  sensor_sigma_deg s1 s2 ..   vectors\n"
    "  vertex id w x y z           graph: the true absolute orientations, node 0 the identity\n"
    "  outlier_rows r1 r2 ..       0-based data rows that are outliers (orientations, points, vectors)\n"
    "  outlier_edges i j i j ..    graph\n"
    "  and the options used: count/nodes/edges, noise, noise_deg, outlier_fraction, seed, ...";

// Comma-separated numbers, each finite and in [lo, hi].
std::vector<double> parse_list(const std::string& text, const char* option, double lo, double hi) {
  std::vector<double> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    char* end = nullptr;
    const double v = std::strtod(item.c_str(), &end);
    if (item.empty() || *end != '\0' || !std::isfinite(v) || v < lo || v > hi) {
      throw UsageError(std::string(option) + ": " + cli_quote(item) + " is not a number in [" + format_number(lo) +
                       ", " + format_number(hi) + "]");
    }
    out.push_back(v);
  }
  if (out.empty()) throw UsageError(std::string(option) + " needs at least one number");
  return out;
}

void reject(const Args& args, const std::vector<std::string>& names, const std::string& kind) {
  for (const auto& n : names) {
    if (args.has(n)) throw UsageError(n + " does not apply to " + kind);
  }
}
}  // namespace

int run_generate(int argc, char** argv) {
  const Args args(argc, argv, kOptions);
  if (args.help()) {
    print_help(std::cout, "rotkit generate orientations|points|vectors|graph [options] -o FILE", kDescription,
               kOptions);
    return 0;
  }
  if (args.positionals().empty()) throw UsageError("say what to generate: orientations, points, vectors or graph");
  const std::string kind = args.positionals()[0];
  if (kind != "orientations" && kind != "points" && kind != "vectors" && kind != "graph") {
    throw UsageError("unknown kind " + cli_quote(kind) + " (expected orientations, points, vectors or graph)");
  }
  if (!args.has("-o") || args.get("-o").empty() || args.get("-o") == "-") throw UsageError("-o FILE is required (FILE.truth is written beside it)");
  // Orientations are streamed (constant memory); the other kinds are held in
  // memory (48 bytes and more a row), a graph's edge set too.
  const long long max_n = kind == "orientations" ? 1000000000LL : kind == "graph" ? 1000000LL : 10000000LL;
  const long long n = args.get_int_in("--n", kind == "graph" ? 2 : 1, max_n);
  const long long seed = args.get_int_in("--seed", 0, std::numeric_limits<long long>::max());
  // An angle: bounded noise draws it in [0, S], Gaussian and vMF noise of a
  // larger sigma are no longer noise about the truth.
  const double noise_deg = args.get_double_in("--noise-deg", 0, 180);
  const double outliers = args.get_double_in("--outliers", 0, 1);
  auto noise_model = [&] {
    try {
      return data::parse_noise_model(args.get("--noise-model"));
    } catch (const InvalidInput& e) {
      throw UsageError(e.what());
    }
  };

  // Every option is checked before a file is opened; `write` then makes
  // the data and streams it into both files.
  std::function<void(std::ostream&, std::ostream&)> write;
  if (kind == "orientations") {
    reject(args, {"--point-noise", "--layout", "--no-translation", "--sigmas-deg", "--edges"}, kind);
    data::OrientationSetOptions o;
    o.count = static_cast<std::size_t>(n);
    o.noise = noise_model();
    o.noise_deg = noise_deg;
    o.outlier_fraction = outliers;
    o.weights = args.has("--weights");
    o.seed = static_cast<std::uint64_t>(seed);
    write = [o](std::ostream& data, std::ostream& truth) {
      data::write_orientations(data, truth, o);  // streamed: O(1 bit) per row
    };
  } else if (kind == "points") {
    reject(args, {"--noise-deg", "--noise-model", "--weights", "--sigmas-deg", "--edges"}, kind);
    data::PointPairOptions o;
    o.count = static_cast<std::size_t>(n);
    o.noise_sigma = args.get_double_in("--point-noise", 0, 1e6);
    o.outlier_fraction = outliers;
    try {
      o.layout = data::parse_point_layout(args.get("--layout"));
    } catch (const InvalidInput& e) {
      throw UsageError(e.what());
    }
    o.translation = !args.has("--no-translation");
    o.seed = static_cast<std::uint64_t>(seed);
    write = [o](std::ostream& data, std::ostream& truth) {
      data::write_point_pairs(data, truth, o, data::generate_point_pairs(o));
    };
  } else if (kind == "vectors") {
    reject(args, {"--noise-model", "--weights", "--point-noise", "--layout", "--no-translation", "--edges"}, kind);
    data::VectorObservationOptions o;
    o.count = static_cast<std::size_t>(n);
    o.sensor_sigmas_deg = args.has("--sigmas-deg") ? parse_list(args.get("--sigmas-deg"), "--sigmas-deg", 0, 180)
                                                   : std::vector<double>{noise_deg};
    o.outlier_fraction = outliers;
    o.seed = static_cast<std::uint64_t>(seed);
    write = [o](std::ostream& data, std::ostream& truth) {
      data::write_vector_observations(data, truth, o, data::generate_vector_observations(o));
    };
  } else {  // graph
    reject(args, {"--weights", "--point-noise", "--layout", "--no-translation", "--sigmas-deg"}, kind);
    data::RotationGraphOptions o;
    o.nodes = static_cast<std::size_t>(n);
    // n <= 1e6: n (n - 1) / 2 < 5e11 fits in a long long.
    const long long all_pairs = n * (n - 1) / 2;
    const long long max_edges = std::min(all_pairs, 10000000LL);
    if (args.has("--edges")) {
      o.edges = static_cast<std::size_t>(args.get_int_in("--edges", n - 1, max_edges));
    } else {
      o.edges = static_cast<std::size_t>(std::min(2 * n, max_edges));
    }
    o.noise = noise_model();
    o.noise_deg = noise_deg;
    o.outlier_fraction = outliers;
    o.seed = static_cast<std::uint64_t>(seed);
    write = [o](std::ostream& data, std::ostream& truth) {
      data::write_rotation_graph(data, truth, o, data::generate_rotation_graph(o));
    };
  }

  const std::string path = args.get("-o");
  // Both files appear together or neither does (OutputSet::commit).
  OutputSet outputs;
  AtomicOutput& data_out = outputs.add(path);
  AtomicOutput& truth_out = outputs.add(path + ".truth");
  write(data_out.stream(), truth_out.stream());
  outputs.commit();
  return 0;
}

}  // namespace cli
}  // namespace rotkit
