// rotkit evaluate on synthetic files with known alignment, noise and time
// offset, and on the shared TUM, EuRoC and KITTI files, against computations
// written here from the definitions: TUM's associate.py (greedy by |dt|),
// Eigen's own umeyama for the alignment, evo's APE, the KITTI devkit's loops.
#include <gtest/gtest.h>

#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <Eigen/SVD>

#include "cli_runner.h"

using rotkit_test::run_cli;
using rotkit_test::write_file;
using rotkit_test::file_exists;

namespace {

// Three draws in a fixed order: the order in which function arguments are
// evaluated is unspecified (g++ and clang++ differ), so Vector3d(d(rng), d(rng),
// d(rng)) would give each compiler other test data.
template <class Distribution, class Rng>
Eigen::Vector3d gaussian3(Distribution& d, Rng& rng) {
  const double x = d(rng);
  const double y = d(rng);
  const double z = d(rng);
  return {x, y, z};
}

constexpr double kPi = 3.14159265358979323846;

// The number after "KEY": in `json`, searching from the end of each earlier key in `path`.
double json_value(const std::string& json, const std::vector<std::string>& path) {
  std::size_t at = 0;
  for (const std::string& key : path) {
    at = json.find("\"" + key + "\"", at);
    if (at == std::string::npos) return std::nan("");
    at += key.size() + 2;
  }
  at = json.find(':', at) + 1;
  while (at < json.size() && (json[at] == ' ' || json[at] == '[')) ++at;  // an array: its first number
  return std::strtod(json.c_str() + at, nullptr);
}


struct Pose {
  double t = 0;
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
};

// ---- readers written for the test (independent of rotkit::data) ----
std::vector<Pose> read_tum(const std::string& path) {
  std::ifstream in(path);
  std::vector<Pose> out;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    Pose p;
    double qx, qy, qz, qw;
    ls >> p.t >> p.p.x() >> p.p.y() >> p.p.z() >> qx >> qy >> qz >> qw;
    p.q = Eigen::Quaterniond(qw, qx, qy, qz).normalized();
    out.push_back(p);
  }
  return out;
}
std::vector<Pose> read_euroc(const std::string& path) {
  std::ifstream in(path);
  std::vector<Pose> out;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::replace(line.begin(), line.end(), ',', ' ');
    std::istringstream ls(line);
    long long ns;
    double qw, qx, qy, qz;
    Pose p;
    ls >> ns >> p.p.x() >> p.p.y() >> p.p.z() >> qw >> qx >> qy >> qz;
    p.t = static_cast<double>(ns / 1000000000) + static_cast<double>(ns % 1000000000) * 1e-9;
    p.q = Eigen::Quaterniond(qw, qx, qy, qz).normalized();
    out.push_back(p);
  }
  return out;
}
std::vector<Eigen::Matrix4d> read_kitti(const std::string& path) {
  std::ifstream in(path);
  std::vector<Eigen::Matrix4d> out;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
    for (int r = 0; r < 3; ++r) for (int c = 0; c < 4; ++c) ls >> m(r, c);
    if (!ls) continue;
    // The files' matrices are orthonormal to ~1e-6 only; rotkit projects them on reading (SVD, as
    // documented in rotation_reader.h), so does this reader, else acos((tr - 1) / 2) would see it.
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(m.topLeftCorner<3, 3>(), Eigen::ComputeFullU | Eigen::ComputeFullV);
    m.topLeftCorner<3, 3>() = svd.matrixU() * svd.matrixV().transpose();
    out.push_back(m);
  }
  return out;
}

// TUM's associate.py: every pair within max_diff, taken greedily by |dt|, one to one.
std::vector<std::pair<std::size_t, std::size_t>> associate(const std::vector<Pose>& ref, const std::vector<Pose>& est,
                                                           double max_diff, double offset) {
  struct Candidate {
    double dt;
    std::size_t r, e;
  };
  std::vector<Candidate> c;
  for (std::size_t e = 0; e < est.size(); ++e) {
    for (std::size_t r = 0; r < ref.size(); ++r) {
      const double dt = std::abs(ref[r].t - (est[e].t + offset));
      if (dt <= max_diff) c.push_back({dt, r, e});
    }
  }
  std::sort(c.begin(), c.end(), [](const Candidate& a, const Candidate& b) {
    return a.dt != b.dt ? a.dt < b.dt : a.r != b.r ? a.r < b.r : a.e < b.e;
  });
  std::vector<char> ru(ref.size(), 0), eu(est.size(), 0);
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  for (const auto& k : c) {
    if (ru[k.r] || eu[k.e]) continue;
    ru[k.r] = eu[k.e] = 1;
    pairs.emplace_back(k.r, k.e);
  }
  std::sort(pairs.begin(), pairs.end());
  return pairs;
}

struct Ape {
  double translation_rmse = 0, rotation_rmse_deg = 0, rotation_median_deg = 0, scale = 1;
  std::size_t matched = 0;
};
// Alignment by Eigen::umeyama (target = reference), then evo's APE.
Ape reference_ape(const std::vector<Pose>& ref, const std::vector<Pose>& est, double max_diff, double offset,
                  bool with_scale) {
  const auto pairs = associate(ref, est, max_diff, offset);
  Eigen::Matrix3Xd src(3, pairs.size()), dst(3, pairs.size());
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    src.col(static_cast<Eigen::Index>(k)) = est[pairs[k].second].p;
    dst.col(static_cast<Eigen::Index>(k)) = ref[pairs[k].first].p;
  }
  const Eigen::Matrix4d s = Eigen::umeyama(src, dst, with_scale);
  const double scale = s.topLeftCorner<3, 3>().col(0).norm();
  const Eigen::Matrix3d r = s.topLeftCorner<3, 3>() / scale;
  double t2 = 0, r2 = 0;
  std::vector<double> angles;
  for (const auto& [i, j] : pairs) {
    Eigen::Matrix4d pe = Eigen::Matrix4d::Identity(), pr = Eigen::Matrix4d::Identity();
    pe.topLeftCorner<3, 3>() = r * est[j].q.toRotationMatrix();
    pe.topRightCorner<3, 1>() = s.topLeftCorner<3, 3>() * est[j].p + s.topRightCorner<3, 1>();
    pr.topLeftCorner<3, 3>() = ref[i].q.toRotationMatrix();
    pr.topRightCorner<3, 1>() = ref[i].p;
    const Eigen::Matrix4d e = pr.inverse() * pe;
    t2 += e.topRightCorner<3, 1>().squaredNorm();
    const double a = Eigen::AngleAxisd(Eigen::Matrix3d(e.topLeftCorner<3, 3>())).angle() * 180 / kPi;
    r2 += a * a;
    angles.push_back(a);
  }
  // The median as numpy's: the middle value, or the mean of the two middle ones.
  std::sort(angles.begin(), angles.end());
  const std::size_t h = angles.size() / 2;
  Ape out;
  if (!angles.empty()) out.rotation_median_deg = angles.size() % 2 ? angles[h] : 0.5 * (angles[h - 1] + angles[h]);
  out.matched = pairs.size();
  out.translation_rmse = std::sqrt(t2 / static_cast<double>(pairs.size()));
  out.rotation_rmse_deg = std::sqrt(r2 / static_cast<double>(pairs.size()));
  out.scale = scale;
  return out;
}

std::string tum_text(const std::vector<Pose>& poses) {
  std::string s = "# timestamp tx ty tz qx qy qz qw\n";
  char buf[256];
  for (const Pose& p : poses) {
    std::snprintf(buf, sizeof buf, "%.9f %.12g %.12g %.12g %.15g %.15g %.15g %.15g\n", p.t, p.p.x(), p.p.y(), p.p.z(),
                  p.q.x(), p.q.y(), p.q.z(), p.q.w());
    s += buf;
  }
  return s;
}

std::vector<Pose> synthetic_reference(std::size_t n, std::mt19937_64& rng) {
  std::normal_distribution<double> normal(0, 1);
  std::vector<Pose> out;
  Pose p;
  p.t = 1000;
  Eigen::Vector3d v(1, 0, 0), w(0.2, 0.3, -0.4);
  for (std::size_t i = 0; i < n; ++i) {
    out.push_back(p);
    w += 0.05 * gaussian3(normal, rng);
    w = w.cwiseMax(-1).cwiseMin(1);
    p.q = (p.q * Eigen::Quaterniond(Eigen::AngleAxisd(0.05 * w.norm(), w.normalized()))).normalized();
    v += 0.05 * gaussian3(normal, rng);
    p.p += p.q * v * 0.05;
    p.t += 0.05;
  }
  return out;
}

class EvaluateTest : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = rotkit_test::scratch_dir("evaluate"); }
  std::string dir_;
};

TEST_F(EvaluateTest, SyntheticRigidMotionNoiseAndClockOffset) {
  std::mt19937_64 rng(11);
  const std::vector<Pose> ref = synthetic_reference(400, rng);
  // The estimate: a known rigid motion of every second pose, noise, and a clock 0.7 s behind.
  const Eigen::Quaterniond s_rot(Eigen::AngleAxisd(1.2, Eigen::Vector3d(1, 1, 0).normalized()));
  const Eigen::Vector3d s_t(4, -1, 2);
  std::normal_distribution<double> noise(0, 0.01);
  std::vector<Pose> est;
  for (std::size_t i = 0; i < ref.size(); i += 2) {
    Pose p = ref[i];
    p.t -= 0.7;
    p.q = (s_rot * p.q * Eigen::Quaterniond(Eigen::AngleAxisd(0.01, Eigen::Vector3d::UnitX()))).normalized();
    p.p = s_rot * (p.p + gaussian3(noise, rng)) + s_t;
    est.push_back(p);
  }
  write_file(dir_ + "/ref.txt", tum_text(ref));
  write_file(dir_ + "/est.txt", tum_text(est));
  const auto r = run_cli("evaluate '" + dir_ + "/ref.txt' '" + dir_ + "/est.txt' --align se3 --offset 0.7 --json "
                         "--per-pose '" + dir_ + "/pp.csv'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(json_value(r.out, {"matched"}), 200);
  EXPECT_EQ(json_value(r.out, {"unmatched_reference"}), 200);
  EXPECT_EQ(json_value(r.out, {"unmatched_estimate"}), 0);
  const Ape expected = reference_ape(ref, est, 0.01, 0.7, false);
  EXPECT_NEAR(json_value(r.out, {"translation_m", "rmse"}), expected.translation_rmse, 1e-7);
  EXPECT_NEAR(json_value(r.out, {"rotation_deg", "rmse"}), expected.rotation_rmse_deg, 1e-5);
  EXPECT_NEAR(json_value(r.out, {"rotation_deg", "median"}), expected.rotation_median_deg, 1e-5);
  // The rotation error is the known 0.01 rad body perturbation, composed with the SE(3)
  // alignment's own rotation error (from the 1 cm position noise, a few 1e-4 rad); the
  // translation error about the noise.
  EXPECT_NEAR(json_value(r.out, {"rotation_deg", "median"}), 0.01 * 180 / kPi, 0.06);
  EXPECT_NEAR(json_value(r.out, {"translation_m", "rmse"}), std::sqrt(3.0) * 0.01, 0.005);
  // The alignment undoes the known motion: its quaternion is s_rot^-1 (w >= 0).
  Eigen::Quaterniond inv = s_rot.conjugate();
  EXPECT_NEAR(json_value(r.out, {"alignment", "quaternion"}), std::abs(inv.w()), 1e-3);
  // The per-pose CSV: one row per matched pose, times of the reference, errors as defined.
  const auto rows = rotkit_test::parse_csv(rotkit_test::read_file(dir_ + "/pp.csv"));
  ASSERT_EQ(rows.size(), 201u);  // header + 200
  for (std::size_t k = 1; k < rows.size(); ++k) {
    const std::size_t i = static_cast<std::size_t>(rows[k][1]), j = static_cast<std::size_t>(rows[k][2]);
    EXPECT_EQ(i, 2 * j);
    EXPECT_NEAR(rows[k][0], ref[i].t, 1e-6);
    // rotation_deg: the perturbation, up to the alignment's own error (~0.02 deg here).
    EXPECT_NEAR(rows[k][4], 0.01 * 180 / kPi, 0.1);
  }
}

TEST_F(EvaluateTest, RpeOfASimilarityMotionWithSim3AndKittiByIndex) {
  std::mt19937_64 rng(12);
  std::vector<Pose> ref = synthetic_reference(300, rng);
  std::vector<Pose> est = ref;
  for (Pose& p : est) p.p = 2.0 * p.p + Eigen::Vector3d(1, 1, 1);  // a pure scale and shift
  write_file(dir_ + "/ref.txt", tum_text(ref));
  write_file(dir_ + "/est.txt", tum_text(est));
  const auto r = run_cli("evaluate '" + dir_ + "/ref.txt' '" + dir_ + "/est.txt' --align sim3 --metric rpe --delta 5 "
                         "--json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NEAR(json_value(r.out, {"alignment", "scale"}), 0.5, 1e-9);
  EXPECT_LT(json_value(r.out, {"translation_m", "max"}), 1e-6);
  EXPECT_EQ(json_value(r.out, {"pairs_evaluated"}), 295);
  // Without the scale the relative translations are twice as long: |dt_est - dt_ref| = |dt_ref|.
  const auto unscaled = run_cli("evaluate '" + dir_ + "/ref.txt' '" + dir_ + "/est.txt' --metric rpe --delta 5 --json");
  ASSERT_EQ(unscaled.exit_code, 0) << unscaled.err;
  double sum = 0;
  for (std::size_t i = 0; i + 5 < ref.size(); ++i) {
    sum += (ref[i].q.conjugate() * (ref[i + 5].p - ref[i].p)).norm();
  }
  EXPECT_NEAR(json_value(unscaled.out, {"translation_m", "mean"}), sum / 295, 1e-6);
}

TEST_F(EvaluateTest, ColmapAndCsvFormats) {
  std::mt19937_64 rng(13);
  const std::vector<Pose> ref = synthetic_reference(50, rng);
  // COLMAP images.txt stores world -> camera (Q = conj(q), T = -R^T c), names carry the times.
  std::string colmap = "# IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME\n";
  std::string csv = "# t, qw, qx, qy, qz\n";
  char buf[512];
  for (std::size_t i = 0; i < ref.size(); ++i) {
    const Eigen::Quaterniond q = ref[i].q.conjugate();
    const Eigen::Vector3d t = -(q * ref[i].p);
    std::snprintf(buf, sizeof buf, "%zu %.15g %.15g %.15g %.15g %.15g %.15g %.15g 1 %.6f.png\n\n", i + 1, q.w(), q.x(),
                  q.y(), q.z(), t.x(), t.y(), t.z(), ref[i].t);
    colmap += buf;
    std::snprintf(buf, sizeof buf, "%.9f, %.15g, %.15g, %.15g, %.15g\n", ref[i].t, ref[i].q.w(), ref[i].q.x(),
                  ref[i].q.y(), ref[i].q.z());
    csv += buf;
  }
  write_file(dir_ + "/ref.txt", tum_text(ref));
  write_file(dir_ + "/images.txt", colmap);
  write_file(dir_ + "/rot.csv", csv);
  const auto c = run_cli("evaluate '" + dir_ + "/ref.txt' '" + dir_ + "/images.txt' --estimate-format colmap --json");
  ASSERT_EQ(c.exit_code, 0) << c.err;
  EXPECT_EQ(json_value(c.out, {"matched"}), 50);
  EXPECT_LT(json_value(c.out, {"translation_m", "max"}), 1e-6);
  EXPECT_LT(json_value(c.out, {"rotation_deg", "max"}), 1e-5);
  // A rotation-only CSV (time, quaternion): orientation errors only, aligned by rotation.
  const auto s = run_cli("evaluate '" + dir_ + "/ref.txt' '" + dir_ + "/rot.csv' --estimate-format csv --align rotation "
                         "--json");
  ASSERT_EQ(s.exit_code, 0) << s.err;
  EXPECT_NE(s.out.find("\"has_positions\": false"), std::string::npos) << s.out;
  EXPECT_LT(json_value(s.out, {"rotation_deg", "max"}), 1e-5);
  // se3 needs positions: a clear error.
  const auto bad = run_cli("evaluate '" + dir_ + "/ref.txt' '" + dir_ + "/rot.csv' --estimate-format csv --align se3");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("needs positions"), std::string::npos) << bad.err;
}

TEST_F(EvaluateTest, BadInputSaysWhatAndWhere) {
  std::mt19937_64 rng(14);
  const std::vector<Pose> ref = synthetic_reference(20, rng);
  write_file(dir_ + "/ref.txt", tum_text(ref));
  write_file(dir_ + "/bad.txt", tum_text(ref) + "1010.0 1 2 x 0 0 0 1\n");
  auto r = run_cli("evaluate '" + dir_ + "/ref.txt' '" + dir_ + "/bad.txt'");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("bad.txt:22:"), std::string::npos) << r.err;
  // No match: both time ranges in the message.
  std::vector<Pose> late = ref;
  for (Pose& p : late) p.t += 500;
  write_file(dir_ + "/late.txt", tum_text(late));
  r = run_cli("evaluate '" + dir_ + "/ref.txt' '" + dir_ + "/late.txt' --per-pose '" + dir_ + "/pp.csv'");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("no pose matched"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("[1000, 1000.95] s"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("[1500, 1500.95] s"), std::string::npos) << r.err;
  EXPECT_FALSE(file_exists(dir_ + "/pp.csv"));  // nothing half written
  // A degenerate alignment (positions on a line) is refused, saying so.
  std::vector<Pose> line = ref;
  for (std::size_t i = 0; i < line.size(); ++i) line[i].p = Eigen::Vector3d(static_cast<double>(i), 0, 0);
  write_file(dir_ + "/line.txt", tum_text(line));
  r = run_cli("evaluate '" + dir_ + "/line.txt' '" + dir_ + "/line.txt' --align se3");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("alignment refused"), std::string::npos) << r.err;
  // Usage.
  EXPECT_EQ(run_cli("evaluate '" + dir_ + "/ref.txt'").exit_code, 2);
  EXPECT_EQ(run_cli("evaluate '" + dir_ + "/ref.txt' '" + dir_ + "/ref.txt' --align se4").exit_code, 2);
  EXPECT_EQ(run_cli("evaluate '" + dir_ + "/ref.txt' '" + dir_ + "/ref.txt' --delta 2").exit_code, 2);
  EXPECT_EQ(run_cli("evaluate '" + dir_ + "/ref.txt' '" + dir_ + "/nope.txt'").exit_code, 2);
  // KITTI poses without times and of other lengths cannot pair by index.
  write_file(dir_ + "/a.kitti", "1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 1 0 1 0 0 0 0 1 0\n");
  write_file(dir_ + "/b.kitti", "1 0 0 0 0 1 0 0 0 0 1 0\n");
  r = run_cli("evaluate '" + dir_ + "/a.kitti' '" + dir_ + "/b.kitti' --format kitti");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("times file"), std::string::npos) << r.err;
  write_file(dir_ + "/times.txt", "0\n0.1\n0.2\n");
  r = run_cli("evaluate '" + dir_ + "/a.kitti' '" + dir_ + "/a.kitti' --format kitti --times '" + dir_ + "/times.txt'");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("3 times for the 2 poses"), std::string::npos) << r.err;
  // --times-file (convert's name) and the old --times read the same file; both at once is a usage error.
  write_file(dir_ + "/times2.txt", "0\n0.1\n");
  const auto old_name = run_cli("evaluate '" + dir_ + "/a.kitti' '" + dir_ + "/a.kitti' --format kitti --json --times '" +
                                dir_ + "/times2.txt'");
  const auto new_name = run_cli("evaluate '" + dir_ + "/a.kitti' '" + dir_ + "/a.kitti' --format kitti --json --times-file '" +
                                dir_ + "/times2.txt'");
  EXPECT_EQ(old_name.exit_code, 0) << old_name.err;
  EXPECT_EQ(new_name.exit_code, 0) << new_name.err;
  EXPECT_EQ(old_name.out, new_name.out);
  r = run_cli("evaluate '" + dir_ + "/a.kitti' '" + dir_ + "/a.kitti' --format kitti --times '" + dir_ +
              "/times2.txt' --times-file '" + dir_ + "/times2.txt'");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("old spelling of --times-file"), std::string::npos) << r.err;
}

TEST_F(EvaluateTest, PlotWritesAPngOrSaysWhatIsMissing) {
  std::mt19937_64 rng(15);
  const std::vector<Pose> ref = synthetic_reference(100, rng);
  write_file(dir_ + "/ref.txt", tum_text(ref));
  auto r = run_cli("evaluate '" + dir_ + "/ref.txt' '" + dir_ + "/ref.txt' --plot '" + dir_ + "/e.png' --per-pose '" +
                   dir_ + "/pp.csv'",
                   "");
  const bool have_matplotlib = std::system("/usr/bin/python3 -c 'import matplotlib' >/dev/null 2>&1") == 0;
  {
    // A python that does not exist: a clear error, and neither output appears.
    const std::string cmd = std::string("ROTKIT_PYTHON=/nonexistent/python3 '") + ROTKIT_CLI_PATH + "' evaluate '" +
                            dir_ + "/ref.txt' '" + dir_ + "/ref.txt' --plot '" + dir_ + "/g.png' --per-pose '" + dir_ +
                            "/pg.csv' 2>/dev/null";
    const int status = std::system(cmd.c_str());
    EXPECT_EQ(WEXITSTATUS(status), 2);
    EXPECT_FALSE(file_exists(dir_ + "/g.png"));
    EXPECT_FALSE(file_exists(dir_ + "/pg.csv"));
  }
  if (!have_matplotlib) GTEST_SKIP() << "matplotlib is not installed for /usr/bin/python3: the PNG is not checked";
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string png = rotkit_test::read_file(dir_ + "/e.png");
  ASSERT_GT(png.size(), 1000u);
  EXPECT_EQ(png.substr(1, 3), "PNG");
  EXPECT_TRUE(file_exists(dir_ + "/pp.csv"));
  EXPECT_TRUE(rotkit_test::directory_entries(dir_).count("e.png"));
  for (const std::string& name : rotkit_test::directory_entries(dir_)) {
    EXPECT_EQ(name.find(".tmp-"), std::string::npos) << name;  // no temporary file left
  }
}

// ---- the shared real files ----

std::string shared(const std::string& name) {
  return std::string(ROTKIT_SHARED_DATA_DIR) + "/trajectories/" + name;
}

TEST(EvaluateSharedData, TumAndEurocApeAgreeWithAnIndependentComputation) {
  const std::string gt = shared("freiburg1_xyz-groundtruth.txt"), est = shared("freiburg1_xyz-rgbdslam.txt");
  const std::string euroc = shared("V102_groundtruth.csv"), euroc_est = shared("V102.txt");
  if (!file_exists(gt) || !file_exists(est) || !file_exists(euroc) || !file_exists(euroc_est)) {
    GTEST_SKIP() << "shared trajectories not found under " << ROTKIT_SHARED_DATA_DIR << "/trajectories";
  }
  const Ape tum = reference_ape(read_tum(gt), read_tum(est), 0.01, 0.0, false);
  auto r = run_cli("evaluate '" + gt + "' '" + est + "' --align se3 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(json_value(r.out, {"matched"}), static_cast<double>(tum.matched));
  EXPECT_NEAR(json_value(r.out, {"translation_m", "rmse"}), tum.translation_rmse, 1e-9);
  EXPECT_NEAR(json_value(r.out, {"rotation_deg", "rmse"}), tum.rotation_rmse_deg, 1e-7);

  const Ape eu = reference_ape(read_euroc(euroc), read_tum(euroc_est), 0.01, 0.0, true);
  r = run_cli("evaluate '" + euroc + "' '" + euroc_est + "' --format euroc --estimate-format tum --align sim3 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(json_value(r.out, {"matched"}), static_cast<double>(eu.matched));
  EXPECT_NEAR(json_value(r.out, {"alignment", "scale"}), eu.scale, 1e-9);
  EXPECT_NEAR(json_value(r.out, {"translation_m", "rmse"}), eu.translation_rmse, 1e-9);
  EXPECT_NEAR(json_value(r.out, {"rotation_deg", "rmse"}), eu.rotation_rmse_deg, 1e-7);
}

TEST(EvaluateSharedData, KittiDriftFollowsTheDevkit) {
  const std::string gt = shared("KITTI_00_gt.txt"), est = shared("KITTI_00_ORB.txt"), times = shared("KITTI_00_gt_times.txt");
  if (!file_exists(gt) || !file_exists(est) || !file_exists(times)) {
    GTEST_SKIP() << "shared KITTI files not found under " << ROTKIT_SHARED_DATA_DIR << "/trajectories";
  }
  const auto g = read_kitti(gt), e = read_kitti(est);
  ASSERT_EQ(g.size(), e.size());
  // evaluate_odometry.cpp: trajectoryDistances, lastFrameFromSegmentLength, step 10, lengths 100..800.
  std::vector<double> dist(g.size(), 0.0);
  for (std::size_t i = 1; i < g.size(); ++i) {
    dist[i] = dist[i - 1] + (g[i].topRightCorner<3, 1>() - g[i - 1].topRightCorner<3, 1>()).norm();
  }
  double t_err = 0, r_err = 0;
  std::size_t n = 0;
  for (std::size_t first = 0; first < g.size(); first += 10) {
    for (double len : {100., 200., 300., 400., 500., 600., 700., 800.}) {
      std::size_t last = 0;
      bool found = false;
      for (std::size_t i = first; i < dist.size(); ++i) {
        if (dist[i] > dist[first] + len) {
          last = i;
          found = true;
          break;
        }
      }
      if (!found) continue;
      const Eigen::Matrix4d pose_error = (e[first].inverse() * e[last]).inverse() * (g[first].inverse() * g[last]);
      const double d = 0.5 * (pose_error(0, 0) + pose_error(1, 1) + pose_error(2, 2) - 1.0);
      r_err += std::acos(std::max(-1.0, std::min(1.0, d))) / len;
      t_err += pose_error.topRightCorner<3, 1>().norm() / len;
      ++n;
    }
  }
  const auto r = run_cli("evaluate '" + gt + "' '" + est + "' --format kitti --times-file '" + times + "' --metric kitti --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(json_value(r.out, {"kitti_segments"}), static_cast<double>(n));
  EXPECT_NEAR(json_value(r.out, {"kitti_translation_percent"}), 100 * t_err / static_cast<double>(n), 1e-9);
  // acos loses digits near 0 (the devkit's formula): agreement to 1e-6 deg/100 m.
  EXPECT_NEAR(json_value(r.out, {"kitti_rotation_deg_per_100m"}), 100 * r_err / static_cast<double>(n) * 180 / kPi,
              1e-6);
}

}  // namespace
