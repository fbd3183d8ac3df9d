// The command line's conventions (issue 17, items 3, 5, 8, 9): --version,
// `rotkit help COMMAND`, `--`, `-o -`, option suggestions, the reasons of
// file errors, one --tolerance rule for every command that reads rotations,
// skipped rows reported, shortest round-trip numbers, inlier statistics.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <regex>
#include <set>
#include <string>
#include <vector>

#include "cli_runner.h"
#include "rotkit/core/core.h"

using rotkit_test::read_file;
using rotkit_test::run_cli;
using rotkit_test::scratch_dir;
using rotkit_test::write_file;

using rotkit_test::json_number;

namespace {

// The commands that read rotations, each with an input it accepts.
struct Reader {
  std::string command;  // before the input
  std::string input;    // on standard input
};

const std::vector<Reader>& rotation_readers() {
  static const std::vector<Reader> readers = {
      {"average", "1,0,0,0\n"},
      {"convert --from quat --to rotvec", "1,0,0,0\n"},
      {"interpolate --steps 2", "1,0,0,0\n0,1,0,0\n"},
      {"average-graph --method spanning-tree", "EDGE_SE3:QUAT 0 1 0 0 0 0 0 0 1 1 0 0 0 0 0 1 0 0 0 0 1 0 0 0 1 0 0 1 0 1\n"},
      {"evaluate - /dev/null", ""},  // help only
      {"still-segments", ""},        // help only
  };
  return readers;
}

// Every number token of a text (JSON or CSV): what the writers printed.
std::vector<std::string> number_tokens(const std::string& text) {
  static const std::regex number(R"((^|[^A-Za-z0-9_.])(-?[0-9]+(\.[0-9]+)?([eE][-+]?[0-9]+)?))");
  std::vector<std::string> out;
  for (auto it = std::sregex_iterator(text.begin(), text.end(), number); it != std::sregex_iterator(); ++it) {
    out.push_back((*it)[2].str());
  }
  return out;
}

// Significant digits of a decimal text (mantissa without sign, point, leading
// and trailing zeros).
std::size_t significant_digits(const std::string& text) {
  const std::string mantissa = text.substr(0, text.find_first_of("eE"));
  std::string digits;
  for (char c : mantissa) {
    if (c >= '0' && c <= '9') digits += c;
  }
  digits.erase(0, std::min(digits.find_first_not_of('0'), digits.size()));
  while (!digits.empty() && digits.back() == '0') digits.pop_back();
  return std::max<std::size_t>(digits.size(), 1);
}

// printf's text of `v` with the fewest significant digits that read back (the reference).
std::string shortest_printf(double v) {
  char buf[40];
  for (int p = 1; p <= 17; ++p) {
    std::snprintf(buf, sizeof buf, "%.*g", p, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

// Every number of `text` is the shortest text of its value, and none is -0.
void expect_shortest_numbers(const std::string& text, const std::string& what) {
  const std::vector<std::string> tokens = number_tokens(text);
  ASSERT_FALSE(tokens.empty()) << what << ": no numbers in " << text;
  for (const std::string& t : tokens) {
    const double v = std::strtod(t.c_str(), nullptr);
    EXPECT_FALSE(v == 0.0 && t[0] == '-') << what << ": -0 in " << text;
    // Never longer than printf's shortest, never more digits than it (to_chars
    // may write 100 for 1e+02).
    const std::string reference = shortest_printf(v);
    EXPECT_LE(t.size(), reference.size()) << what << ": " << t << " is longer than " << reference;
    if (t.find_first_of(".eE") != std::string::npos) {  // a whole number in fixed notation shows every digit
      EXPECT_LE(significant_digits(t), significant_digits(reference)) << what << ": " << t << " vs " << reference;
    }
  }
}

std::string project_version() {
  std::ifstream in(std::string(ROTKIT_SOURCE_DIR) + "/CMakeLists.txt");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::smatch m;
  if (!std::regex_search(text, m, std::regex(R"(project\(rotkit\s+VERSION\s+([0-9.]+))"))) return "";
  return m[1].str();
}

std::string quat_rows(const std::vector<Eigen::Quaterniond>& qs, int decimals) {
  std::string s;
  char buf[200];
  for (const auto& q : qs) {
    std::snprintf(buf, sizeof buf, "%.*f,%.*f,%.*f,%.*f\n", decimals, q.w(), decimals, q.x(), decimals, q.y(),
                  decimals, q.z());
    s += buf;
  }
  return s;
}


std::vector<double> json_array(const std::string& json, const std::string& key) {
  std::vector<double> out;
  const auto at = json.find("\"" + key + "\": [");
  if (at == std::string::npos) return out;
  const std::size_t open = at + key.size() + 4;  // the '['
  const bool nested = json.compare(open + 1, 1, "[") == 0;  // a matrix: [[...], [...]]
  const auto end = json.find(nested ? "]]" : "]", open);
  for (const std::string& t : number_tokens(json.substr(open, end - open))) {
    out.push_back(std::strtod(t.c_str(), nullptr));
  }
  return out;
}

// ---- item 9: --version, help, --, option suggestions, -o -, reasons ----------------

TEST(CliConventions, VersionIsTheProjectVersion) {
  const std::string version = project_version();
  ASSERT_FALSE(version.empty()) << "no project(rotkit VERSION ...) in CMakeLists.txt";
  const auto r = run_cli("--version");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out, "rotkit " + version + "\n");
}

TEST(CliConventions, HelpCommandIsCommandDashDashHelp) {
  for (const char* command : {"still-segments", "average", "average-graph", "fit", "convert", "interpolate", "generate",
                              "evaluate", "bench"}) {
    const auto a = run_cli(std::string("help ") + command);
    const auto b = run_cli(std::string(command) + " --help");
    EXPECT_EQ(a.exit_code, b.exit_code) << command;
    EXPECT_EQ(a.out, b.out) << command;
    EXPECT_EQ(a.err, b.err) << command;
  }
  const auto usage = run_cli("help");
  EXPECT_EQ(usage.exit_code, 0);
  EXPECT_NE(usage.out.find("rotkit help SUBCOMMAND"), std::string::npos) << usage.out;
  const auto unknown = run_cli("help averge");
  EXPECT_EQ(unknown.exit_code, 2);
  EXPECT_NE(unknown.err.find("did you mean average?"), std::string::npos) << unknown.err;
}

TEST(CliConventions, MistypedOptionsGetASuggestion) {
  struct Case {
    std::string args, suggestion;
  } cases[] = {
      {"average --metod karcher", "did you mean --method?"},
      {"average --tolerence 1e-3", "did you mean --tolerance?"},
      {"convert --from quat --too rotvec", "did you mean --to?"},
      {"interpolate --step 3", "did you mean --steps?"},
      {"fit --no-translatoin", "did you mean --no-translation?"},
      {"generate orientations --sed 1 -o x", "did you mean --seed?"},
      {"average --hlep", "did you mean --help?"},
  };
  for (const Case& c : cases) {
    const auto r = run_cli(c.args, "1,0,0,0\n");
    EXPECT_EQ(r.exit_code, 2) << c.args;
    EXPECT_NE(r.err.find(c.suggestion), std::string::npos) << c.args << ": " << r.err;
  }
  // Nothing close: no guess.
  const auto far = run_cli("average --zzzzzzzz", "1,0,0,0\n");
  EXPECT_EQ(far.exit_code, 2);
  EXPECT_EQ(far.err.find("did you mean"), std::string::npos) << far.err;
  EXPECT_NE(far.err.find("unknown option '--zzzzzzzz'"), std::string::npos) << far.err;
  const auto subcommand = run_cli("averag", "");
  EXPECT_EQ(subcommand.exit_code, 2);
  EXPECT_NE(subcommand.err.find("did you mean average?"), std::string::npos) << subcommand.err;
}

TEST(CliConventions, DoubleDashEndsTheOptionsOfEveryCommand) {
  const std::string dir = scratch_dir("double_dash");
  write_file(dir + "/-q.csv", "1,0,0,0\n0,1,0,0\n");
  write_file(dir + "/-p.csv", "0 0 0 0 0 0\n1 0 0 1 0 0\n0 1 0 0 1 0\n0 0 1 0 0 1\n");
  const std::string cd = "cd '" + dir + "' && '" + ROTKIT_CLI_PATH + "' ";
  for (const std::string& args : {std::string("average --"), std::string("convert --from quat --to rotvec --"),
                                  std::string("interpolate --steps 3 --")}) {
    const int with = std::system((cd + args + " -q.csv > /dev/null 2>&1").c_str());
    EXPECT_EQ(WEXITSTATUS(with), 0) << args;
  }
  const int fit = std::system((cd + "fit -- -p.csv > /dev/null 2>&1").c_str());
  EXPECT_EQ(WEXITSTATUS(fit), 0);
  // Without --, -q.csv is an option, and the message says how to name the file.
  const auto r = run_cli("average -q.csv");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("put -- before it"), std::string::npos) << r.err;
}

TEST(CliConventions, OutputIntoAMissingFolderNamesTheFolder) {
  const std::string dir = scratch_dir("missing_folder");
  write_file(dir + "/q.csv", "1,0,0,0\n0,1,0,0\n");
  const std::string out = dir + "/no/such/out.txt";
  for (const std::string& args :
       {"average -o '" + out + "' '" + dir + "/q.csv'", "convert --from quat --to rotvec -o '" + out + "' '" + dir + "/q.csv'",
        "interpolate --steps 2 -o '" + out + "' '" + dir + "/q.csv'", "generate orientations --n 3 -o '" + out + "'",
        "average-graph --method spanning-tree -o '" + out + "' /dev/null"}) {
    const auto r = run_cli(args);
    EXPECT_EQ(r.exit_code, 2) << args << ": " << r.err;
    EXPECT_EQ(r.err.find("internal error"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("cannot write: No such file or directory (the folder " + dir + "/no does not exist)"),
              std::string::npos)
        << args << ": " << r.err;
  }
  EXPECT_EQ(rotkit_test::directory_entries(dir), std::set<std::string>{"q.csv"});
}

TEST(CliConventions, FileErrorsGiveTheSystemsReason) {
  const std::string dir = scratch_dir("file_reasons");
  const auto missing = run_cli("average '" + dir + "/missing.csv'");
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_NE(missing.err.find("missing.csv: cannot read: No such file or directory"), std::string::npos) << missing.err;
  const auto folder = run_cli("convert --from quat --to rotvec '" + dir + "'");
  EXPECT_EQ(folder.exit_code, 2);
  EXPECT_NE(folder.err.find("cannot read: Is a directory"), std::string::npos) << folder.err;
  const auto times = run_cli("evaluate --format kitti --times '" + dir + "/times.txt' a b");
  EXPECT_EQ(times.exit_code, 2);
  EXPECT_NE(times.err.find("times.txt: cannot read: No such file or directory"), std::string::npos) << times.err;
  if (::geteuid() != 0) {  // root reads anything
    write_file(dir + "/locked.csv", "1,0,0,0\n");
    ::chmod((dir + "/locked.csv").c_str(), 0);
    const auto locked = run_cli("average '" + dir + "/locked.csv'");
    EXPECT_EQ(locked.exit_code, 2);
    EXPECT_NE(locked.err.find("locked.csv: cannot read: Permission denied"), std::string::npos) << locked.err;
  }
}

TEST(CliConventions, DashOWritesToStandardOutput) {
  const std::string dir = scratch_dir("dash_o");
  // generate: the data on stdout, the truth only where --truth says.
  const auto gen = run_cli("generate orientations --n 4 --seed 3 -o -");
  ASSERT_EQ(gen.exit_code, 0) << gen.err;
  const std::string cd = "cd '" + dir + "' && '" + std::string(ROTKIT_CLI_PATH) + "' ";
  ASSERT_EQ(std::system((cd + "generate orientations --n 4 --seed 3 -o file.csv").c_str()), 0);
  EXPECT_EQ(gen.out, read_file(dir + "/file.csv"));
  EXPECT_EQ(rotkit_test::directory_entries(dir), (std::set<std::string>{"file.csv", "file.csv.truth"}));
  ASSERT_EQ(std::system((cd + "generate orientations --n 4 --seed 3 -o - --truth t.truth > /dev/null").c_str()), 0);
  EXPECT_EQ(read_file(dir + "/t.truth"), read_file(dir + "/file.csv.truth"));

  // average, convert, interpolate: -o - is standard output.
  for (const std::string& args : {std::string("average"), std::string("convert --from quat --to rotvec"),
                                  std::string("interpolate --steps 3")}) {
    const auto plain = run_cli(args, "1,0,0,0\n0,1,0,0\n");
    const auto dash = run_cli(args + " -o -", "1,0,0,0\n0,1,0,0\n");
    EXPECT_EQ(dash.exit_code, 0) << args << ": " << dash.err;
    EXPECT_EQ(dash.out, plain.out) << args;
  }

  // average-graph: the rotations on stdout, the JSON summary on stderr.
  const std::string graph = "EDGE_SE3:QUAT 0 1 0 0 0 0 0 0 1 1 0 0 0 0 0 1 0 0 0 0 1 0 0 0 1 0 0 1 0 1\n";
  const auto g = run_cli("average-graph --method spanning-tree -o -", graph);
  ASSERT_EQ(g.exit_code, 0) << g.err;
  const auto rows = rotkit_test::parse_csv(g.out);
  ASSERT_EQ(rows.size(), 2u) << g.out;
  EXPECT_EQ(rows[0], (std::vector<double>{0, 1, 0, 0, 0}));
  EXPECT_EQ(rows[1], (std::vector<double>{1, 1, 0, 0, 0}));
  EXPECT_NE(g.err.find("\"method\": \"spanning-tree\""), std::string::npos) << g.err;
}

// ---- item 5: shortest round-trip numbers, no -0 ----------------------------------

TEST(CliConventions, NumbersAreShortestRoundTripsAndNeverMinusZero) {
  // Four-decimal quaternions and a TUM timestamp keep their digits.
  const auto tum = run_cli("convert --format tum --to-format tum", "1305031098.6758 1.3563 -0.25 0 0 0 0 1\n");
  ASSERT_EQ(tum.exit_code, 0) << tum.err;
  EXPECT_NE(tum.out.find("1305031098.6758 1.3563 -0.25 0 0 0 0 1\n"), std::string::npos) << tum.out;
  const auto minus_zero = run_cli("convert --from rotvec --to quat", "-0,0,-0\n0,0,-0.5\n");
  ASSERT_EQ(minus_zero.exit_code, 0) << minus_zero.err;
  EXPECT_EQ(minus_zero.out.substr(0, minus_zero.out.find('\n')), "1,0,0,0");
  expect_shortest_numbers(minus_zero.out, "convert");

  // JSON, generated files, interpolated rows: every number shortest.
  const auto avg = run_cli("average --method cauchy", "1,0,0,0\n0.9998,0.02,0,0\n0.9998,0,0.02,0\n0,1,0,0\n");
  ASSERT_EQ(avg.exit_code, 0) << avg.err;
  expect_shortest_numbers(avg.out, "average");
  const auto gen = run_cli("generate points --n 20 --seed 4 -o -");
  ASSERT_EQ(gen.exit_code, 0) << gen.err;
  expect_shortest_numbers(gen.out.substr(gen.out.find('\n') + 1), "generate points");
  const auto interp = run_cli("interpolate --method squad --steps 7", "0,1,0,0,0\n1,0.6,0.8,0,0\n3,0,0,1,0\n");
  ASSERT_EQ(interp.exit_code, 0) << interp.err;
  expect_shortest_numbers(interp.out, "interpolate");
  // Times 0, 0.5, 1, ..., 3 print as written: no 17-digit tails.
  EXPECT_EQ(interp.out.substr(0, interp.out.find(',')), "0");
  EXPECT_NE(interp.out.find("\n0.5,"), std::string::npos) << interp.out;
}

// ---- item 3: one --tolerance rule, skipped rows reported --------------------------

TEST(CliConventions, EveryRotationReaderHasTheSameToleranceOption) {
  std::set<std::string> lines;
  for (const Reader& reader : rotation_readers()) {
    const std::string command = reader.command.substr(0, reader.command.find(' '));
    const auto help = run_cli(command + " --help");
    ASSERT_EQ(help.exit_code, 0) << command;
    const auto at = help.out.find("  --tolerance TOL");
    ASSERT_NE(at, std::string::npos) << command << " has no --tolerance";
    lines.insert(help.out.substr(at, help.out.find('\n', at) - at));
    // The same bounds everywhere.
    if (!reader.input.empty()) {
      const auto bad = run_cli(reader.command + " --tolerance 0.5", reader.input);
      EXPECT_EQ(bad.exit_code, 2) << reader.command;
      EXPECT_NE(bad.err.find("--tolerance must be a number in [0, 0.1]"), std::string::npos) << bad.err;
      const auto good = run_cli(reader.command + " --tolerance 0.01", reader.input);
      EXPECT_EQ(good.exit_code, 0) << reader.command << ": " << good.err;
    }
  }
  EXPECT_EQ(lines.size(), 1u) << "the --tolerance lines differ";
  EXPECT_NE(lines.begin()->find("(default 1e-06)"), std::string::npos) << *lines.begin();
}

TEST(CliConventions, FourDecimalReadingsNeedTheToleranceAndGetIt) {
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0, 0.01);
  std::vector<Eigen::Quaterniond> qs;
  for (int i = 0; i < 50; ++i) {
    qs.push_back(Eigen::Quaterniond(0.8, 0.6 + noise(rng), noise(rng), noise(rng)).normalized());
  }
  const std::string rows = quat_rows(qs, 4);
  const auto refused = run_cli("average", rows);
  EXPECT_EQ(refused.exit_code, 2);
  EXPECT_NE(refused.err.find("[--tolerance TOL accepts"), std::string::npos) << refused.err;
  const auto accepted = run_cli("average --method chordal --tolerance 1e-3", rows);
  ASSERT_EQ(accepted.exit_code, 0) << accepted.err;
  // The mean of the normalized four-decimal rows, computed here: the chordal
  // mean is the projection of the sum of their matrices.
  Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
  std::istringstream in(rows);
  std::string line;
  while (std::getline(in, line)) {
    double w, x, y, z;
    ASSERT_EQ(std::sscanf(line.c_str(), "%lf,%lf,%lf,%lf", &w, &x, &y, &z), 4);
    sum += Eigen::Quaterniond(w, x, y, z).normalized().toRotationMatrix();
  }
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(sum, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Quaterniond expected(svd.matrixU() * svd.matrixV().transpose());
  const std::vector<double> q = json_array(accepted.out, "quaternion");
  ASSERT_EQ(q.size(), 4u) << accepted.out;
  EXPECT_LT(Eigen::Quaterniond(q[0], q[1], q[2], q[3]).angularDistance(expected), 1e-12);
  EXPECT_EQ(json_number(accepted.out, "skipped_rows"), 0.0) << accepted.out;

  // interpolate and convert follow the same rule.
  EXPECT_EQ(run_cli("interpolate --steps 3", rows).exit_code, 2);
  EXPECT_EQ(run_cli("interpolate --steps 3 --tolerance 1e-3", rows).exit_code, 0);
  EXPECT_EQ(run_cli("convert --from quat --to rotvec", rows).exit_code, 2);
  EXPECT_EQ(run_cli("convert --from quat --to rotvec --tolerance 1e-3", rows).exit_code, 0);
}

TEST(CliConventions, SkippedRowsAreAlwaysReported) {
  const std::string rows = "1,0,0,0\n2,0,0,0\n0.8,0.6,0,0\nnan,0,0,0\n";
  const auto avg = run_cli("average --lenient", rows);
  ASSERT_EQ(avg.exit_code, 0) << avg.err;
  EXPECT_EQ(json_number(avg.out, "count"), 2.0) << avg.out;
  EXPECT_EQ(json_number(avg.out, "skipped_rows"), 2.0) << avg.out;
  EXPECT_NE(avg.err.find("rotkit average: 2 rows of <stdin> skipped, the first: <stdin>:2:"), std::string::npos)
      << avg.err;
  const auto conv = run_cli("convert --from quat --to rotvec --lenient", rows);
  ASSERT_EQ(conv.exit_code, 0) << conv.err;
  EXPECT_EQ(rotkit_test::parse_csv(conv.out).size(), 2u);
  EXPECT_NE(conv.err.find("rotkit convert: 2 rows of <stdin> skipped"), std::string::npos) << conv.err;
  // None skipped: the JSON says 0, standard error says nothing.
  const auto clean = run_cli("average", "1,0,0,0\n");
  ASSERT_EQ(clean.exit_code, 0);
  EXPECT_EQ(json_number(clean.out, "skipped_rows"), 0.0) << clean.out;
  EXPECT_EQ(clean.err, "");
}

// ---- item 8: inlier statistics beside the all-sample ones; fit's inlier list ------

TEST(CliConventions, RobustMeansReportInlierStatistics) {
  std::mt19937 rng(8);
  std::normal_distribution<double> noise(0, 0.5 * rotkit::kRadiansPerDegree);
  const Eigen::Quaterniond truth(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()));
  std::vector<Eigen::Quaterniond> qs;
  for (int i = 0; i < 60; ++i) {
    qs.push_back(truth * rotkit::quat_from_rotvec(Eigen::Vector3d(noise(rng), noise(rng), noise(rng))));
  }
  const std::set<int> planted = {3, 17, 40, 41, 59};
  for (int i : planted) qs[static_cast<std::size_t>(i)] = truth * Eigen::Quaterniond(Eigen::AngleAxisd(1.2 + 0.1 * i, Eigen::Vector3d::UnitZ()));
  const auto r = run_cli("average --method cauchy --scale 2", quat_rows(qs, 17));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::vector<double> outliers = json_array(r.out, "outliers");
  EXPECT_EQ(std::set<double>(outliers.begin(), outliers.end()), std::set<double>(planted.begin(), planted.end()));
  EXPECT_EQ(json_number(r.out, "inlier_count"), 55.0) << r.out;
  // The inliers' RMS, max and scatter from the printed mean, computed here.
  const std::vector<double> m = json_array(r.out, "quaternion");
  ASSERT_EQ(m.size(), 4u);
  const Eigen::Quaterniond mean(m[0], m[1], m[2], m[3]);
  double sum_sq = 0, max_angle = 0, sum_sq_all = 0;
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (int i = 0; i < 60; ++i) {
    const Eigen::Vector3d e = rotkit::rotvec_from_quat(mean.conjugate() * qs[static_cast<std::size_t>(i)]);
    sum_sq_all += e.squaredNorm();
    if (planted.count(i)) continue;
    sum_sq += e.squaredNorm();
    max_angle = std::max(max_angle, e.norm());
    scatter += e * e.transpose();
  }
  const double deg = rotkit::kDegreesPerRadian;
  EXPECT_NEAR(json_number(r.out, "inlier_rms_deg"), std::sqrt(sum_sq / 55) * deg, 1e-9);
  EXPECT_NEAR(json_number(r.out, "inlier_max_deg"), max_angle * deg, 1e-9);
  EXPECT_NEAR(json_number(r.out, "rms_deg"), std::sqrt(sum_sq_all / 60) * deg, 1e-9);
  EXPECT_LT(json_number(r.out, "inlier_rms_deg"), 0.1 * json_number(r.out, "rms_deg"));
  const std::vector<double> s = json_array(r.out, "inlier_scatter_covariance");
  ASSERT_EQ(s.size(), 9u) << r.out;
  for (int k = 0; k < 9; ++k) EXPECT_NEAR(s[static_cast<std::size_t>(k)], scatter(k / 3, k % 3) / 55, 1e-12);
  // A plain mean has no inlier fields.
  const auto plain = run_cli("average --method karcher", quat_rows(qs, 17));
  EXPECT_EQ(plain.out.find("inlier_"), std::string::npos) << plain.out;
}

TEST(CliConventions, FitListsInliersOnlyWhenSomeAreRejected) {
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(-1, 1);
  const Eigen::Matrix3d r = Eigen::AngleAxisd(0.4, Eigen::Vector3d(0, 1, 1).normalized()).toRotationMatrix();
  const Eigen::Vector3d t(1, 2, 3);
  std::string clean, dirty;
  const std::set<int> planted = {5, 12, 33};
  char buf[256];
  for (int i = 0; i < 40; ++i) {
    const Eigen::Vector3d p(u(rng), u(rng), u(rng));
    const Eigen::Vector3d q = r * p + t;
    std::snprintf(buf, sizeof buf, "%.17g %.17g %.17g %.17g %.17g %.17g\n", p.x(), p.y(), p.z(), q.x(), q.y(), q.z());
    clean += buf;
    const Eigen::Vector3d moved = planted.count(i) ? Eigen::Vector3d(q + Eigen::Vector3d(5, -4, 3)) : q;
    std::snprintf(buf, sizeof buf, "%.17g %.17g %.17g %.17g %.17g %.17g\n", p.x(), p.y(), p.z(), moved.x(), moved.y(),
                  moved.z());
    dirty += buf;
  }
  const auto all = run_cli("fit --method ransac --threshold 0.01", clean);
  ASSERT_EQ(all.exit_code, 0) << all.err;
  EXPECT_EQ(json_number(all.out, "inlier_count"), 40.0) << all.out;
  EXPECT_EQ(json_number(all.out, "outlier_count"), 0.0) << all.out;
  EXPECT_EQ(all.out.find("\"inliers\""), std::string::npos) << all.out;
  const auto some = run_cli("fit --method ransac --threshold 0.01", dirty);
  ASSERT_EQ(some.exit_code, 0) << some.err;
  EXPECT_EQ(json_number(some.out, "inlier_count"), 37.0) << some.out;
  EXPECT_EQ(json_array(some.out, "inliers").size(), 37u) << some.out;
  const std::vector<double> outliers = json_array(some.out, "outliers");
  EXPECT_EQ(std::set<double>(outliers.begin(), outliers.end()), std::set<double>(planted.begin(), planted.end()));
}

}  // namespace
