// rotkit average-graph on good and bad input: every method of the registry on
// generated graphs (noise-free recovery against the generator's truth), the
// JSON summary against an independent computation, the -o file read back in
// every format that can say which view a row is, truth comparison, bad input
// with FILE:LINE, standard input, progress, and output safety.
//
// On a branch where a method of rotkit::graph is still a stub, its cases fail
// with exit 1 ("not implemented yet"); they are written for the real methods.
#include <gtest/gtest.h>

#include <sys/stat.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "cli_runner.h"
#include "rotkit/core/core.h"
#include "rotkit/core/view_graph.h"
#include "rotkit/data/formats.h"
#include "rotkit/data/pose_graph.h"
#include "rotkit/data/rotation_reader.h"
#include "rotkit/data/synthetic.h"
#include "rotkit/graph/methods.h"

using rotkit_test::read_file;
using rotkit_test::run_cli;
using rotkit_test::scratch_dir;
using rotkit_test::write_file;

namespace {

// ---- a small JSON reader: the summary is checked field by field, typed ----

struct Json {
  enum class Type { null, boolean, number, string, array, object } type = Type::null;
  bool b = false;
  double n = 0;
  std::string s;
  std::vector<Json> items;
  std::vector<std::pair<std::string, Json>> fields;

  bool has(const std::string& key) const {
    return std::any_of(fields.begin(), fields.end(), [&](const auto& f) { return f.first == key; });
  }
  const Json& operator[](const std::string& key) const {
    for (const auto& f : fields) {
      if (f.first == key) return f.second;
    }
    ADD_FAILURE() << "no key " << key;
    static const Json none;
    return none;
  }
  const Json& operator[](std::size_t k) const { return items.at(k); }
  bool is_null() const { return type == Type::null; }
  std::vector<double> numbers() const {
    std::vector<double> out;
    for (const Json& j : items) out.push_back(j.n);
    return out;
  }
};

class JsonParser {
 public:
  explicit JsonParser(const std::string& text) : t_(text) {}
  Json parse() {
    Json j = value();
    space();
    if (p_ != t_.size()) fail("trailing text");
    return j;
  }
  bool ok() const { return ok_; }

 private:
  void fail(const char* what) {
    if (ok_) ADD_FAILURE() << "bad JSON (" << what << ") at " << p_ << ": " << t_;
    ok_ = false;
    p_ = t_.size();
  }
  void space() {
    while (p_ < t_.size() && std::isspace(static_cast<unsigned char>(t_[p_]))) ++p_;
  }
  bool literal(const char* word) {
    const std::size_t n = std::strlen(word);
    if (t_.compare(p_, n, word) != 0) return false;
    p_ += n;
    return true;
  }
  std::string string() {
    std::string out;
    ++p_;  // "
    while (p_ < t_.size() && t_[p_] != '"') {
      if (t_[p_] == '\\' && p_ + 1 < t_.size()) {
        const char c = t_[++p_];
        if (c == 'n') out += '\n';
        else if (c == 'u') { out += '?'; p_ += 4; }
        else out += c;
        ++p_;
        continue;
      }
      out += t_[p_++];
    }
    if (p_ >= t_.size()) fail("unterminated string");
    ++p_;
    return out;
  }
  Json value() {
    space();
    Json j;
    if (p_ >= t_.size()) {
      fail("end of text");
      return j;
    }
    const char c = t_[p_];
    if (c == '{') {
      j.type = Json::Type::object;
      ++p_;
      space();
      if (t_[p_] == '}') { ++p_; return j; }
      while (ok_) {
        space();
        if (t_[p_] != '"') fail("key");
        std::string key = string();
        space();
        if (t_[p_++] != ':') fail(":");
        j.fields.emplace_back(key, value());
        space();
        if (t_[p_] == ',') { ++p_; continue; }
        if (t_[p_] == '}') { ++p_; break; }
        fail("object");
      }
    } else if (c == '[') {
      j.type = Json::Type::array;
      ++p_;
      space();
      if (t_[p_] == ']') { ++p_; return j; }
      while (ok_) {
        j.items.push_back(value());
        space();
        if (t_[p_] == ',') { ++p_; continue; }
        if (t_[p_] == ']') { ++p_; break; }
        fail("array");
      }
    } else if (c == '"') {
      j.type = Json::Type::string;
      j.s = string();
    } else if (literal("true")) {
      j.type = Json::Type::boolean;
      j.b = true;
    } else if (literal("false")) {
      j.type = Json::Type::boolean;
    } else if (literal("null")) {
    } else {
      char* end = nullptr;
      j.n = std::strtod(t_.c_str() + p_, &end);
      if (end == t_.c_str() + p_) fail("number");
      j.type = Json::Type::number;
      p_ = static_cast<std::size_t>(end - t_.c_str());
    }
    return j;
  }
  const std::string& t_;
  std::size_t p_ = 0;
  bool ok_ = true;
};

Json parse_json(const std::string& text) { return JsonParser(text).parse(); }

// ---- graphs ----

std::string quoted(const std::string& s) { return "'" + s + "'"; }

// `rotkit generate graph`: FILE (g2o edges) and FILE.truth.
std::string generate_graph(const std::string& dir, int n, int edges, double noise_deg, int seed,
                           double outliers = 0) {
  const std::string path = dir + "/graph_" + std::to_string(n) + "_" + std::to_string(edges) + "_" +
                           std::to_string(seed) + ".g2o";
  const auto r = run_cli("generate graph --n " + std::to_string(n) + " --edges " + std::to_string(edges) +
                         " --noise-deg " + rotkit::format_number(noise_deg) + " --outliers " +
                         rotkit::format_number(outliers) + " --seed " + std::to_string(seed) + " -o " + quoted(path));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return path;
}

// The generator's truth: `vertex id w x y z`, parsed here (not by the tool under test).
std::map<long long, Eigen::Quaterniond> generated_truth(const std::string& path) {
  std::map<long long, Eigen::Quaterniond> out;
  for (const auto& e : rotkit::data::read_ground_truth(path + ".truth").entries) {
    if (e.key != "vertex") continue;
    out[std::stoll(e.words.at(0))] = Eigen::Quaterniond(e.values[1], e.values[2], e.values[3], e.values[4]);
  }
  return out;
}

// A g2o EDGE_SE3:QUAT line with an isotropic rotation information w I
// (rotkit's convention; 4 w in g2o's q.vec units).
std::string g2o_edge(long long i, long long j, const Eigen::Quaterniond& q, double w = 1.0) {
  char buf[512];
  const double g = 4 * w;
  std::snprintf(buf, sizeof buf,
                "EDGE_SE3:QUAT %lld %lld 0 0 0 %.17g %.17g %.17g %.17g 1 0 0 0 0 0 1 0 0 0 0 1 0 0 0 %.17g 0 0 "
                "%.17g 0 %.17g\n",
                i, j, q.x(), q.y(), q.z(), q.w(), g, g, g);
  return buf;
}
std::string g2o_vertex(long long i, const Eigen::Quaterniond& q = Eigen::Quaterniond::Identity()) {
  char buf[256];
  std::snprintf(buf, sizeof buf, "VERTEX_SE3:QUAT %lld 0 0 0 %.17g %.17g %.17g %.17g\n", i, q.x(), q.y(), q.z(), q.w());
  return buf;
}

Eigen::Quaterniond between(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) { return a.conjugate() * b; }

// The views of an -o file in `format`, by id: the id field, else the time
// column (csv's first column, tum's timestamp, euroc's nanoseconds), read
// back by rotkit::data's own readers.
std::map<long long, Eigen::Quaterniond> read_output(const std::string& path, const rotkit::data::FileFormat& format) {
  rotkit::data::RotationReaderOptions o;
  if (format.traits.caller_columns) o.times = true;
  std::map<long long, Eigen::Quaterniond> out;
  for (const auto& s : rotkit::data::read_rotations(path, format, o)) {
    long long id;
    if (format.traits.ids) {
      id = s.id;
    } else if (s.time_ns != rotkit::data::RotationSample::kNoTimeNs) {
      id = s.time_ns;
    } else {
      EXPECT_EQ(s.time, std::floor(s.time)) << path << ":" << s.line;
      id = static_cast<long long>(s.time);
    }
    EXPECT_EQ(out.count(id), 0u) << path << ": id " << id << " twice";
    out[id] = s.rotation;
  }
  return out;
}

// The formats -o takes (the command's rule, from the registry's traits).
bool carries_view_ids(const rotkit::data::FormatTraits& t) {
  return t.orientations && !t.imu && (t.ids || t.times || t.caller_columns);
}

double angle(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) { return rotkit::geodesic_distance(a, b); }

// ---- the registry: every method, by name ----

std::vector<std::string> method_names() {
  std::vector<std::string> out;
  for (const auto& m : rotkit::graph::graph_methods()) out.push_back(m.name);
  return out;
}

std::string test_name(const ::testing::TestParamInfo<std::string>& info) {
  std::string s = info.param;
  std::replace(s.begin(), s.end(), '-', '_');
  return s;
}

class EveryGraphMethod : public ::testing::TestWithParam<std::string> {};

// Noise-free graph: every method must give the truth exactly (node 0 is the
// identity in the generator's truth and is the default anchor, so the gauges
// agree without alignment), with a zero chordal cost and no outliers.
TEST_P(EveryGraphMethod, RecoversANoiseFreeGraphAndReportsItsFields) {
  const std::string dir = scratch_dir("graph_method_" + test_name({GetParam(), 0}));
  const std::string graph = generate_graph(dir, 30, 80, 0.0, 7);
  const std::string out = dir + "/rotations.csv";
  const auto r = run_cli("average-graph --method " + GetParam() + " -o " + quoted(out) + " " + quoted(graph));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Json j = parse_json(r.out);
  const rotkit::graph::GraphMethod& method = rotkit::graph::lookup_graph_method(GetParam());
  EXPECT_EQ(j["method"].s, GetParam());
  EXPECT_EQ(j["views"].n, 30);
  EXPECT_EQ(j["edges"].n, 80);
  EXPECT_EQ(j["components"].n, 1);
  EXPECT_TRUE(j["converged"].b) << r.out;
  EXPECT_EQ(j["outlier_edges"].n, 0);
  EXPECT_LT(j["chordal_cost"].n, 1e-16 * 80 * 2 / std::pow(rotkit::kRadiansPerDegree, 2) + 1e-12) << r.out;
  EXPECT_LT(j["edge_residual_deg"]["max"].n, 1e-7) << r.out;
  EXPECT_EQ(j["certified"].b, method.certifies) << r.out;
  EXPECT_EQ(j["lambda_min"].is_null(), !method.certifies) << r.out;
  EXPECT_EQ(j["suboptimality_bound"].is_null(), !method.certifies) << r.out;
  EXPECT_EQ(j["unsolved_views"].items.size(), 0u);
  ASSERT_EQ(j["per_component"].items.size(), 1u);
  EXPECT_EQ(j["per_component"][0]["anchor"].n, 0);
  EXPECT_FALSE(j.has("truth"));
  EXPECT_FALSE(j.has("covariance"));

  const auto truth = generated_truth(graph);
  const auto solved = read_output(out, rotkit::data::file_format("csv"));
  ASSERT_EQ(solved.size(), truth.size());
  for (const auto& [id, q] : truth) {
    ASSERT_TRUE(solved.count(id)) << id;
    EXPECT_LT(angle(solved.at(id), q), 1e-9) << GetParam() << " view " << id;
    EXPECT_GE(solved.at(id).w(), 0.0) << "canonical";
  }
}

INSTANTIATE_TEST_SUITE_P(Registry, EveryGraphMethod, ::testing::ValuesIn(method_names()), test_name);

// The robust methods that are global (not a local refinement from the chordal
// start, which 20% outliers wreck: uses_ceres), by the registry's traits.
std::vector<std::string> global_robust_method_names() {
  std::vector<std::string> out;
  for (const auto& m : rotkit::graph::graph_methods()) {
    if (m.robust && !m.uses_ceres) out.push_back(m.name);
  }
  return out;
}

class EveryGlobalRobustMethod : public ::testing::TestWithParam<std::string> {};

// 20% uniform outlier edges, 1 degree noise: every outlier is flagged and no
// inlier, with the default loss and with --loss tls:10 (degrees); --loss
// tls:0.5 (half a degree, below the noise) flags inliers too, which a scale
// read as radians (0.5 rad = 29 deg) would not.
TEST_P(EveryGlobalRobustMethod, FlagsThePlantedOutliersWithTheLossInDegrees) {
  const std::string dir = scratch_dir("graph_robust_" + test_name({GetParam(), 0}));
  const std::string graph = generate_graph(dir, 60, 300, 1.0, 5, 0.2);
  std::size_t planted = 0;
  for (const auto& e : rotkit::data::read_ground_truth(graph + ".truth").entries) {
    if (e.key == "outlier_edges") planted = e.words.size() / 2;
  }
  ASSERT_GT(planted, 30u);
  for (const std::string loss : {"", "--loss tls:10"}) {
    const auto r = run_cli("average-graph --method " + GetParam() + " " + loss + " --truth " +
                           quoted(graph + ".truth") + " " + quoted(graph));
    ASSERT_EQ(r.exit_code, 0) << loss << ": " << r.err;
    const Json j = parse_json(r.out);
    EXPECT_EQ(j["outlier_edges"].n, static_cast<double>(planted)) << loss;
    EXPECT_TRUE(j["converged"].b) << loss;
    EXPECT_LT(j["truth"]["max_deg"].n, 3.0) << loss << ": the outliers did not pull the answer";
  }
  const auto tight = run_cli("average-graph --method " + GetParam() + " --loss tls:0.5 " + quoted(graph));
  ASSERT_EQ(tight.exit_code, 0) << tight.err;
  EXPECT_GT(parse_json(tight.out)["outlier_edges"].n, 2.0 * planted);
}

INSTANTIATE_TEST_SUITE_P(Registry, EveryGlobalRobustMethod, ::testing::ValuesIn(global_robust_method_names()),
                         test_name);

// ---- help, usage, exit codes ----

TEST(CliAverageGraph, HelpListsTheRegistryAndTheGraphFormats) {
  const auto r = run_cli("average-graph --help");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const auto& m : rotkit::graph::graph_methods()) {
    EXPECT_NE(r.out.find(m.name), std::string::npos) << m.name;
    EXPECT_NE(r.out.find(m.summary), std::string::npos) << m.name;
  }
  // The option table's line, not the usage line's [--format FMT].
  const std::size_t format_line = r.out.find("\n  --format FMT");
  ASSERT_NE(format_line, std::string::npos) << r.out;
  const std::string line = r.out.substr(format_line + 1, r.out.find('\n', format_line + 1) - format_line - 1);
  for (const auto& f : rotkit::data::file_formats()) {
    EXPECT_EQ(line.find(std::string(" ") + f.name) != std::string::npos, f.traits.relative_rotations) << f.name << ": "
                                                                                                     << line;
  }
  EXPECT_NE(run_cli("--help").out.find("average-graph"), std::string::npos);
}

TEST(CliAverageGraph, UsageErrorsAreExitTwoAndNameTheChoices) {
  const std::string dir = scratch_dir("graph_usage");
  const std::string graph = generate_graph(dir, 5, 6, 1.0, 1);
  struct Case {
    std::string args, expect;
  };
  std::string every_method;
  for (const auto& m : rotkit::graph::graph_methods()) every_method += std::string(m.name) + " ";
  const std::vector<Case> cases = {
      {"--method nope", "--method must be"},
      {"--method spanning-tree --loss cauchy:5", "--loss applies to the robust methods"},
      {"--method l1-irls --loss nope:3", "--loss:"},
      {"--method spanning-tree --format tum", "not a graph format"},
      {"--method spanning-tree --format nope", "unknown format"},
      {"--method spanning-tree --truth-format g2o", "--truth-format applies to --truth"},
      {"--method spanning-tree --to-format csv", "--to-format applies to -o"},
      {"--method spanning-tree -o " + quoted(dir + "/x.csv") + " --to-format kitti", "cannot say which view a row is"},
      {"--method spanning-tree --anchor 1.5", "--anchor"},
      {"--method spanning-tree --order zyxw", "--order"},
      {"--method spanning-tree --no-such-option", "--no-such-option"},
      {"--method spanning-tree -o ''", "-o needs a file name"},
  };
  for (const Case& c : cases) {
    const auto r = run_cli("average-graph " + c.args + " " + quoted(graph));
    EXPECT_EQ(r.exit_code, 2) << c.args << ": " << r.err;
    EXPECT_NE(r.err.find(c.expect), std::string::npos) << c.args << ": " << r.err;
    EXPECT_EQ(r.err.find("internal error"), std::string::npos) << r.err;
    EXPECT_TRUE(r.out.empty()) << c.args << ": " << r.out;
  }
  // The unknown method's message lists the registry, every name of it.
  const auto r = run_cli("average-graph --method nope " + quoted(graph));
  for (const auto& m : rotkit::graph::graph_methods()) EXPECT_NE(r.err.find(m.name), std::string::npos) << r.err;
  EXPECT_FALSE(rotkit_test::directory_entries(dir).count("x.csv"));
}

// ---- the JSON against an independent computation ----

// The chordal cost sum kappa ||R_j - R_i R_ij||_F^2 with kappa = 6 / tr(Omega^-1)
// (SE-Sync's 3 / (2 tr(Omega_g2o^-1))), and the residual angles, recomputed
// from the -o rotations and the file's edges.
TEST(CliAverageGraph, SummaryAgreesWithTheRotationsItWrote) {
  const std::string dir = scratch_dir("graph_summary");
  const std::string graph = generate_graph(dir, 40, 120, 3.0, 11);
  const std::string out = dir + "/r.csv";
  const auto r = run_cli("average-graph --method spanning-tree -o " + quoted(out) + " " + quoted(graph));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Json j = parse_json(r.out);
  for (const char* key : {"method", "format", "views", "edges", "components", "cost", "chordal_cost", "certified",
                          "lambda_min", "suboptimality_bound", "iterations", "converged", "seconds", "read_seconds",
                          "outlier_edges", "edge_residual_deg", "unsolved_views", "warnings", "per_component"}) {
    EXPECT_TRUE(j.has(key)) << key << " in " << r.out;
  }
  EXPECT_EQ(j["format"].s, "g2o");
  EXPECT_GE(j["seconds"].n, 0);
  const auto solved = read_output(out, rotkit::data::file_format("csv"));
  ASSERT_EQ(solved.size(), 40u);

  const rotkit::ViewGraph edges = rotkit::data::read_view_graph(graph, "g2o");
  ASSERT_EQ(edges.edges.size(), 120u);
  double cost = 0;
  std::vector<double> residual_deg;
  int over_5_deg = 0;
  for (const auto& e : edges.edges) {
    const double kappa = 6.0 / e.information.inverse().trace();
    const Eigen::Matrix3d Ri = solved.at(e.from).toRotationMatrix(), Rj = solved.at(e.to).toRotationMatrix();
    cost += kappa * (Rj - Ri * e.rotation.toRotationMatrix()).squaredNorm();
    // |log(R_ij^T R_i^T R_j)| from the chordal distance: 2 asin(||.||_F / (2 sqrt 2)).
    const double chord = (Ri * e.rotation.toRotationMatrix() - Rj).norm();
    residual_deg.push_back(2 * std::asin(std::min(1.0, chord / (2 * std::sqrt(2.0)))) / rotkit::kRadiansPerDegree);
    over_5_deg += residual_deg.back() > 5.0;
  }
  EXPECT_NEAR(j["chordal_cost"].n, cost, 1e-9 * cost);
  EXPECT_NEAR(j["cost"].n, cost, 1e-9 * cost) << "spanning-tree's objective is the chordal cost";
  EXPECT_NEAR(j["edge_residual_deg"]["max"].n, *std::max_element(residual_deg.begin(), residual_deg.end()), 1e-7);
  double sum2 = 0;
  for (double x : residual_deg) sum2 += x * x;
  EXPECT_NEAR(j["edge_residual_deg"]["rms"].n, std::sqrt(sum2 / 120), 1e-7);
  std::sort(residual_deg.begin(), residual_deg.end());
  EXPECT_NEAR(j["edge_residual_deg"]["median"].n, 0.5 * (residual_deg[59] + residual_deg[60]), 1e-7);
  EXPECT_EQ(j["outlier_edges"].n, over_5_deg) << "the non-robust methods flag residuals over 5 degrees";
}

// ---- components, unsolved views, anchor ----

TEST(CliAverageGraph, DisconnectedGraphIsSolvedPerComponentWithAWarning) {
  const std::string dir = scratch_dir("graph_components");
  std::mt19937_64 rng(5);
  std::map<long long, Eigen::Quaterniond> truth;
  for (long long id : {3, 10, 11, 20, 21, 22, 99}) truth[id] = rotkit::uniform_rotation(rng);
  std::string file;
  for (const auto& [id, q] : truth) file += g2o_vertex(id, q);  // vertex estimates: not used as truth here
  // Components {3, 10, 11} and {20, 21, 22}; 99 in no edge.
  for (auto [i, k] : std::vector<std::pair<long long, long long>>{{3, 10}, {10, 11}, {11, 3}, {21, 20}, {22, 21}}) {
    file += g2o_edge(i, k, between(truth[i], truth[k]));
  }
  write_file(dir + "/g.g2o", file);
  const std::string out = dir + "/r.g2o";
  const auto r = run_cli("average-graph --method spanning-tree -o " + quoted(out) + " --to-format g2o " +
                         quoted(dir + "/g.g2o"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("warning: the graph is disconnected"), std::string::npos) << r.err;
  const Json j = parse_json(r.out);
  EXPECT_EQ(j["components"].n, 2);
  EXPECT_EQ(j["views"].n, 6);
  ASSERT_EQ(j["unsolved_views"].items.size(), 1u);
  EXPECT_EQ(j["unsolved_views"][0].n, 99);
  ASSERT_EQ(j["per_component"].items.size(), 2u);
  EXPECT_EQ(j["per_component"][0]["anchor"].n, 3);
  EXPECT_EQ(j["per_component"][1]["anchor"].n, 20);
  EXPECT_EQ(j["per_component"][0]["views"].n, 3);
  EXPECT_EQ(j["per_component"][1]["edges"].n, 2);
  EXPECT_GE(j["warnings"].items.size(), 1u);

  const auto solved = read_output(out, rotkit::data::file_format("g2o"));
  EXPECT_EQ(solved.size(), 6u);
  EXPECT_EQ(solved.count(99), 0u) << "a view in no edge gets no rotation";
  // Each anchor is the identity; within a component the relative rotations are the truth's.
  EXPECT_LT(angle(solved.at(3), Eigen::Quaterniond::Identity()), 1e-15);
  EXPECT_LT(angle(solved.at(20), Eigen::Quaterniond::Identity()), 1e-15);
  for (auto [i, k] : std::vector<std::pair<long long, long long>>{{3, 11}, {10, 11}, {20, 22}, {21, 22}}) {
    EXPECT_LT(angle(between(solved.at(i), solved.at(k)), between(truth[i], truth[k])), 1e-12) << i << " " << k;
  }
}

// Gauge: --anchor moves the identity to that view and changes nothing else
// (R_i^T R_j are the same).
TEST(CliAverageGraph, AnchorFixesTheGaugeAndNothingElse) {
  const std::string dir = scratch_dir("graph_anchor");
  const std::string graph = generate_graph(dir, 12, 30, 2.0, 3);
  const auto a = run_cli("average-graph --method spanning-tree -o " + quoted(dir + "/a.csv") + " " + quoted(graph));
  const auto b = run_cli("average-graph --method spanning-tree --anchor 7 -o " + quoted(dir + "/b.csv") + " " +
                         quoted(graph));
  ASSERT_EQ(a.exit_code, 0) << a.err;
  ASSERT_EQ(b.exit_code, 0) << b.err;
  EXPECT_EQ(parse_json(b.out)["per_component"][0]["anchor"].n, 7);
  const auto ra = read_output(dir + "/a.csv", rotkit::data::file_format("csv"));
  const auto rb = read_output(dir + "/b.csv", rotkit::data::file_format("csv"));
  EXPECT_LT(angle(ra.at(0), Eigen::Quaterniond::Identity()), 1e-15);
  EXPECT_LT(angle(rb.at(7), Eigen::Quaterniond::Identity()), 1e-15);
  for (int i = 0; i < 12; ++i) {
    EXPECT_LT(angle(between(ra.at(i), ra.at(5)), between(rb.at(i), rb.at(5))), 1e-12) << i;
  }
  EXPECT_NEAR(parse_json(a.out)["chordal_cost"].n, parse_json(b.out)["chordal_cost"].n,
              1e-9 * parse_json(a.out)["chordal_cost"].n);
  // An anchor in no edge is bad input.
  const auto bad = run_cli("average-graph --method spanning-tree --anchor 1000 " + quoted(graph));
  EXPECT_EQ(bad.exit_code, 2) << bad.err;
  EXPECT_NE(bad.err.find("anchor view 1000 is in no edge"), std::string::npos) << bad.err;
}

// ---- -o: every format that can say which view a row is, read back ----

TEST(CliAverageGraph, OutputRoundTripsInEveryFormatThatHoldsViewIds) {
  const std::string dir = scratch_dir("graph_roundtrip");
  // Ids far apart and large (2^40 + 3): kept end to end.
  std::mt19937_64 rng(9);
  const std::vector<long long> ids = {5, 17, 1099511627779LL, 4000000000LL, 6};
  std::map<long long, Eigen::Quaterniond> truth;
  for (long long id : ids) truth[id] = rotkit::uniform_rotation(rng);
  std::string file;
  for (std::size_t k = 0; k + 1 < ids.size(); ++k) file += g2o_edge(ids[k], ids[k + 1], between(truth[ids[k]], truth[ids[k + 1]]));
  file += g2o_edge(ids[0], ids[4], between(truth[ids[0]], truth[ids[4]]));
  write_file(dir + "/g.g2o", file);

  const auto reference = run_cli("average-graph --method spanning-tree -o " + quoted(dir + "/ref.csv") + " " +
                                 quoted(dir + "/g.g2o"));
  ASSERT_EQ(reference.exit_code, 0) << reference.err;
  const auto expected = read_output(dir + "/ref.csv", rotkit::data::file_format("csv"));
  ASSERT_EQ(expected.size(), ids.size());
  for (long long id : ids) {
    EXPECT_LT(angle(between(expected.at(5), expected.at(id)), between(truth[5], truth[id])), 1e-12) << id;
  }
  int formats = 0;
  for (const auto& f : rotkit::data::file_formats(rotkit::data::FormatUse::write_rotations)) {
    if (!carries_view_ids(f.traits)) continue;
    ++formats;
    const std::string out = dir + "/out." + f.name;
    const auto r = run_cli("average-graph --method spanning-tree -o " + quoted(out) + " --to-format " + f.name + " " +
                           quoted(dir + "/g.g2o"));
    ASSERT_EQ(r.exit_code, 0) << f.name << ": " << r.err;
    const auto back = read_output(out, f);
    ASSERT_EQ(back.size(), expected.size()) << f.name;
    for (const auto& [id, q] : expected) {
      ASSERT_TRUE(back.count(id)) << f.name << ": id " << id;
      EXPECT_LT(angle(back.at(id), q), 1e-14) << f.name << ": id " << id;
    }
  }
  EXPECT_GE(formats, 5) << "csv, tum, euroc, colmap, g2o and toro at least";
  // csv in xyzw order: the same rotations.
  const auto xyzw = run_cli("average-graph --method spanning-tree --order xyzw -o " + quoted(dir + "/x.csv") + " " +
                            quoted(dir + "/g.g2o"));
  ASSERT_EQ(xyzw.exit_code, 0) << xyzw.err;
  const auto rows = rotkit_test::parse_csv(read_file(dir + "/x.csv"));
  ASSERT_EQ(rows.size(), expected.size());
  for (const auto& row : rows) {
    ASSERT_EQ(row.size(), 5u);
    const Eigen::Quaterniond q(row[4], row[1], row[2], row[3]);
    EXPECT_LT(angle(q, expected.at(static_cast<long long>(row[0]))), 1e-14);
  }
}

TEST(CliAverageGraph, IdsAFormatCannotHoldAreRefusedNotRenumbered) {
  const std::string dir = scratch_dir("graph_ids");
  // 2^53 + 1: no double holds it, so no time column can.
  const long long huge = 9007199254740993LL;
  write_file(dir + "/g.g2o", g2o_edge(1, huge, rotkit::quat_from_rotvec(Eigen::Vector3d(0.1, 0, 0))));
  const auto csv = run_cli("average-graph --method spanning-tree -o " + quoted(dir + "/r.csv") + " " +
                           quoted(dir + "/g.g2o"));
  EXPECT_EQ(csv.exit_code, 2) << csv.err;
  EXPECT_NE(csv.err.find("9007199254740993"), std::string::npos) << csv.err;
  EXPECT_FALSE(rotkit_test::directory_entries(dir).count("r.csv"));
  // An id field keeps it.
  const auto g2o = run_cli("average-graph --method spanning-tree -o " + quoted(dir + "/r.g2o") + " --to-format g2o " +
                           quoted(dir + "/g.g2o"));
  ASSERT_EQ(g2o.exit_code, 0) << g2o.err;
  const auto back = read_output(dir + "/r.g2o", rotkit::data::file_format("g2o"));
  EXPECT_EQ(back.count(huge), 1u);
}

// Needs the graph readers' int64 ids (negative ones included), which the
// first version of rotkit::data refuses.
TEST(CliAverageGraph, NegativeIdsAreKeptWhereTheFormatCanHoldThemAndRefusedElsewhere) {
  const std::string dir = scratch_dir("graph_negative_ids");
  const Eigen::Quaterniond q = rotkit::quat_from_rotvec(Eigen::Vector3d(0.1, 0.2, -0.3));
  write_file(dir + "/g.g2o", g2o_edge(-7, 4, q) + g2o_edge(4, -2, q));
  const auto csv = run_cli("average-graph --method spanning-tree -o " + quoted(dir + "/r.csv") + " " +
                           quoted(dir + "/g.g2o"));
  ASSERT_EQ(csv.exit_code, 0) << csv.err;
  EXPECT_EQ(parse_json(csv.out)["per_component"][0]["anchor"].n, -7);
  const auto back = read_output(dir + "/r.csv", rotkit::data::file_format("csv"));
  ASSERT_EQ(back.size(), 3u);
  EXPECT_LT(angle(back.at(-7), Eigen::Quaterniond::Identity()), 1e-15);
  EXPECT_LT(angle(back.at(4), q), 1e-15);
  EXPECT_LT(angle(back.at(-2), q * q), 1e-15);
  // rotkit::data's id-field writers take ids >= 0: refused, never renumbered.
  const auto g2o = run_cli("average-graph --method spanning-tree --to-format g2o -o " + quoted(dir + "/r.g2o") + " " +
                           quoted(dir + "/g.g2o"));
  EXPECT_EQ(g2o.exit_code, 2) << g2o.err;
  EXPECT_NE(g2o.err.find("negative view id -7"), std::string::npos) << g2o.err;
  EXPECT_FALSE(rotkit_test::directory_entries(dir).count("r.g2o"));
}

// ---- truth ----

// The alignment minimizes the summed error over the global rotation, so the
// mean error can only be at most the mean error in the anchor's gauge (where
// the generator's node 0 and the answer's anchor 0 are both the identity).
TEST(CliAverageGraphTruth, GeneratedTruthAndItsVerticesAndEdgesGiveTheSameErrors) {
  const std::string dir = scratch_dir("graph_truth");
  const std::string graph = generate_graph(dir, 25, 70, 2.0, 4);
  const std::string out = dir + "/r.csv";
  const auto r = run_cli("average-graph --method spanning-tree --truth " + quoted(graph + ".truth") + " -o " +
                         quoted(out) + " " + quoted(graph));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Json j = parse_json(r.out);
  ASSERT_TRUE(j.has("truth")) << r.out;
  const Json& t = j["truth"];
  EXPECT_EQ(t["format"].s, "truth");
  EXPECT_EQ(t["views"].n, 25);
  EXPECT_EQ(t["missing_in_truth"].n, 0);
  EXPECT_EQ(t["unsolved"].n, 0);
  const auto truth = generated_truth(graph);
  const auto solved = read_output(out, rotkit::data::file_format("csv"));
  double mean_anchor_gauge = 0, max_anchor_gauge = 0;
  for (const auto& [id, q] : truth) {
    const double e = angle(solved.at(id), q) / rotkit::kRadiansPerDegree;
    mean_anchor_gauge += e / 25;
    max_anchor_gauge = std::max(max_anchor_gauge, e);
  }
  EXPECT_GT(t["mean_deg"].n, 0);
  EXPECT_LE(t["mean_deg"].n, mean_anchor_gauge + 1e-9);
  EXPECT_LE(t["median_deg"].n, t["max_deg"].n);
  EXPECT_LE(t["mean_deg"].n, t["rms_deg"].n + 1e-12);
  EXPECT_LE(t["rms_deg"].n, t["max_deg"].n + 1e-12);

  // The same truth as g2o vertices, and as noise-free edges only (chained).
  std::string vertices, edges;
  for (const auto& [id, q] : truth) vertices += g2o_vertex(id, q);
  for (const auto& e : rotkit::data::read_view_graph(graph, "g2o").edges) {
    edges += g2o_edge(e.from, e.to, between(truth.at(e.from), truth.at(e.to)));
  }
  write_file(dir + "/truth_vertices.g2o", vertices);
  write_file(dir + "/truth_edges.g2o", edges);
  for (const auto& [file, from] : std::vector<std::pair<std::string, std::string>>{
           {"truth_vertices.g2o", "vertices"}, {"truth_edges.g2o", "chained edges"}}) {
    const auto v = run_cli("average-graph --method spanning-tree --truth " + quoted(dir + "/" + file) + " " +
                           quoted(graph));
    ASSERT_EQ(v.exit_code, 0) << file << ": " << v.err;
    const Json tv = parse_json(v.out)["truth"];
    EXPECT_EQ(tv["from"].s, from);
    EXPECT_EQ(tv["format"].s, "g2o");
    for (const char* key : {"mean_deg", "median_deg", "rms_deg", "max_deg"}) {
      EXPECT_NEAR(tv[key].n, t[key].n, 1e-9) << file << " " << key;
    }
  }
  // The -o file itself as the truth: zero error.
  const auto self = run_cli("average-graph --method spanning-tree --truth " + quoted(out) + " --truth-format csv " +
                            quoted(graph));
  ASSERT_EQ(self.exit_code, 0) << self.err;
  EXPECT_LT(parse_json(self.out)["truth"]["max_deg"].n, 1e-9);
}

TEST(CliAverageGraphTruth, BadTruthIsExitTwoNamingTheFile) {
  const std::string dir = scratch_dir("graph_truth_bad");
  const std::string graph = generate_graph(dir, 5, 6, 1.0, 2);
  write_file(dir + "/a.truth", "nodes 5\nvertex 0 1 0 0\n");
  write_file(dir + "/b.truth", "nodes 5\n");
  write_file(dir + "/c.truth", "vertex x 1 0 0 0\n");
  for (const auto& [file, expect] : std::vector<std::pair<std::string, std::string>>{
           {"a.truth", "a.truth: vertex entry 1: expected `vertex id w x y z`"},
           {"b.truth", "b.truth: no `vertex id w x y z` lines"},
           {"c.truth", "c.truth: vertex entry 1: view id 'x'"},
           {"missing.truth", "missing.truth: cannot read: " + std::string(std::strerror(ENOENT))}}) {
    const auto r = run_cli("average-graph --method spanning-tree -o " + quoted(dir + "/r.csv") + " --truth " +
                           quoted(dir + "/" + file) + " " + quoted(graph));
    EXPECT_EQ(r.exit_code, 2) << file << ": " << r.err;
    EXPECT_NE(r.err.find(expect), std::string::npos) << file << ": " << r.err;
  }
  const auto kitti = run_cli("average-graph --method spanning-tree --truth x --truth-format kitti " + quoted(graph));
  EXPECT_EQ(kitti.exit_code, 2);
  EXPECT_NE(kitti.err.find("holds no view ids"), std::string::npos) << kitti.err;
  EXPECT_FALSE(rotkit_test::directory_entries(dir).count("r.csv"));
}

// sphere2500 (TORO): its ground-truth file is the same graph with noise-free
// edges and no vertices, so the truth is the chained edges.
TEST(CliAverageGraphTruth, Sphere2500AgainstItsToroGroundTruth) {
  const std::string data = std::string(ROTKIT_SHARED_DATA_DIR) + "/pose-graphs/";
  struct stat st;
  if (::stat((data + "sphere2500_toro.txt").c_str(), &st) != 0 ||
      ::stat((data + "sphere2500_toro_groundtruth.txt").c_str(), &st) != 0) {
    GTEST_SKIP() << "sphere2500_toro.txt / sphere2500_toro_groundtruth.txt not found under " << data;
  }
  const auto r = run_cli("average-graph --method spanning-tree --format toro --truth " +
                         quoted(data + "sphere2500_toro_groundtruth.txt") + " " + quoted(data + "sphere2500_toro.txt"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Json j = parse_json(r.out);
  EXPECT_EQ(j["views"].n, 2500);
  EXPECT_EQ(j["edges"].n, 4949);
  EXPECT_EQ(j["truth"]["from"].s, "chained edges");
  EXPECT_EQ(j["truth"]["views"].n, 2500);
  EXPECT_TRUE(std::isfinite(j["truth"]["mean_deg"].n));
  EXPECT_GT(j["truth"]["max_deg"].n, 0);
  EXPECT_EQ(r.err.find("not noise-free"), std::string::npos) << "TORO's truth edges chain consistently: " << r.err;
}

// ---- bad input: exit 2, FILE:LINE, no output file ----

TEST(CliAverageGraph, BadInputIsExitTwoWithFileAndLine) {
  const std::string dir = scratch_dir("graph_bad");
  const Eigen::Quaterniond q = rotkit::quat_from_rotvec(Eigen::Vector3d(0.2, -0.1, 0.3));
  const std::string v = g2o_vertex(0) + g2o_vertex(1);
  struct Case {
    std::string name, text, format, expect;
  };
  const std::vector<Case> cases = {
      {"unknown_vertex.g2o", v + g2o_edge(0, 1, q) + g2o_edge(1, 2, q), "g2o", ":4: edge 1 -> 2 names "},
      {"self_loop.g2o", v + g2o_edge(0, 1, q) + g2o_edge(1, 1, q), "g2o", ":4: edge 1 -> 1 is a self-loop"},
      {"nan.g2o", v + "EDGE_SE3:QUAT 0 1 0 0 0 nan 0 0 1 1 0 0 0 0 0 1 0 0 0 0 1 0 0 0 1 0 0 1 0 1\n", "g2o", ":3:"},
      {"zero_quaternion.g2o", v + "EDGE_SE3:QUAT 0 1 0 0 0 0 0 0 0 1 0 0 0 0 0 1 0 0 0 0 1 0 0 0 1 0 0 1 0 1\n", "g2o",
       ":3:"},
      {"no_edges.g2o", v, "g2o", ":2: no edges"},
      {"empty.g2o", "", "g2o", ": the file is empty: no edges"},
      {"garbage.g2o", v + "EDGE_SE3:QUAT 0 1 zero\n", "g2o", ":3:"},
      // 1DSfM EGs.txt rows: i j R (9, row-major) t (3); a reflection is no rotation.
      {"reflection.txt", "0 1 1 0 0 0 1 0 0 0 -1 0 0 1\n", "egs", ":1:"},
      {"not_orthonormal.txt", "0 1 1 0 0 0 1 0 0 0.5 1 0 0 1\n", "egs", ":1:"},
  };
  for (const Case& c : cases) {
    const std::string path = dir + "/" + c.name;
    write_file(path, c.text);
    const auto r = run_cli("average-graph --method spanning-tree --format " + c.format + " -o " +
                           quoted(dir + "/out.csv") + " " + quoted(path));
    EXPECT_EQ(r.exit_code, 2) << c.name << ": " << r.err;
    EXPECT_NE(r.err.find(path + c.expect), std::string::npos) << c.name << ": " << r.err;
    EXPECT_EQ(r.err.find("internal error"), std::string::npos) << r.err;
    EXPECT_TRUE(r.out.empty()) << c.name;
  }
  EXPECT_FALSE(rotkit_test::directory_entries(dir).count("out.csv")) << "no output file after bad input";
}

TEST(CliAverageGraph, OutputIntoAMissingFolderIsAClearErrorBeforeAnyWork) {
  const std::string dir = scratch_dir("graph_out_missing");
  const std::string graph = generate_graph(dir, 5, 6, 1.0, 1);
  const std::string missing = dir + "/no/such/folder/r.csv";
  const auto r = run_cli("average-graph --method spanning-tree -o " + quoted(missing) + " " + quoted(graph));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find(missing + ": cannot write: " + std::strerror(ENOENT)), std::string::npos) << r.err;
  EXPECT_TRUE(r.out.empty()) << "no summary when the output cannot be written";
  const auto in = run_cli("average-graph --method spanning-tree " + quoted(dir + "/absent.g2o"));
  EXPECT_EQ(in.exit_code, 2);
  EXPECT_NE(in.err.find(dir + "/absent.g2o: cannot read: " + std::strerror(ENOENT)), std::string::npos) << in.err;
}

// ---- standard input, progress, covariance ----

// Needs the one-pass data::read_view_graph (standard input); the first
// version reads files twice and refuses "-".
TEST(CliAverageGraph, ReadsStandardInput) {
  const std::string dir = scratch_dir("graph_stdin");
  const std::string graph = generate_graph(dir, 10, 20, 1.0, 6);
  const auto file = run_cli("average-graph --method spanning-tree " + quoted(graph));
  const auto piped = run_cli("average-graph --method spanning-tree -", read_file(graph));
  const auto bare = run_cli("average-graph --method spanning-tree", read_file(graph));
  ASSERT_EQ(file.exit_code, 0) << file.err;
  ASSERT_EQ(piped.exit_code, 0) << piped.err;
  ASSERT_EQ(bare.exit_code, 0) << bare.err;
  EXPECT_EQ(parse_json(piped.out)["chordal_cost"].n, parse_json(file.out)["chordal_cost"].n);
  EXPECT_EQ(parse_json(bare.out)["views"].n, 10);
  const auto both = run_cli("average-graph --method spanning-tree --truth - -", read_file(graph));
  EXPECT_EQ(both.exit_code, 2);
  EXPECT_NE(both.err.find("cannot both be standard input"), std::string::npos) << both.err;
}

TEST(CliAverageGraph, ProgressOnStandardErrorOnlyForLargeGraphs) {
  const std::string dir = scratch_dir("graph_progress");
  const std::string small = generate_graph(dir, 10, 20, 1.0, 1);
  const auto quiet = run_cli("average-graph --method spanning-tree " + quoted(small));
  ASSERT_EQ(quiet.exit_code, 0) << quiet.err;
  EXPECT_TRUE(quiet.err.empty()) << quiet.err;
  // Just over 1e5 edges.
  const std::string large = generate_graph(dir, 2000, 100001, 1.0, 1);
  const auto loud = run_cli("average-graph --method spanning-tree " + quoted(large));
  ASSERT_EQ(loud.exit_code, 0) << loud.err;
  EXPECT_NE(loud.err.find("rotkit average-graph: read 100001 edges"), std::string::npos) << loud.err;
  EXPECT_EQ(parse_json(loud.out)["edges"].n, 100001);
}

// A noise-free chain 0 - 1 - 2 - 3 with information w I on each edge: view k's
// covariance (anchor 0 fixed, Gauss-Newton at the truth) is k / w I, whatever
// the rotations (each edge adds an independent right-tangent error, moved by
// an orthogonal adjoint).
TEST(CliAverageGraph, CovarianceOfAChainIsTheSumOfItsEdges) {
  const std::string dir = scratch_dir("graph_covariance");
  std::mt19937_64 rng(2);
  std::vector<Eigen::Quaterniond> truth;
  for (int k = 0; k < 4; ++k) truth.push_back(k == 0 ? Eigen::Quaterniond::Identity() : rotkit::uniform_rotation(rng));
  const double w = 400.0;  // (0.05 rad)^-2
  std::string file;
  for (int k = 0; k < 3; ++k) file += g2o_edge(k, k + 1, between(truth[k], truth[k + 1]), w);
  write_file(dir + "/chain.g2o", file);
  const auto r = run_cli("average-graph --method spanning-tree --covariance " + quoted(dir + "/chain.g2o"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Json j = parse_json(r.out);
  ASSERT_TRUE(j.has("covariance")) << r.out;
  ASSERT_EQ(j["covariance"].items.size(), 4u);
  for (int k = 0; k < 4; ++k) {
    const Json& c = j["covariance"][static_cast<std::size_t>(k)];
    EXPECT_EQ(c["id"].n, k);
    const std::vector<double> m = c["matrix"].numbers();
    ASSERT_EQ(m.size(), 9u);
    for (int e = 0; e < 9; ++e) {
      EXPECT_NEAR(m[static_cast<std::size_t>(e)], e % 4 == 0 ? k / w : 0.0, 1e-12) << "view " << k << " entry " << e;
    }
  }
  const auto without = run_cli("average-graph --method spanning-tree " + quoted(dir + "/chain.g2o"));
  EXPECT_FALSE(parse_json(without.out).has("covariance"));
}

// ---- the README's section runs as written ----

TEST(CliAverageGraph, ReadmeExamplesRun) {
  std::ifstream in(std::string(ROTKIT_SOURCE_DIR) + "/README.md");
  ASSERT_TRUE(in) << "README.md not found";
  std::string text, script;
  bool in_section = false, in_block = false;
  while (std::getline(in, text)) {
    if (text.rfind("## ", 0) == 0) {
      if (in_section) break;
      in_section = text == "## Multiple rotation averaging";
      continue;
    }
    if (!in_section) continue;
    if (text.rfind("```", 0) == 0) {
      if (in_block) break;
      in_block = text == "```sh";
      continue;
    }
    if (in_block) script += text + "\n";
  }
  ASSERT_FALSE(script.empty()) << "no ```sh block under '## Multiple rotation averaging' in README.md";
  const std::string dir = scratch_dir("graph_readme");
  std::string bin = ROTKIT_CLI_PATH;
  bin = bin.substr(0, bin.rfind('/'));
  write_file(dir + "/run.sh", "set -eu\ncd '" + dir + "'\nexport PATH='" + bin + "':\"$PATH\"\n" + script);
  const int status = std::system(("bash '" + dir + "/run.sh' > '" + dir + "/out.txt' 2>&1").c_str());
  EXPECT_EQ(WIFEXITED(status) ? WEXITSTATUS(status) : -1, 0) << read_file(dir + "/out.txt");
}

}  // namespace
