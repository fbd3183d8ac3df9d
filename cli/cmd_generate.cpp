// rotkit generate: synthetic data with ground truth, seeded and reproducible.
#include <algorithm>
#include <cctype>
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
    {"--outlier-fraction", "F", "fraction of gross outliers in [0, 1] (uniform rotations / points / directions; "
                                "graph: outlier edges, see --outliers)", "0"},
    {"--outliers", "MODEL|F", "graph: outlier edges uniform (Haar-random rotations, agreeing with nothing) or "
                              "adversarial (all from one wrong assignment, agreeing with each other); a number F is "
                              "the fraction, as --outlier-fraction (every kind)", "uniform"},
    {"--seed", "K", "seed of the generator (std::mt19937_64), in [0, 2^63 - 1]", "1"},
    {"--weights", "", "orientations: per-sample weights 1/s^2, noise scaled by s uniform in [0.5, 2]", ""},
    {"--point-noise", "SIGMA", "points: Gaussian noise on each target coordinate, in [0, 1e6] (sources lie in "
                               "[-1,1]^3)", "0.01"},
    {"--layout", "NAME", "points: general, collinear or coplanar (degenerate layouts)", "general"},
    {"--no-translation", "", "points: t = 0 (else uniform in [-1,1]^3)", ""},
    {"--sigmas-deg", "S1,S2,..", "vectors: per-sensor sigmas in degrees, each in [0, 180], observation i from "
                                 "sensor i mod count (default: one sensor with --noise-deg)",
     ""},
    {"--topology", "NAME", "graph: random (a random spanning tree plus random edges), erdos-renyi (G(N, p) with "
                           "--p, else G(N, M) with --edges; not forced connected) or cycle (with --chords)", "random"},
    {"--edges", "M", "graph random / erdos-renyi: total edges (random: spanning tree included), at most N(N-1)/2 "
                     "and 1e7 (default 2N, or all pairs when fewer)", ""},
    {"--p", "P", "graph erdos-renyi: each pair an edge with probability P in [0, 1] (expected edges at most 1e7)",
     ""},
    {"--chords", "K", "graph cycle: K random chords besides the N cycle edges", "0"},
    {"--id-offset", "A", "graph: view k has id A + B k (any 64-bit ids, negative too)", "0"},
    {"--id-stride", "B", "graph: see --id-offset; B != 0", "1"},
    {"-o", "FILE", "write the data to FILE and the ground truth to FILE.truth (both atomically; required; - for "
                   "standard output, the truth then only with --truth)", ""},
    {"--truth", "FILE", "write the ground truth to FILE instead of FILE.truth", ""},
};

const char* kDescription =
    "KIND is orientations, points, vectors or graph. The same options and --seed give the\n"
    "same files. Rotations are body -> world (p_world = R p_body); noise is R exp(e).\n"
    "\n"
    "FILE layouts (a first '#' line names the generator; shortest exact numbers):\n"
    "  orientations  w,x,y,z[,weight]: noisy readings of one orientation (rotkit average input)\n"
    "  points        x,y,z,x',y',z': target = R * source + t + noise (rotkit fit input)\n"
    "  vectors       x,y,z,x',y',z',weight: body direction, reference direction, reference =\n"
    "                R * body; the body direction has noise of its sensor's sigma orthogonal to\n"
    "                it; weight = 1/sigma^2 in rad^-2 (rotkit fit --weights with a Wahba method)\n"
    "  graph         g2o: VERTEX_SE3:QUAT id 0 0 0 0 0 0 1 for every view (identity estimates),\n"
    "                then EDGE_SE3:QUAT i j 0 0 0 qx qy qz qw + 21 information entries: the edge\n"
    "                rotation R_ij = R_i^T R_j exp(e); information I/s^2 on the rotation (4/s^2\n"
    "                in g2o's q.vec units), s the per-axis noise sigma (bounded: S/3). Edges go\n"
    "                from the lower view index to the higher (the cycle's last: N-1 -> 0).\n"
    "                Topologies: random (a random recursive tree, so connected, plus uniform\n"
    "                random pairs), erdos-renyi (G(N, p) or G(N, M), sampled in O(N + M); may\n"
    "                be disconnected), cycle (0-1-..-(N-1)-0 plus --chords random pairs).\n"
    "                Outlier edges: round(F M) at random positions; uniform: a Haar-random\n"
    "                rotation; adversarial: W_i^T W_j exp(e) of one wrong assignment W\n"
    "                (independent Haar rotations), so outliers agree with each other\n"
    "\n"
    "FILE.truth layout: one `key values...` per line ('#' comments):\n"
    "  rotation_wxyz w x y z       the true rotation (orientations, points, vectors)\n"
    "  translation x y z           points\n"
    "  sensor_sigma_deg s1 s2 ..   vectors\n"
    "  vertex id w x y z           graph: the true absolute orientations, the lowest id the identity\n"
    "  outlier_rows r1 r2 ..       0-based data rows that are outliers (orientations, points, vectors)\n"
    "  outlier_edges i j i j ..    graph: the two view ids of each outlier edge\n"
    "  components C                graph: connected components (isolated views count)\n"
    "  and the options used: count/nodes/edges, topology, noise, noise_deg, outlier_fraction,\n"
    "  outliers, id_offset, id_stride, seed, ...";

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

const std::vector<std::string> kGraphOnly = {"--edges", "--topology", "--p", "--chords", "--id-offset",
                                             "--id-stride"};

void reject(const Args& args, const std::vector<std::string>& names, const std::string& kind) {
  for (const auto& n : names) {
    if (args.has(n)) throw UsageError(n + " does not apply to " + kind);
  }
}
}  // namespace

int run_generate(int argc, char** argv) {
  const Args args(argc, argv, kOptions);
  if (args.help()) {
    print_help(std::cout, "rotkit generate orientations|points|vectors|graph [options] -o FILE|- [--truth FILE]", kDescription,
               kOptions);
    return 0;
  }
  if (args.positionals().empty()) throw UsageError("say what to generate: orientations, points, vectors or graph");
  const std::string kind = args.positionals()[0];
  if (kind != "orientations" && kind != "points" && kind != "vectors" && kind != "graph") {
    throw UsageError("unknown kind " + cli_quote(kind) + " (expected orientations, points, vectors or graph)");
  }
  if (!args.has("-o") || args.get("-o").empty()) {
    throw UsageError("-o FILE is required (FILE.truth is written beside it; -o - writes the data to standard output)");
  }
  if (args.has("--truth") && (args.get("--truth").empty() || args.get("--truth") == "-")) {
    throw UsageError("--truth needs a file name (standard output is for the data)");
  }
  // Orientations are streamed (constant memory); the other kinds are held in
  // memory (48 bytes and more a row), a graph's edge set too.
  const long long max_n = kind == "orientations" ? 1000000000LL : kind == "graph" ? 1000000LL : 10000000LL;
  const long long n = args.get_int_in("--n", kind == "graph" ? 2 : 1, max_n);
  const long long seed = args.get_int_in("--seed", 0, std::numeric_limits<long long>::max());
  // An angle: bounded noise draws it in [0, S], Gaussian and vMF noise of a
  // larger sigma are no longer noise about the truth.
  const double noise_deg = args.get_double_in("--noise-deg", 0, 180);
  // --outliers is a model name (graph) or, as in earlier versions, the
  // fraction (every kind); --outlier-fraction is the fraction's own name.
  double outliers = 0;
  std::string outlier_model = "uniform";
  bool fraction_given = false;
  if (args.has("--outliers")) {
    const std::string v = args.get("--outliers");
    if (v == "uniform" || v == "adversarial") {
      if (kind != "graph") throw UsageError("--outliers " + v + " applies to graph; the fraction is --outlier-fraction");
      outlier_model = v;
    } else if (!v.empty() && (std::isdigit(static_cast<unsigned char>(v[0])) || v[0] == '.' || v[0] == '+' ||
                              v[0] == '-' || v == "nan" || v == "inf")) {
      outliers = args.get_double_in("--outliers", 0, 1);
      fraction_given = true;
    } else {
      throw UsageError("--outliers: " + cli_quote(v) + " is neither uniform, adversarial nor a fraction in [0, 1]");
    }
  }
  if (args.has("--outlier-fraction")) {
    if (fraction_given) throw UsageError("give the outlier fraction once: --outlier-fraction F or --outliers F");
    outliers = args.get_double_in("--outlier-fraction", 0, 1);
  }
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
    reject(args, {"--point-noise", "--layout", "--no-translation", "--sigmas-deg"}, kind);
    reject(args, kGraphOnly, kind);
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
    reject(args, {"--noise-deg", "--noise-model", "--weights", "--sigmas-deg"}, kind);
    reject(args, kGraphOnly, kind);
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
    reject(args, {"--noise-model", "--weights", "--point-noise", "--layout", "--no-translation"}, kind);
    reject(args, kGraphOnly, kind);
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
    try {
      o.topology = data::parse_graph_topology(args.get("--topology"));
    } catch (const InvalidInput& e) {
      throw UsageError(std::string("--topology: ") + e.what());
    }
    // n <= 1e6: n (n - 1) / 2 < 5e11 fits in a long long.
    const long long all_pairs = n * (n - 1) / 2;
    const long long max_edges = std::min(all_pairs, 10000000LL);
    const std::string topology = args.get("--topology");
    if (o.topology != data::GraphTopology::erdos_renyi) {
      reject(args, {"--p"}, "the " + topology + " topology (erdos-renyi only)");
    }
    if (o.topology != data::GraphTopology::cycle) {
      reject(args, {"--chords"}, "the " + topology + " topology (cycle only)");
    }
    switch (o.topology) {
      case data::GraphTopology::random:
        o.edges = static_cast<std::size_t>(args.has("--edges") ? args.get_int_in("--edges", n - 1, max_edges)
                                                               : std::min(2 * n, max_edges));
        break;
      case data::GraphTopology::erdos_renyi:
        if (args.has("--p")) {
          if (args.has("--edges")) throw UsageError("--p and --edges: give one (G(N, p) or G(N, M))");
          o.edge_probability = args.get_double_in("--p", 0, 1);
          if (o.edge_probability * static_cast<double>(all_pairs) > 1e7) {
            throw UsageError("--p " + format_number(o.edge_probability) + " with --n " + std::to_string(n) +
                             " gives about " + format_number(o.edge_probability * static_cast<double>(all_pairs)) +
                             " edges, beyond 1e7");
          }
        } else {
          o.edges = static_cast<std::size_t>(args.has("--edges") ? args.get_int_in("--edges", 1, max_edges)
                                                                 : std::min(2 * n, max_edges));
        }
        break;
      case data::GraphTopology::cycle:
        reject(args, {"--edges"}, "the cycle topology (its edges are N plus --chords)");
        if (n < 3) throw UsageError("--n: a cycle needs at least 3 views");
        o.chords = static_cast<std::size_t>(args.get_int_in("--chords", 0, std::min(all_pairs - n, 10000000LL - n)));
        break;
    }
    o.noise = noise_model();
    o.noise_deg = noise_deg;
    o.outlier_fraction = outliers;
    o.outliers = data::parse_outlier_model(outlier_model);
    const long long int_max = std::numeric_limits<long long>::max();
    o.id_offset = args.get_int_in("--id-offset", std::numeric_limits<long long>::min(), int_max);
    o.id_stride = args.get_int_in("--id-stride", std::numeric_limits<long long>::min(), int_max);
    if (o.id_stride == 0) throw UsageError("--id-stride must not be 0 (views need distinct ids)");
    o.seed = static_cast<std::uint64_t>(seed);
    // The ids are checked before a file is opened (the generator checks them too).
    long long last_id;
    if (__builtin_mul_overflow(o.id_stride, n - 1, &last_id) || __builtin_add_overflow(o.id_offset, last_id, &last_id)) {
      throw UsageError("--id-offset " + std::to_string(o.id_offset) + " --id-stride " + std::to_string(o.id_stride) +
                       ": the ids of " + std::to_string(n) + " views do not fit in a 64-bit integer");
    }
    write = [o](std::ostream& data, std::ostream& truth) {
      data::write_rotation_graph(data, truth, o, data::generate_rotation_graph(o));
    };
  }

  const std::string path = args.get("-o");
  const bool to_stdout = path == "-";
  // Both files appear together or neither does (OutputSet::commit). With
  // -o - and no --truth the truth is not kept: it would mix into the data.
  OutputSet outputs;
  AtomicOutput& data_out = outputs.add(path);
  std::ostringstream dropped_truth;
  std::ostream* truth_stream = &dropped_truth;
  if (args.has("--truth") || !to_stdout) {
    truth_stream = &outputs.add(args.has("--truth") ? args.get("--truth") : path + ".truth").stream();
  }
  write(data_out.stream(), *truth_stream);
  outputs.commit();
  return 0;
}

}  // namespace cli
}  // namespace rotkit
