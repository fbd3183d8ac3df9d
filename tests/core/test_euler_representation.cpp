// Euler angles against scipy's vectors (tests/core/data/euler_scipy.csv, made
// by scripts/gen_euler_vectors.py), typed round trips, sequence parsing, and
// the Representation rows used by the command line.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "core_test_util.h"
#include "rotkit/core/error.h"
#include "rotkit/core/euler.h"
#include "rotkit/core/representation.h"

namespace rotkit::test {
namespace {

struct ScipyRow {
  int line = 0;
  std::string seq, kind;
  Eigen::Vector3d in, out;
  Eigen::Quaterniond q;
  bool lock = false;
};

std::vector<ScipyRow> read_scipy_rows() {
  const std::string path = std::string(ROTKIT_SOURCE_DIR) + "/tests/core/data/euler_scipy.csv";
  std::ifstream file(path);
  if (!file) ADD_FAILURE() << "cannot open " << path;
  std::vector<ScipyRow> rows;
  std::string text;
  int line = 0;
  while (std::getline(file, text)) {
    ++line;
    if (text.empty() || text[0] == '#' || text.rfind("seq,", 0) == 0) continue;
    std::stringstream ss(text);
    std::vector<std::string> f;
    std::string cell;
    while (std::getline(ss, cell, ',')) f.push_back(cell);
    if (f.size() != 13) {
      ADD_FAILURE() << path << ":" << line << ": expected 13 fields, got " << f.size();
      continue;
    }
    ScipyRow r;
    r.line = line;
    r.seq = f[0];
    r.kind = f[1];
    r.in = Eigen::Vector3d(std::stod(f[2]), std::stod(f[3]), std::stod(f[4]));
    r.q = Eigen::Quaterniond(std::stod(f[5]), std::stod(f[6]), std::stod(f[7]), std::stod(f[8]));
    r.out = Eigen::Vector3d(std::stod(f[9]), std::stod(f[10]), std::stod(f[11]));
    r.lock = f[12] == "1";
    rows.push_back(r);
  }
  return rows;
}

double angle_diff(double a, double b) {
  return std::abs(std::remainder(a - b, 2 * pi<double>()));
}

TEST(EulerScipy, AllSequencesAgreeWithScipy) {
  const auto rows = read_scipy_rows();
  ASSERT_EQ(rows.size(), 24u * 44u) << "regenerate with scripts/gen_euler_vectors.py";
  double worst_from = 0, worst_to = 0, worst_to_near_lock = 0, worst_lock_rotation = 0;
  int locks = 0;
  for (const ScipyRow& r : rows) {
    SCOPED_TRACE(::testing::Message() << "euler_scipy.csv:" << r.line << " " << r.seq << " " << r.kind);
    const EulerSequence seq = EulerSequence::parse(r.seq);
    // Angles -> quaternion, for any input angles.
    const Eigen::Quaterniond q = quat_from_euler(r.in, seq);
    const double from = angle_between(q, r.q);
    worst_from = std::max(worst_from, from);
    // A few units of rounding on each side (scipy's quaternion and ours).
    EXPECT_LE(from, 4e-15);
    EXPECT_LE(angle_between(Eigen::Quaterniond(matrix_from_euler(r.in, seq)), r.q), 4e-15);
    // Degrees give the same rotation.
    EXPECT_LE(angle_between(quat_from_euler(Eigen::Vector3d(r.in * 180 / pi<double>()), seq, AngleUnit::degrees), r.q),
              1e-14);
    // Quaternion -> angles.
    const EulerAngles<double> e = euler_from_quat(r.q, seq);
    EXPECT_EQ(e.gimbal_lock, r.lock);
    EXPECT_LE(angle_between(quat_from_euler(e.angles, seq), r.q), 4e-15);  // reproduces the rotation
    // Ranges.
    EXPECT_GT(e.angles[0], -pi<double>());
    EXPECT_LE(e.angles[0], pi<double>());
    EXPECT_GT(e.angles[2], -pi<double>());
    EXPECT_LE(e.angles[2], pi<double>());
    if (seq.proper()) {
      EXPECT_GE(e.angles[1], 0.0);
      EXPECT_LE(e.angles[1], pi<double>());
    } else {
      EXPECT_GE(e.angles[1], -pi<double>() / 2);
      EXPECT_LE(e.angles[1], pi<double>() / 2);
    }
    if (r.lock) {
      // At lock only the rotation and rotkit's convention (third angle 0) are
      // compared; scipy sets the third angle to 0 too.
      ++locks;
      EXPECT_EQ(e.angles[2], 0.0);
      EXPECT_EQ(r.out[2], 0.0);
      worst_lock_rotation = std::max(worst_lock_rotation, angle_between(quat_from_euler(e.angles, seq), r.q));
      EXPECT_LE(angle_between(quat_from_euler(r.out, seq), r.q), 1e-7);  // scipy's own answer, 1e-7 lock band
    } else {
      double d = 0;
      for (int k = 0; k < 3; ++k) d = std::max(d, angle_diff(e.angles[k], r.out[k]));
      // The first and third angles are ill-conditioned 1e-6 from lock (error
      // ~ eps / 1e-6 in either implementation).
      if (r.kind == "near_gimbal") {
        worst_to_near_lock = std::max(worst_to_near_lock, d);
        EXPECT_LE(d, 1e-8);
      } else {
        worst_to = std::max(worst_to, d);
        EXPECT_LE(d, 1e-12);
      }
    }
  }
  EXPECT_EQ(locks, 24 * 8);
  std::cout << "scipy vectors: " << rows.size() << " rows; worst |angles->quat| " << worst_from
            << " rad, worst |quat->angles| " << worst_to << " rad (" << worst_to_near_lock
            << " rad 1e-6 from lock), worst lock reproduction " << worst_lock_rotation << " rad\n";
}

TEST(EulerScipy, AWiderGimbalBandTradesPrecisionAsDocumented) {
  // With the band widened to 1e-5 (like scipy's 1e-7, wider), the rows 1e-6
  // from the lock are flagged, get third angle 0, and reproduce the rotation
  // only to 2 delta = 2e-6 (the default band keeps them exact, see above).
  int flagged = 0;
  double worst = 0;
  for (const ScipyRow& r : read_scipy_rows()) {
    if (r.kind != "near_gimbal") continue;
    const EulerSequence seq = EulerSequence::parse(r.seq);
    const EulerAngles<double> e = euler_from_quat(r.q, seq, AngleUnit::radians, 1e-5);
    EXPECT_TRUE(e.gimbal_lock) << "euler_scipy.csv:" << r.line;
    EXPECT_EQ(e.angles[2], 0.0);
    flagged += e.gimbal_lock;
    const double err = angle_between(quat_from_euler(e.angles, seq), r.q);
    worst = std::max(worst, err);
    EXPECT_LE(err, 2e-6 + 1e-15) << "euler_scipy.csv:" << r.line;
  }
  EXPECT_EQ(flagged, 24 * 4);
  EXPECT_GT(worst, 1e-9);  // the band really costs precision
  std::cout << "gimbal band 1e-5: worst reproduction 1e-6 from the lock " << worst << " rad\n";
}

template <typename T>
class EulerTyped : public ::testing::Test {};
TYPED_TEST_SUITE(EulerTyped, ScalarTypes);

TYPED_TEST(EulerTyped, RoundTripsInEverySequence) {
  using T = TypeParam;
  const auto qs = random_quats<T>(300, 111);
  const double tol = static_cast<double>(eps_tol<T>(32));
  for (const EulerSequence& seq : EulerSequence::all()) {
    SCOPED_TRACE(seq.name());
    for (const auto& q : qs) {
      const EulerAngles<T> e = euler_from_quat(q, seq);
      EXPECT_LE(angle_between(quat_from_euler(e.angles, seq), q), tol);
      const EulerAngles<T> em = euler_from_matrix(matrix_from_quat(q), seq);
      EXPECT_LE(angle_between(matrix_from_euler(em.angles, seq), matrix_from_quat(q)), tol);
      // Degrees.
      const EulerAngles<T> ed = euler_from_quat(q, seq, AngleUnit::degrees);
      EXPECT_LE((ed.angles * T(pi<double>() / 180) - e.angles).norm(), eps_tol<T>(64));
      EXPECT_LE(angle_between(quat_from_euler(ed.angles, seq, AngleUnit::degrees), q), tol);
    }
    // Exactly at lock, both singular values, flag set, third angle 0.
    const std::vector<double> locks = seq.proper() ? std::vector<double>{0.0, pi<double>()}
                                                   : std::vector<double>{pi<double>() / 2, -pi<double>() / 2};
    for (double lock : locks) {
      const Vector3<T> a(T(0.7), T(lock), T(-0.4));
      const Quaternion<T> q = quat_from_euler(a, seq);
      const EulerAngles<T> e = euler_from_quat(q, seq);
      EXPECT_TRUE(e.gimbal_lock) << "second angle " << lock;
      EXPECT_EQ(e.angles[2], T(0));
      EXPECT_LE(angle_between(quat_from_euler(e.angles, seq), q), tol);
    }
    // Away from lock the flag is clear.
    EXPECT_FALSE(euler_from_quat(quat_from_euler(Vector3<T>(T(0.7), T(seq.proper() ? 1.0 : 0.3), T(-0.4)), seq), seq)
                     .gimbal_lock);
  }
}

TEST(EulerSequence, ParsesScipyNamesAndRejectsOthers) {
  const EulerSequence zyx = EulerSequence::parse("ZYX");
  EXPECT_TRUE(zyx.intrinsic);
  EXPECT_EQ(zyx.axes, (std::array<int, 3>{2, 1, 0}));
  EXPECT_FALSE(zyx.proper());
  const EulerSequence xyx = EulerSequence::parse("xyx");
  EXPECT_FALSE(xyx.intrinsic);
  EXPECT_TRUE(xyx.proper());
  EXPECT_EQ(xyx.name(), "xyx");
  int count = 0;
  for (const EulerSequence& s : EulerSequence::all()) {
    EXPECT_EQ(EulerSequence::parse(s.name()).name(), s.name());
    ++count;
  }
  EXPECT_EQ(count, 24);
  auto message = [](const std::string& name) {
    try {
      EulerSequence::parse(name);
    } catch (const InvalidInput& e) {
      return std::string(e.what());
    }
    return std::string("no throw");
  };
  EXPECT_NE(message("").find("three axis letters"), std::string::npos);
  EXPECT_NE(message("ZYXZ").find("three axis letters"), std::string::npos);
  EXPECT_NE(message("xYz").find("mixes upper case"), std::string::npos);
  EXPECT_NE(message("XXY").find("repeats an axis"), std::string::npos);
  EXPECT_NE(message("XYY").find("repeats an axis"), std::string::npos);
  EXPECT_NE(message("abc").find("'a', not one of x, y, z"), std::string::npos) << message("abc");
  EXPECT_NE(message("X1Z").find("not one of x, y, z"), std::string::npos);
}

// ---- Representation ----

RepresentationOptions options(QuatOrder order = QuatOrder::wxyz, AngleUnit unit = AngleUnit::radians) {
  RepresentationOptions o;
  o.order = order;
  o.unit = unit;
  return o;
}

TEST(Representation, ParseNamesAndSizes) {
  const std::vector<std::pair<std::string, int>> names = {{"quat", 4},       {"matrix", 9}, {"rotvec", 3},
                                                          {"axis-angle", 4}, {"mrp", 3},    {"euler:ZYX", 3},
                                                          {"euler:xyz", 3}};
  for (const auto& [name, size] : names) {
    const Representation rep = Representation::parse(name);
    EXPECT_EQ(rep.name(), name);
    EXPECT_EQ(rep.size(), size);
  }
  for (const std::string bad : {"", "quaternion", "Quat", "euler", "euler:", "euler:ZYXX", "euler:xYz", "rotvec "}) {
    EXPECT_THROW(Representation::parse(bad), InvalidInput) << "'" << bad << "'";
  }
  try {
    Representation::parse("quaternion");
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("unknown representation 'quaternion'"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("euler:SEQ"), std::string::npos);
  }
}

TEST(Representation, EveryRepresentationRoundTrips) {
  const auto qs = random_quats<double>(200, 121);
  std::vector<Representation> reps;
  for (const char* name : {"quat", "matrix", "rotvec", "axis-angle", "mrp"}) reps.push_back(Representation::parse(name));
  for (const EulerSequence& s : EulerSequence::all()) reps.push_back(Representation::parse("euler:" + s.name()));
  for (const Representation& rep : reps) {
    for (const auto order : {QuatOrder::wxyz, QuatOrder::xyzw}) {
      for (const auto unit : {AngleUnit::radians, AngleUnit::degrees}) {
        for (const auto& q : qs) {
          double values[9];
          values_from_rotation(q, rep, options(order, unit), values);
          const Eigen::Quaterniond back = rotation_from_values(values, rep, options(order, unit));
          EXPECT_LE(angle_between(back, q), 1e-14) << rep.name();
          EXPECT_GE(back.w(), 0.0);
        }
      }
    }
  }
  // Explicit orders and units.
  const double xyzw[4] = {0, 0, std::sqrt(0.5), std::sqrt(0.5)};
  const Eigen::Quaterniond z90 = rotation_from_values(xyzw, Representation::parse("quat"), options(QuatOrder::xyzw));
  EXPECT_LE(angle_between(z90, quat_from_rotvec(Eigen::Vector3d(0, 0, pi<double>() / 2))), 1e-15);
  const double deg[3] = {0, 0, 90};
  EXPECT_LE(angle_between(rotation_from_values(deg, Representation::parse("rotvec"),
                                               options(QuatOrder::wxyz, AngleUnit::degrees)),
                          z90),
            1e-15);
  const double aa[4] = {0, 0, 1, 90};
  EXPECT_LE(angle_between(rotation_from_values(aa, Representation::parse("axis-angle"),
                                               options(QuatOrder::wxyz, AngleUnit::degrees)),
                          z90),
            1e-15);
  // Matrix rows are row-major.
  const double m[9] = {0, -1, 0, 1, 0, 0, 0, 0, 1};
  EXPECT_LE(angle_between(rotation_from_values(m, Representation::parse("matrix"), options()), z90), 1e-15);
}

TEST(Representation, RotationFromValuesRejectsNonRotations) {
  auto message = [](const std::vector<double>& v, const std::string& rep) {
    try {
      rotation_from_values(v.data(), Representation::parse(rep), options());
    } catch (const InvalidInput& e) {
      return std::string(e.what());
    }
    return std::string("no throw");
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_NE(message({0, 0, 0, 0}, "quat").find("zero norm"), std::string::npos);
  EXPECT_NE(message({2, 0, 0, 0}, "quat").find("norm 2"), std::string::npos);
  EXPECT_NE(message({1, nan, 0, 0}, "quat").find("quat value 2 is not finite"), std::string::npos)
      << message({1, nan, 0, 0}, "quat");
  EXPECT_NE(message({1, 0, 0, 0, 1, 0, 0, 0, -1}, "matrix").find("det -1 < 0"), std::string::npos);
  EXPECT_NE(message({1, 0, 0, 0, 1, 0, 0, 0, 1.1}, "matrix").find("not orthonormal"), std::string::npos);
  EXPECT_NE(message({1, 0, 0, 0, 1, 0, 0, 0, inf}, "matrix").find("not finite"), std::string::npos);
  EXPECT_NE(message({0, 0, 0, 1}, "axis-angle").find("zero axis"), std::string::npos);
  EXPECT_NE(message({0, 0, 2, 1}, "axis-angle").find("not 1"), std::string::npos);
  EXPECT_NE(message({nan, 0, 0}, "rotvec").find("not finite"), std::string::npos);
  EXPECT_NE(message({0, inf, 0}, "mrp").find("not finite"), std::string::npos);
  EXPECT_NE(message({0, 0, nan}, "euler:ZYX").find("euler:ZYX value 3 is not finite"), std::string::npos);
  // Rounding noise within the tolerance is accepted and projected.
  const Eigen::Quaterniond q = rotation_from_values(std::vector<double>{1 + 5e-7, 0, 0, 0}.data(),
                                                    Representation::parse("quat"), options());
  EXPECT_NEAR(q.norm(), 1.0, 1e-15);
  const Eigen::Quaterniond r = rotation_from_values(std::vector<double>{1, 1e-7, 0, 0, 1, 0, 0, 0, 1}.data(),
                                                    Representation::parse("matrix"), options());
  EXPECT_NEAR(r.norm(), 1.0, 1e-15);
}

}  // namespace
}  // namespace rotkit::test
