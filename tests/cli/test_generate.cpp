// rotkit generate, and the --format / --to-format options of convert and
// interpolate, run as a user would.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <sstream>

#include "cli_runner.h"
#include "rotkit/core/core.h"

using rotkit_test::parse_csv;
using rotkit_test::read_file;
using rotkit_test::run_cli;
using rotkit_test::scratch_dir;
using rotkit_test::write_file;
using rotkit_test::file_exists;

namespace {


// `key values...` lines of a truth file.
std::map<std::string, std::vector<double>> truth_of(const std::string& path) {
  std::map<std::string, std::vector<double>> out;
  std::istringstream in(read_file(path));
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream f(line);
    std::string key, word;
    f >> key;
    auto& v = out[key];
    while (f >> word) v.push_back(std::strtod(word.c_str(), nullptr));
  }
  return out;
}

std::vector<std::vector<double>> data_rows(const std::string& path) {
  std::string text = read_file(path);
  std::string kept;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty() && line[0] != '#') kept += line + "\n";
  }
  return parse_csv(kept);
}

double angle_rad(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  const Eigen::Quaterniond d = a.conjugate() * b;
  return 2 * std::atan2(d.vec().norm(), std::abs(d.w()));
}

const std::string kShared = ROTKIT_SHARED_DATA_DIR;

}  // namespace

TEST(CliGenerate, OrientationsAreReproducibleAndMatchTheirTruth) {
  const std::string dir = scratch_dir("gen_orient");
  const std::string a = dir + "/a.csv", b = dir + "/b.csv", c = dir + "/c.csv";
  const std::string opts = " --n 400 --noise-deg 2 --outliers 0.1 --weights --seed 11 -o ";
  ASSERT_EQ(run_cli("generate orientations" + opts + a).exit_code, 0);
  ASSERT_EQ(run_cli("generate orientations" + opts + b).exit_code, 0);
  ASSERT_EQ(run_cli("generate orientations --n 400 --noise-deg 2 --outliers 0.1 --weights --seed 12 -o " + c).exit_code, 0);
  EXPECT_EQ(read_file(a), read_file(b));
  EXPECT_EQ(read_file(a + ".truth"), read_file(b + ".truth"));
  EXPECT_NE(read_file(a), read_file(c));
  const auto rows = data_rows(a);
  ASSERT_EQ(rows.size(), 400u);
  auto truth = truth_of(a + ".truth");
  ASSERT_EQ(truth["rotation_wxyz"].size(), 4u);
  const auto& t = truth["rotation_wxyz"];
  const Eigen::Quaterniond q_true(t[0], t[1], t[2], t[3]);
  std::vector<bool> outlier(400, false);
  for (double r : truth["outlier_rows"]) outlier[static_cast<std::size_t>(r)] = true;
  EXPECT_EQ(truth["outlier_rows"].size(), 40u);
  // Inliers: within 5 sigma * 2 (the weight scale) of the truth; 5 columns.
  for (std::size_t k = 0; k < rows.size(); ++k) {
    ASSERT_EQ(rows[k].size(), 5u);
    const Eigen::Quaterniond q(rows[k][0], rows[k][1], rows[k][2], rows[k][3]);
    if (!outlier[k]) {
      EXPECT_LT(angle_rad(q, q_true), 2 * 5 * std::sqrt(3.0) * 2 * M_PI / 180) << k;
    }
  }
  // The file is rotkit's csv input (what rotkit average reads).
  const auto conv = run_cli("convert --from quat --to quat --weights " + a);
  EXPECT_EQ(conv.exit_code, 0) << conv.err;
}

TEST(CliGenerate, PointsAreTargetEqualsRSourcePlusT) {
  const std::string dir = scratch_dir("gen_points");
  const std::string f = dir + "/p.csv";
  const auto r = run_cli("generate points --n 50 --point-noise 0 --outliers 0.2 --seed 3 -o " + f);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto truth = truth_of(f + ".truth");
  const auto& q = truth["rotation_wxyz"];
  const auto& t = truth["translation"];
  ASSERT_EQ(t.size(), 3u);
  const Eigen::Matrix3d rot = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).toRotationMatrix();
  std::vector<bool> outlier(50, false);
  for (double k : truth["outlier_rows"]) outlier[static_cast<std::size_t>(k)] = true;
  const auto rows = data_rows(f);
  ASSERT_EQ(rows.size(), 50u);
  for (std::size_t k = 0; k < rows.size(); ++k) {
    ASSERT_EQ(rows[k].size(), 6u);
    const Eigen::Vector3d src(rows[k][0], rows[k][1], rows[k][2]), dst(rows[k][3], rows[k][4], rows[k][5]);
    const double residual = (dst - (rot * src + Eigen::Vector3d(t[0], t[1], t[2]))).norm();
    if (outlier[k]) {
      EXPECT_GT(residual, 1e-6);
    } else {
      EXPECT_LT(residual, 1e-13);
    }
  }
}

TEST(CliGenerate, VectorsAndGraph) {
  const std::string dir = scratch_dir("gen_vg");
  const auto v = run_cli("generate vectors --n 12 --sigmas-deg 0.5,2 --seed 1 -o " + dir + "/v.csv");
  ASSERT_EQ(v.exit_code, 0) << v.err;
  const auto rows = data_rows(dir + "/v.csv");
  ASSERT_EQ(rows.size(), 12u);
  const double rad = M_PI / 180;
  EXPECT_NEAR(rows[0][6], 1 / std::pow(0.5 * rad, 2), 1e-6);
  EXPECT_NEAR(rows[1][6], 1 / std::pow(2 * rad, 2), 1e-6);
  EXPECT_EQ(truth_of(dir + "/v.csv.truth")["sensor_sigma_deg"], (std::vector<double>{0.5, 2}));

  const auto g = run_cli("generate graph --n 30 --edges 60 --noise-deg 1 --outliers 0.1 --seed 2 -o " + dir + "/g.g2o");
  ASSERT_EQ(g.exit_code, 0) << g.err;
  auto truth = truth_of(dir + "/g.g2o.truth");
  EXPECT_EQ(truth["nodes"], std::vector<double>{30});
  EXPECT_EQ(truth["outlier_edges"].size(), 12u);
  // The graph is a g2o file (vertices first, as g2o itself needs) whose edges convert to 1DSfM EGs.
  const auto egs = run_cli("convert --format g2o --graph edges --to-format egs " + dir + "/g.g2o");
  ASSERT_EQ(egs.exit_code, 0) << egs.err;
  std::istringstream lines(egs.out);
  std::string line;
  int n = 0;
  while (std::getline(lines, line)) n += line.empty() ? 0 : 1;
  EXPECT_EQ(n, 60);
}

TEST(CliGenerate, BadUsageExitsTwoAndWritesNothing) {
  const std::string dir = scratch_dir("gen_bad");
  const std::string f = dir + "/x.csv";
  for (const std::string& args : std::vector<std::string>{"generate orientations --n 10", "generate shapes -o " + f,
                                 "generate graph --n 5 --edges 20 -o " + f, "generate orientations --outliers 2 -o " + f,
                                 "generate points --noise-deg 1 -o " + f, "generate orientations --noise-model x -o " + f}) {
    const auto r = run_cli(args);
    EXPECT_EQ(r.exit_code, 2) << args;
    EXPECT_FALSE(r.err.empty());
    EXPECT_FALSE(file_exists(f)) << args;
    EXPECT_FALSE(file_exists(f + ".truth")) << args;
  }
  const auto help = run_cli("generate --help");
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_NE(help.out.find("FILE.truth layout"), std::string::npos);
  EXPECT_NE(help.out.find("x,y,z,x',y',z': target = R * source + t"), std::string::npos);
}

namespace {

struct G2oText {
  std::vector<long long> vertices;
  std::vector<std::pair<long long, long long>> edges;
};

// The g2o records as text, read here without rotkit.
G2oText g2o_text(const std::string& path) {
  G2oText g;
  std::istringstream in(read_file(path));
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream f(line);
    std::string tag;
    long long i, j;
    if (!(f >> tag)) continue;
    if (tag == "VERTEX_SE3:QUAT" && f >> i) g.vertices.push_back(i);
    if (tag == "EDGE_SE3:QUAT" && f >> i >> j) g.edges.emplace_back(i, j);
  }
  return g;
}

}  // namespace

TEST(CliGenerateGraph, TopologiesIdsAndOutlierModels) {
  const std::string dir = scratch_dir("gen_graph");
  // Erdos-Renyi G(n, p): binomial edge count, every view declared.
  const auto er = run_cli("generate graph --topology erdos-renyi --n 400 --p 0.05 --seed 3 -o " + dir + "/er.g2o");
  ASSERT_EQ(er.exit_code, 0) << er.err;
  const G2oText e = g2o_text(dir + "/er.g2o");
  EXPECT_EQ(e.vertices.size(), 400u);
  const double mean = 0.05 * 400 * 399 / 2, sd = std::sqrt(mean * 0.95);
  EXPECT_LT(std::abs(static_cast<double>(e.edges.size()) - mean), 5 * sd);
  auto t = truth_of(dir + "/er.g2o.truth");
  EXPECT_EQ(t["edges"], std::vector<double>{static_cast<double>(e.edges.size())});
  EXPECT_EQ(t["edge_probability"], std::vector<double>{0.05});
  EXPECT_EQ(t["components"], std::vector<double>{1});
  // G(n, M) with --edges.
  ASSERT_EQ(run_cli("generate graph --topology erdos-renyi --n 100 --edges 321 -o " + dir + "/gm.g2o").exit_code, 0);
  EXPECT_EQ(g2o_text(dir + "/gm.g2o").edges.size(), 321u);

  // A cycle with chords, ids -50 - 7k, adversarial outliers by --outlier-fraction.
  const auto cy = run_cli(
      "generate graph --topology cycle --n 30 --chords 12 --id-offset -50 --id-stride -7 --outlier-fraction 0.25 "
      "--outliers adversarial --noise-model vmf --noise-deg 3 --seed 5 -o " + dir + "/cy.g2o");
  ASSERT_EQ(cy.exit_code, 0) << cy.err;
  const G2oText c = g2o_text(dir + "/cy.g2o");
  ASSERT_EQ(c.vertices.size(), 30u);
  ASSERT_EQ(c.edges.size(), 42u);
  for (std::size_t k = 0; k < 30; ++k) {
    EXPECT_EQ(c.vertices[k], -50 - 7 * static_cast<long long>(k));
    EXPECT_EQ(c.edges[k], std::make_pair(c.vertices[k], c.vertices[(k + 1) % 30])) << "the cycle first";
  }
  t = truth_of(dir + "/cy.g2o.truth");
  EXPECT_EQ(t["outlier_edges"].size(), 2u * 11u);  // round(0.25 * 42) = 10.5 -> 11
  EXPECT_EQ(t["chords"], std::vector<double>{12});
  EXPECT_EQ(t["id_stride"], std::vector<double>{-7});
  const std::string truth_text = read_file(dir + "/cy.g2o.truth");
  EXPECT_NE(truth_text.find("\noutliers adversarial\n"), std::string::npos);
  EXPECT_NE(truth_text.find("\ntopology cycle\n"), std::string::npos);
  // The lowest id (-253, view 29) has the identity.
  EXPECT_NE(truth_text.find("\nvertex -253 1 0 0 0\n"), std::string::npos);

  // Reproducible: the same options give the same bytes; another seed does not.
  ASSERT_EQ(run_cli("generate graph --topology cycle --n 30 --chords 12 --id-offset -50 --id-stride -7 "
                    "--outlier-fraction 0.25 --outliers adversarial --noise-model vmf --noise-deg 3 --seed 5 -o " +
                    dir + "/cy2.g2o")
                .exit_code,
            0);
  EXPECT_EQ(read_file(dir + "/cy.g2o"), read_file(dir + "/cy2.g2o"));
  EXPECT_EQ(read_file(dir + "/cy.g2o.truth"), read_file(dir + "/cy2.g2o.truth"));
  ASSERT_EQ(run_cli("generate graph --topology cycle --n 30 --chords 12 --seed 6 -o " + dir + "/cy3.g2o").exit_code, 0);
  EXPECT_NE(read_file(dir + "/cy.g2o"), read_file(dir + "/cy3.g2o"));

  // The legacy spelling of the fraction: --outliers F.
  ASSERT_EQ(run_cli("generate graph --n 50 --outliers 0.2 -o " + dir + "/legacy.g2o").exit_code, 0);
  EXPECT_EQ(truth_of(dir + "/legacy.g2o.truth")["outlier_edges"].size(), 2u * 20u);  // 0.2 * 2n
}

TEST(CliGenerateGraph, BadGraphOptionsExitTwoAndWriteNothing) {
  const std::string dir = scratch_dir("gen_graph_bad");
  const std::string f = dir + "/g.g2o";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"generate graph --topology tree -o " + f, "unknown graph topology 'tree'"},
      {"generate graph --p 0.1 -o " + f, "--p does not apply to the random topology"},
      {"generate graph --chords 3 -o " + f, "--chords does not apply"},
      {"generate graph --topology cycle --edges 9 -o " + f, "--edges does not apply to the cycle topology"},
      {"generate graph --topology cycle --n 2 -o " + f, "a cycle needs at least 3 views"},
      {"generate graph --topology cycle --n 5 --chords 6 -o " + f, "--chords"},
      {"generate graph --topology erdos-renyi --p 1.5 -o " + f, "--p"},
      {"generate graph --topology erdos-renyi --p 0.1 --edges 5 -o " + f, "give one"},
      {"generate graph --topology erdos-renyi --n 1000000 --p 0.5 -o " + f, "beyond 1e7"},
      {"generate graph --id-stride 0 -o " + f, "--id-stride must not be 0"},
      {"generate graph --id-offset 9223372036854775800 -o " + f, "do not fit in a 64-bit integer"},
      {"generate graph --outliers sometimes -o " + f, "neither uniform, adversarial nor a fraction"},
      {"generate graph --outliers 0.1 --outlier-fraction 0.2 -o " + f, "give the outlier fraction once"},
      {"generate graph --outlier-fraction 1.5 -o " + f, "--outlier-fraction"},
      {"generate orientations --outliers adversarial -o " + f, "applies to graph"},
      {"generate orientations --topology cycle -o " + f, "--topology does not apply to orientations"},
  };
  for (const auto& [args, message] : cases) {
    const auto r = run_cli(args);
    EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.err;
    EXPECT_NE(r.err.find(message), std::string::npos) << args << "\n" << r.err;
    EXPECT_FALSE(file_exists(f)) << args;
    EXPECT_FALSE(file_exists(f + ".truth")) << args;
  }
  const auto help = run_cli("generate --help");
  for (const char* word : {"--topology", "erdos-renyi", "--chords", "--outlier-fraction", "adversarial", "--id-offset"}) {
    EXPECT_NE(help.out.find(word), std::string::npos) << word;
  }
}

TEST(CliConvertFormats, TumToColmapAndBackIsTheSamePose) {
  const std::string tum = kShared + "/trajectories/freiburg1_xyz-groundtruth.txt";
  if (!file_exists(tum)) GTEST_SKIP() << tum << " is absent: shared data not here";
  const std::string dir = scratch_dir("conv_fmt");
  ASSERT_EQ(run_cli("convert --format tum --to-format colmap -o " + dir + "/images.txt " + tum).exit_code, 0);
  const auto back = run_cli("convert --format colmap --to-format tum " + dir + "/images.txt");
  ASSERT_EQ(back.exit_code, 0) << back.err;
  const auto direct = run_cli("convert --format tum --to-format tum " + tum);
  ASSERT_EQ(direct.exit_code, 0);
  // Rows "t tx ty tz qx qy qz qw": the times come back (COLMAP names the
  // images by them, issue 17), the poses must agree.
  auto split = [](const std::string& text) {
    std::vector<std::vector<double>> rows;
    std::istringstream in(text);
    std::string line;
    while (std::getline(in, line)) {
      if (line.empty() || line[0] == '#') continue;
      std::istringstream f(line);
      std::vector<double> r;
      double v;
      while (f >> v) r.push_back(v);
      rows.push_back(r);
    }
    return rows;
  };
  const auto a = split(direct.out), b = split(back.out);
  ASSERT_EQ(a.size(), 3000u);
  ASSERT_EQ(b.size(), a.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    const Eigen::Quaterniond qa(a[k][7], a[k][4], a[k][5], a[k][6]), qb(b[k][7], b[k][4], b[k][5], b[k][6]);
    EXPECT_LT(angle_rad(qa, qb), 1e-14);
    EXPECT_LT((Eigen::Vector3d(a[k][1], a[k][2], a[k][3]) - Eigen::Vector3d(b[k][1], b[k][2], b[k][3])).norm(), 1e-13);
    EXPECT_EQ(b[k][0], a[k][0]);
  }
}

TEST(CliConvertFormats, BadFilesAndBadCombinations) {
  const std::string dir = scratch_dir("conv_bad");
  const std::string out = dir + "/out.txt";
  const auto r = run_cli("convert --format tum --to-format kitti -o " + out + " -", "1 0 0 0 0 0 0 1\n2 0 0 0 0 0 1\n");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("<stdin>:2: a TUM pose (t tx ty tz qx qy qz qw) needs 8 numbers, found 7"), std::string::npos)
      << r.err;
  EXPECT_FALSE(file_exists(out));
  const auto lenient = run_cli("convert --format tum --to-format kitti --lenient -", "1 0 0 0 0 0 0 1\n2 0 0 0 0 0 1\n");
  EXPECT_EQ(lenient.exit_code, 0);
  EXPECT_NE(lenient.err.find("1 row of <stdin> skipped"), std::string::npos) << lenient.err;
  EXPECT_EQ(parse_csv(lenient.out).size(), 1u);
  // Edges cannot become TUM poses; egs cannot hold poses.
  const auto edge = run_cli("convert --format egs --to-format tum -", "0 1 1 0 0 0 1 0 0 0 1 0 0 0\n");
  EXPECT_EQ(edge.exit_code, 2);
  EXPECT_NE(edge.err.find("cannot be written as a TUM pose"), std::string::npos) << edge.err;
  EXPECT_EQ(run_cli("convert --format tum --from quat --to-format kitti -", "").exit_code, 2);
  EXPECT_EQ(run_cli("convert --format bag --to-format kitti -", "").exit_code, 2);
  EXPECT_EQ(run_cli("convert --format csv --from quat --to-format broad -", "").exit_code, 2);
}

TEST(CliInterpolateFormats, TumKeyframesUseTheirTimes) {
  const double c = std::sqrt(0.5);
  std::ostringstream in;
  in.precision(17);
  in << "10 0 0 0 0 0 0 1\n12 0 0 0 0 0 " << c << " " << c << "\n";
  const auto r = run_cli("interpolate --format tum --method slerp --steps 3 -", in.str());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto rows = parse_csv(r.out);
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[1][0], 11.0);
  // Halfway: 45 degrees about z, written wxyz.
  EXPECT_NEAR(rows[1][1], std::cos(M_PI / 8), 1e-15);
  EXPECT_NEAR(rows[1][4], std::sin(M_PI / 8), 1e-15);
}
