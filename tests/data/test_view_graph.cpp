// read_view_graph / read_pose_graph / write_view_graph (pose_graph.h): the
// core ViewGraph from every graph format, in one pass (standard input, .gz),
// renormalized, with arbitrary int64 ids, FILE:LINE errors; g2o EDGE_SE2 and
// TORO EDGE2 as rotations about z; every real graph of ../shared/data read
// with the counts and id ranges its text has (counted here independently);
// 1DSfM's EGs.txt convention checked on the real Madrid Metropolis file.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <random>
#include <set>
#include <sstream>
#include <unordered_map>

#include <fcntl.h>

#include "data_test_util.h"
#include "rotkit/core/core.h"
#include "rotkit/data/pose_graph.h"
#include "rotkit/data/rotation_writer.h"
#include "rotkit/data/text_source.h"
#include "monte_carlo.h"

using namespace rotkit;
using namespace rotkit::data;
using rotkit_data_test::angle_between;
using rotkit_data_test::shared_data;
using rotkit_data_test::write_text;

namespace {

// Every message a bad graph gives, with the exception's type checked.
std::string error_of(const std::string& path, const std::string& format, bool lenient = false) {
  try {
    GraphReadOptions o;
    o.lenient = lenient;
    read_view_graph(path, format, o);
  } catch (const InvalidInput& e) {
    return e.what();
  }
  return "(no error)";
}

std::string g2o_edge(long long i, long long j, const Eigen::Quaterniond& q, double info_rot = 1.0) {
  std::ostringstream s;
  s.precision(17);
  s << "EDGE_SE3:QUAT " << i << ' ' << j << " 0 0 0 " << q.x() << ' ' << q.y() << ' ' << q.z() << ' ' << q.w();
  const double upper[21] = {1, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, info_rot, 0, 0, info_rot, 0, info_rot};
  for (double v : upper) s << ' ' << v;
  return s.str() + "\n";
}

std::string g2o_vertex(long long id) { return "VERTEX_SE3:QUAT " + std::to_string(id) + " 0 0 0 0 0 0 1\n"; }

void expect_same_graph(const ViewGraph& a, const ViewGraph& b, double tol, const std::string& what) {
  EXPECT_EQ(a.views, b.views) << what;
  ASSERT_EQ(a.edges.size(), b.edges.size()) << what;
  for (std::size_t k = 0; k < a.edges.size(); ++k) {
    EXPECT_EQ(a.edges[k].from, b.edges[k].from) << what << " edge " << k;
    EXPECT_EQ(a.edges[k].to, b.edges[k].to) << what << " edge " << k;
    EXPECT_LE(angle_between(a.edges[k].rotation, b.edges[k].rotation), tol) << what << " edge " << k;
    EXPECT_LE((a.edges[k].information - b.edges[k].information).norm(),
              1e-15 * a.edges[k].information.norm())
        << what << " edge " << k;
  }
}

// Standard input redirected from a file for one call.
template <typename F>
auto with_stdin(const std::string& path, F&& f) {
  const int saved = ::dup(0);
  const int fd = ::open(path.c_str(), O_RDONLY);
  EXPECT_GE(fd, 0);
  ::dup2(fd, 0);
  ::close(fd);
  struct Restore {
    int saved;
    ~Restore() {
      ::dup2(saved, 0);
      ::close(saved);
    }
  } restore{saved};
  return f();
}

}  // namespace

// ---- one pass: standard input and .gz ---------------------------------------

TEST(DataViewGraph, ReadsStandardInputAndGzipInOnePass) {
  const std::string text = "# a small graph\n" + g2o_vertex(5) + g2o_vertex(-3) + g2o_vertex(9) +
                           g2o_edge(5, -3, Eigen::Quaterniond(0.5, 0.5, 0.5, 0.5), 4.0) +
                           g2o_edge(-3, 9, Eigen::Quaterniond(0, 1, 0, 0), 8.0);
  const std::string path = write_text("stdin.g2o", text);
  const ViewGraph file = read_view_graph(path, "g2o");
  EXPECT_EQ(file.source, path);
  EXPECT_EQ(file.views, (std::vector<ViewId>{5, -3, 9}));
  ASSERT_EQ(file.edges.size(), 2u);
  EXPECT_EQ(file.edges[0].line, 5u);
  EXPECT_EQ(file.edges[1].line, 6u);
  // g2o's 4 on q.vec ~ e/2 is 1 on e (rad^-2): rotkit's right tangent.
  EXPECT_NEAR(file.edges[0].information(0, 0), 1.0, 1e-15);
  EXPECT_NEAR(file.edges[1].information(2, 2), 2.0, 1e-15);

  const ViewGraph in = with_stdin(path, [] { return read_view_graph("-", "g2o"); });
  EXPECT_EQ(in.source, "<stdin>");
  expect_same_graph(file, in, 0.0, "stdin");
  EXPECT_EQ(in.edges[1].line, 6u);

  if (!gzip_supported()) GTEST_SKIP() << "this build has no zlib";
  const std::string gz = path + ".gz";
  ASSERT_EQ(std::system(("gzip -c '" + path + "' > '" + gz + "'").c_str()), 0);
  const ViewGraph zipped = read_view_graph(gz, "g2o");
  expect_same_graph(file, zipped, 0.0, "gz");
  EXPECT_EQ(zipped.edges[1].line, 6u);
}

// ---- renormalization ----------------------------------------------------------

// A quaternion written 1e-4 off unit norm (as real g2o files have them) gives
// the same edge as the exact one: renormalized on reading, to rounding.
TEST(DataViewGraph, QuaternionsOffUnitNormAreRenormalized) {
  std::mt19937_64 rng(3);
  std::string exact = g2o_vertex(0) + g2o_vertex(1), off = exact, far = exact;
  std::vector<Eigen::Quaterniond> qs;
  for (int k = 0; k < 50; ++k) {
    const Eigen::Quaterniond q = uniform_rotation(rng);
    qs.push_back(q);
    const double scale = k % 2 ? 1 + 1e-4 : 1 - 1e-4;
    exact += g2o_edge(0, 1, q);
    off += g2o_edge(0, 1, Eigen::Quaterniond(q.coeffs() * scale));
  }
  const ViewGraph a = read_view_graph(write_text("exact.g2o", exact), "g2o");
  const ViewGraph b = read_view_graph(write_text("off.g2o", off), "g2o");
  ASSERT_EQ(b.edges.size(), 50u);
  for (std::size_t k = 0; k < 50; ++k) {
    EXPECT_LT(std::abs(b.edges[k].rotation.norm() - 1.0), 1e-15) << k;
    EXPECT_LT((b.edges[k].rotation.coeffs() - a.edges[k].rotation.coeffs()).cwiseAbs().maxCoeff(), 4e-16) << k;
  }
  // The tolerance: 1e-3 by default, a looser one when asked.
  far += g2o_edge(0, 1, Eigen::Quaterniond(qs[0].coeffs() * 1.01));
  const std::string far_path = write_text("far.g2o", far);
  EXPECT_NE(error_of(far_path, "g2o").find(":3: quaternion has norm 1.01"), std::string::npos) << error_of(far_path, "g2o");
  GraphReadOptions loose;
  loose.tolerance = 0.05;
  const ViewGraph c = read_view_graph(far_path, "g2o", loose);
  EXPECT_LT(std::abs(c.edges[0].rotation.norm() - 1.0), 1e-15);
}

// ---- ids ----------------------------------------------------------------------

TEST(DataViewGraph, ArbitraryInt64IdsAreKeptEndToEndInEveryFormat) {
  const ViewId lo = std::numeric_limits<ViewId>::min(), hi = std::numeric_limits<ViewId>::max();
  const std::vector<ViewId> ids = {hi, -7, lo, 1000000000000LL, 0, -1};
  ViewGraph g;
  g.source = "ids";
  g.views = ids;
  std::mt19937_64 rng(4);
  for (std::size_t k = 0; k < ids.size(); ++k) {
    RelativeRotation e;
    e.from = ids[k];
    e.to = ids[(k + 1) % ids.size()];
    e.rotation = uniform_rotation(rng);
    Eigen::Matrix3d a = Eigen::Matrix3d::Random();
    e.information = a * a.transpose() + Eigen::Matrix3d::Identity();
    g.edges.push_back(e);
  }
  for (const char* f : {"g2o", "toro", "egs"}) {
    std::ostringstream text;
    write_view_graph(text, g, f);
    const ViewGraph back = read_view_graph(write_text(std::string("ids.") + f, text.str()), f);
    const bool has_views = std::string(f) != "egs";
    EXPECT_EQ(back.views, has_views ? ids : std::vector<ViewId>{}) << f;
    ASSERT_EQ(back.edges.size(), g.edges.size()) << f;
    for (std::size_t k = 0; k < g.edges.size(); ++k) {
      EXPECT_EQ(back.edges[k].from, g.edges[k].from) << f;
      EXPECT_EQ(back.edges[k].to, g.edges[k].to) << f;
    }
  }
  // Beyond int64: refused, never wrapped.
  const std::string over = write_text("over.g2o", g2o_edge(0, 1, Eigen::Quaterniond::Identity()) +
                                                      "EDGE_SE3:QUAT 9223372036854775808 1 0 0 0 0 0 0 1 1 0 0 0 0 0 "
                                                      "1 0 0 0 0 1 0 0 0 1 0 0 1 0 1\n");
  EXPECT_NE(error_of(over, "g2o").find(":2: vertex id '9223372036854775808' is out of range"), std::string::npos)
      << error_of(over, "g2o");
}

// ---- the writer ---------------------------------------------------------------

// read(write(g)) == g: views, ends, rotations to rounding, information to
// rounding (g2o stores 4 times rotkit's block; TORO the block itself).
TEST(DataViewGraph, WriteThenReadGivesTheSameGraph) {
  std::mt19937_64 rng(21);
  ViewGraph g;
  g.source = "round trip";
  for (int k = 0; k < 40; ++k) g.views.push_back(-1000 + 37 * k);
  std::uniform_int_distribution<int> pick(0, 39);
  while (g.edges.size() < 120) {
    RelativeRotation e;
    e.from = g.views[pick(rng)];
    e.to = g.views[pick(rng)];
    if (e.from == e.to) continue;
    e.rotation = uniform_rotation(rng);
    Eigen::Matrix3d a = Eigen::Matrix3d::Random();
    e.information = 50 * (a * a.transpose() + 0.1 * Eigen::Matrix3d::Identity());
    g.edges.push_back(e);
  }
  // Hard rotations: identity, a half turn (w = 0), antipodal sign.
  g.edges[0].rotation = Eigen::Quaterniond::Identity();
  g.edges[1].rotation = Eigen::Quaterniond(0, 0, 1, 0);
  g.edges[2].rotation = Eigen::Quaterniond(-0.5, 0.5, -0.5, 0.5);
  std::ostringstream text;
  write_view_graph(text, g, "g2o");
  const ViewGraph back = read_view_graph(write_text("roundtrip.g2o", text.str()), "g2o");
  expect_same_graph(g, back, 4e-16, "g2o");
  std::ostringstream toro;
  write_view_graph(toro, g, "toro");
  // TORO holds roll, pitch, yaw: exact to the rounding of the Euler conversion.
  expect_same_graph(g, read_view_graph(write_text("roundtrip.graph", toro.str()), "toro"), 1e-14, "toro");
  // Vertex estimates are written when given; the identity otherwise.
  std::vector<ViewRotation> estimates = {{g.views[3], Eigen::Quaterniond(0, 1, 0, 0)}};
  std::ostringstream with;
  write_view_graph(with, g, "g2o", estimates);
  const PoseGraph p = read_pose_graph(write_text("estimates.g2o", with.str()), "g2o");
  ASSERT_EQ(p.vertices.size(), g.views.size());
  EXPECT_LT(angle_between(p.vertices[3].rotation, estimates[0].rotation), 1e-16);
  EXPECT_LT(angle_between(p.vertices[4].rotation, Eigen::Quaterniond::Identity()), 1e-16);
  // Not finite: refused, not written.
  g.edges[5].information(0, 0) = std::numeric_limits<double>::infinity();
  std::ostringstream bad;
  EXPECT_THROW(write_view_graph(bad, g, "g2o"), InvalidInput);
  EXPECT_THROW(write_view_graph(bad, g, "csv"), InvalidInput);  // not a graph format
}

// format_exact (every writer's numbers) is the shortest text that reads back
// exactly: strtod gives the same bits (-0 gives 0), and its significant digits
// are as few as printf's smallest %.Pg that reads back (the reference: P from
// 1 to 17, each checked by strtod).
TEST(DataViewGraph, FormatExactIsTheShortestRoundTrip) {
  std::mt19937_64 rng(99);
  std::vector<double> values = {0.0, -0.0, 1.0, -1.0, 0.1, 1.3563, 1305031098.6758, 1e-300, 5e-324,
                                2.2250738585072014e-308, std::numeric_limits<double>::max(), 123456789012345678.0,
                                1e16, 1e17, 0.5, 100.0, 1e23};
  std::uniform_real_distribution<double> u(-1, 1);
  for (int k = 0; k < 20000; ++k) {
    std::uint64_t bits = rng();
    double v;
    std::memcpy(&v, &bits, sizeof v);
    if (std::isfinite(v)) values.push_back(v);
    values.push_back(u(rng));
    values.push_back(std::round(u(rng) * 1e4) / 1e4);  // four decimals, as real files have
  }
  // Significant digits of a decimal text: the mantissa without sign, point,
  // leading and trailing zeros.
  auto significant_digits = [](const std::string& text) {
    std::string m = text.substr(0, text.find_first_of("eE"));
    std::string digits;
    for (char c : m) {
      if (c >= '0' && c <= '9') digits += c;
    }
    digits.erase(0, std::min(digits.find_first_not_of('0'), digits.size()));
    while (!digits.empty() && digits.back() == '0') digits.pop_back();
    return std::max<std::size_t>(digits.size(), 1);
  };
  for (double v : values) {
    const std::string text = format_exact(v);
    const double back = std::strtod(text.c_str(), nullptr);
    const double expected = v == 0.0 ? 0.0 : v;
    ASSERT_EQ(std::memcmp(&back, &expected, sizeof back), 0) << text;
    ASSERT_FALSE(v == 0.0 && text[0] == '-') << text;  // never -0
    // printf's fewest digits that read back, and that text: to_chars' is no
    // longer (it may be shorter: "100" for 1e+02) and, unless it is a whole
    // number in fixed notation (62953732710943162368, shorter than
    // 6.295373271094316e+19: the standard picks the fewer characters), has no
    // more significant digits.
    std::string reference;
    std::size_t shortest = 17;
    for (int p = 1; p <= 17; ++p) {
      char buf[40];
      std::snprintf(buf, sizeof buf, "%.*g", p, v == 0.0 ? 0.0 : v);
      if (std::strtod(buf, nullptr) == expected) {
        shortest = static_cast<std::size_t>(p);
        reference = buf;
        break;
      }
    }
    ASSERT_LE(text.size(), reference.size()) << text << " vs " << reference;
    if (text.find_first_of(".eE") != std::string::npos) {
      ASSERT_LE(significant_digits(text), shortest) << text;
    }
  }
  EXPECT_EQ(format_exact(-0.0), "0");
  EXPECT_EQ(format_exact(1305031098.6758), "1305031098.6758");
  EXPECT_EQ(format_exact(1.3563), "1.3563");
  EXPECT_EQ(format_exact(0.1), "0.1");
}

// ---- bad graphs: FILE:LINE ----------------------------------------------------

TEST(DataViewGraph, BadGraphsSayFileAndLine) {
  const Eigen::Quaterniond q(0.8, 0.6, 0, 0);
  struct Case {
    std::string name, format, text, message;
  } cases[] = {
      {"unknown.g2o", "g2o", g2o_vertex(1) + g2o_vertex(2) + g2o_edge(1, 2, q) + g2o_edge(2, 7, q),
       ":4: edge 2 -> 7 names vertex 7, which the file does not declare (it declares 2 vertices)"},
      {"self.g2o", "g2o", g2o_vertex(1) + g2o_vertex(2) + g2o_edge(1, 2, q) + g2o_edge(2, 2, q),
       ":4: edge 2 -> 2 is a self-loop"},
      {"twice.g2o", "g2o", g2o_vertex(1) + g2o_vertex(2) + g2o_vertex(1) + g2o_edge(1, 2, q),
       ":3: vertex 1 is declared twice"},
      {"nan.g2o", "g2o", g2o_vertex(1) + g2o_vertex(2) + "EDGE_SE3:QUAT 1 2 0 0 0 nan 0 0 1 1 0 0 0 0 0 1 0 0 0 0 1 "
                                                              "0 0 0 1 0 0 1 0 1\n",
       ":3: field 7 is 'nan', a finite number is required"},
      {"zero.g2o", "g2o", g2o_edge(1, 2, Eigen::Quaterniond(0, 0, 0, 0)), ":1: quaternion has zero norm"},
      {"info.g2o", "g2o", g2o_edge(1, 2, q, -1.0), ":1: information matrix: its rotation part is not positive"},
      {"empty.g2o", "g2o", "# nothing\n" + g2o_vertex(1), ":2: no edges in 2 lines (a view graph needs relative "
                                                           "rotations; the file has 1 vertices only)"},
      {"nothing.txt", "egs", "", ": the file is empty: no edges"},
      {"reflection.txt", "egs", "0 1 1 0 0 0 1 0 0 0 1 0 0 1\n1 2 1 0 0 0 1 0 0 0 -1 0 0 1\n",
       ":2: R_ij has det -1 < 0 (a reflection)"},
      {"egs_self.txt", "egs", "4 4 1 0 0 0 1 0 0 0 1 0 0 1\n", ":1: edge 4 -> 4 is a self-loop"},
      {"toro_unknown.graph", "toro", "VERTEX3 1 0 0 0 0 0 0\nEDGE3 1 3 0 0 0 0.1 0 0 1 0 0 0 0 0 1 0 0 0 0 1 0 0 0 1 0 0 1 0 1\n",
       ":2: edge 1 -> 3 names vertex 3"},
      {"se2_info.g2o", "g2o", "EDGE_SE2 0 1 1 0 0.5 1 0 0 1 0 0\n", ":1: information matrix: its rotation part"},
  };
  for (const Case& c : cases) {
    const std::string path = write_text(c.name, c.text);
    const std::string message = error_of(path, c.format);
    EXPECT_EQ(message.rfind(path, 0), 0u) << c.name << ": " << message;
    EXPECT_NE(message.find(c.message), std::string::npos) << c.name << ": " << message;
  }
  // A vertex may come after the edge that names it (checked at the end).
  const ViewGraph late =
      read_view_graph(write_text("late.g2o", g2o_vertex(1) + g2o_edge(1, 2, q) + g2o_vertex(2)), "g2o");
  EXPECT_EQ(late.views, (std::vector<ViewId>{1, 2}));
  // Lenient: the bad records skipped and counted, the rest kept.
  GraphReadOptions lenient;
  lenient.lenient = true;
  const PoseGraph kept = read_pose_graph(
      write_text("lenient.g2o", g2o_vertex(1) + g2o_vertex(2) + g2o_vertex(1) + g2o_edge(1, 2, q) +
                                    g2o_edge(2, 2, q) + g2o_edge(2, 7, q) + "EDGE_SE3:QUAT 1 2 x\n" + g2o_edge(2, 1, q)),
      "g2o", lenient);
  EXPECT_EQ(kept.graph.views, (std::vector<ViewId>{1, 2}));
  ASSERT_EQ(kept.graph.edges.size(), 2u);
  EXPECT_EQ(kept.graph.edges[1].line, 8u);
  EXPECT_EQ(kept.skipped_rows, 4u);
  EXPECT_EQ(kept.skipped_messages.size(), 4u);
  // The format must be a graph format.
  EXPECT_THROW(read_view_graph(write_text("x.csv", "1,0,0,0\n"), "csv"), InvalidInput);
}

// ---- planar graphs ------------------------------------------------------------

// EDGE_SE2 / VERTEX_SE2 (g2o) and EDGE2 / VERTEX2 (TORO): rotations about z by
// theta; the theta information on e_z and, by the documented choice, on the
// unconstrained tilts e_x, e_y too.
TEST(DataViewGraph, PlanarRecordsAreRotationsAboutZ) {
  const std::string g2o = "VERTEX_SE2 -4 1.5 2 0.3\nVERTEX_SE2 8 0 0 -3\n"
                          "EDGE_SE2 -4 8 1 2 2.5 10 1 2 20 3 40\n";
  // The same edge in TORO's order: Ixx Ixy Iyy Itt Ixt Iyt.
  const std::string toro = "VERTEX2 -4 1.5 2 0.3\nVERTEX2 8 0 0 -3\nEDGE2 -4 8 1 2 2.5 10 1 20 40 2 3\n";
  const PoseGraph a = read_pose_graph(write_text("planar.g2o", g2o), "g2o");
  const PoseGraph b = read_pose_graph(write_text("planar.graph", toro), "toro");
  for (const PoseGraph* p : {&a, &b}) {
    ASSERT_EQ(p->vertices.size(), 2u);
    EXPECT_EQ(p->graph.views, (std::vector<ViewId>{-4, 8}));
    EXPECT_LT(angle_between(p->vertices[0].rotation,
                            Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()))),
              1e-16);
    EXPECT_EQ(p->vertices[0].translation, Eigen::Vector3d(1.5, 2, 0));
    // theta = -3: the rotation by -3 rad about z (angle 3 about -z).
    EXPECT_LT(angle_between(p->vertices[1].rotation,
                            Eigen::Quaterniond(Eigen::AngleAxisd(-3, Eigen::Vector3d::UnitZ()))),
              1e-16);
    ASSERT_EQ(p->graph.edges.size(), 1u);
    const RelativeRotation& e = p->graph.edges[0];
    EXPECT_LT(angle_between(e.rotation, Eigen::Quaterniond(Eigen::AngleAxisd(2.5, Eigen::Vector3d::UnitZ()))), 1e-16);
    EXPECT_EQ(e.information, Eigen::Matrix3d(40 * Eigen::Matrix3d::Identity()));
    EXPECT_NEAR(chordal_weight(e), 80.0, 1e-12);  // 2 I_theta
  }
}

// ---- every real graph ---------------------------------------------------------

namespace {

struct TextCounts {
  std::size_t vertices = 0, edges = 0;
  ViewId min_id = std::numeric_limits<ViewId>::max(), max_id = std::numeric_limits<ViewId>::min();
  double worst_norm_error = 0;  // of the quaternions as printed (g2o 3D)
};

// The file's own counts, by tag, from its text: an independent reading.
TextCounts count_text(const std::string& path, const std::string& format) {
  TextCounts c;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream s(line);
    std::string tag;
    if (!(s >> tag) || tag[0] == '#') continue;
    auto see = [&](ViewId id) {
      c.min_id = std::min(c.min_id, id);
      c.max_id = std::max(c.max_id, id);
    };
    ViewId i = 0, j = 0;
    if (format == "egs") {
      i = std::stoll(tag);
      s >> j;
      see(i);
      see(j);
      ++c.edges;
      continue;
    }
    if (tag.rfind("VERTEX", 0) == 0) {
      s >> i;
      see(i);
      ++c.vertices;
    } else if (tag.rfind("EDGE", 0) == 0) {
      s >> i >> j;
      see(i);
      see(j);
      ++c.edges;
    }
    if (tag == "VERTEX_SE3:QUAT" || tag == "EDGE_SE3:QUAT") {
      double v[7];
      for (double& x : v) s >> x;
      const double norm = std::sqrt(v[3] * v[3] + v[4] * v[4] + v[5] * v[5] + v[6] * v[6]);
      c.worst_norm_error = std::max(c.worst_norm_error, std::abs(norm - 1));
    }
  }
  return c;
}

}  // namespace

TEST(DataViewGraph, EveryRealGraphReadsWithTheCountsOfItsText) {
  namespace fs = std::filesystem;
  const std::string root = shared_data("");
  ROTKIT_REQUIRE_FILE(shared_data("pose-graphs/sphere2500.g2o"));
  std::vector<std::pair<std::string, std::string>> files;  // path, format
  for (const char* dir : {"pose-graphs", "rotation-graphs", "rotation-graphs/1dsfm-madrid-metropolis"}) {
    for (const auto& entry : fs::directory_iterator(root + dir)) {
      const std::string name = entry.path().filename().string();
      if (!entry.is_regular_file() || name.rfind("LICENSE", 0) == 0) continue;
      std::string format;
      if (name == "EGs.txt") format = "egs";
      else if (name.find("toro") != std::string::npos) format = "toro";
      else if (entry.path().extension() == ".g2o" || name.rfind("pose3example", 0) == 0) format = "g2o";
      else continue;  // cc.txt, list.txt: not graphs
      files.emplace_back(entry.path().string(), format);
    }
  }
  std::sort(files.begin(), files.end());
  EXPECT_EQ(files.size(), 22u) << "13 pose graphs, 8 rotation graphs and Madrid's EGs.txt under ../shared/data";
  double worst_file_norm_error = 0;
  for (const auto& [path, format] : files) {
    const TextCounts expect = count_text(path, format);
    const PoseGraph p = read_pose_graph(path, format);
    EXPECT_EQ(p.skipped_rows, 0u) << path;
    EXPECT_EQ(p.vertices.size(), expect.vertices) << path;
    EXPECT_EQ(p.graph.views.size(), expect.vertices) << path;
    EXPECT_EQ(p.graph.edges.size(), expect.edges) << path;
    EXPECT_GT(p.graph.edges.size(), 0u) << path;
    ViewId lo = std::numeric_limits<ViewId>::max(), hi = std::numeric_limits<ViewId>::min();
    for (ViewId v : p.graph.views) lo = std::min(lo, v), hi = std::max(hi, v);
    for (const RelativeRotation& e : p.graph.edges) {
      lo = std::min({lo, e.from, e.to});
      hi = std::max({hi, e.from, e.to});
      ASSERT_LT(std::abs(e.rotation.norm() - 1.0), 1e-15) << path << ":" << e.line;
    }
    EXPECT_EQ(lo, expect.min_id) << path;
    EXPECT_EQ(hi, expect.max_id) << path;
    worst_file_norm_error = std::max(worst_file_norm_error, expect.worst_norm_error);
    // The whole graph passes core's check (no self-loops, declared ends, SPD information).
    const ViewGraph g = read_view_graph(path, format);
    EXPECT_EQ(g.edges.size(), expect.edges) << path;
  }
  // What the renormalization is for: the files' quaternions are printed off unit norm.
  EXPECT_GT(worst_file_norm_error, 1e-6);
}

// parking-garage as a pose graph and as the rotation-only maks file: the same
// edges (in another order), up to the digits the files have.
TEST(DataViewGraph, RotationOnlyParkingGarageHasThePoseGraphsRotations) {
  const std::string full = shared_data("pose-graphs/parking-garage.g2o");
  const std::string so3 = shared_data("rotation-graphs/parking-garage_SO3.g2o");
  ROTKIT_REQUIRE_FILE(full);
  ROTKIT_REQUIRE_FILE(so3);
  ViewGraph a = read_view_graph(full, "g2o");
  ViewGraph b = read_view_graph(so3, "g2o");
  ASSERT_EQ(a.edges.size(), b.edges.size());
  for (ViewGraph* g : {&a, &b}) {
    std::stable_sort(g->edges.begin(), g->edges.end(), [](const RelativeRotation& x, const RelativeRotation& y) {
      return std::make_pair(x.from, x.to) < std::make_pair(y.from, y.to);
    });
  }
  EXPECT_EQ(a.views.size(), 1661u);
  EXPECT_TRUE(b.views.empty());  // edge-only file
  double worst = 0;
  for (std::size_t k = 0; k < a.edges.size(); ++k) {
    ASSERT_EQ(a.edges[k].from, b.edges[k].from);
    ASSERT_EQ(a.edges[k].to, b.edges[k].to);
    worst = std::max(worst, angle_between(a.edges[k].rotation, b.edges[k].rotation));
  }
  EXPECT_LT(worst, 1e-5);
  EXPECT_EQ(b.edges[0].information, Eigen::Matrix3d(0.25 * Eigen::Matrix3d::Identity()))
      << "identity information on q.vec is 1/4 on e";
}

// 1DSfM: R_ij = R_i R_j^T of world -> camera rotations, i.e. rotkit's R_ij =
// C_i^T C_j as written (egs.cpp). If that is right, triangles close in
// rotkit's order, R_ij R_jk = R_ik; had the file held R_j R_i^T (the
// transposes), they would close in the other order, R_jk R_ij = R_ik. With
// relative rotations of tens of degrees the two orders differ by degrees, so
// the share of closely closing triangles tells them apart. Measured: of the
// 1,333,712 ordered triangles whose two chained edges both exceed 30 deg,
// 13,452 (1.0%) close within 1 deg in rotkit's order and 672 (0.05%) in the
// other; 139,214 vs 29,186 within 5 deg. (Madrid Metropolis has many outlier
// edges: most triangles close in neither order.) No ground truth ships with
// the file (SOURCES.md), hence this test instead of residuals against truth.
TEST(DataViewGraph, EgsTrianglesCloseInRotkitsOrder) {
  const std::string path = shared_data("rotation-graphs/1dsfm-madrid-metropolis/EGs.txt");
  ROTKIT_REQUIRE_FILE(path);
  const ViewGraph g = read_view_graph(path, "egs");
  ASSERT_EQ(g.edges.size(), 23784u);
  // The views named are exactly the component in cc.txt.
  std::set<ViewId> named, component;
  for (const auto& e : g.edges) named.insert(e.from), named.insert(e.to);
  std::ifstream cc(shared_data("rotation-graphs/1dsfm-madrid-metropolis/cc.txt"));
  for (long long v; cc >> v;) component.insert(v);
  EXPECT_EQ(named, component);
  EXPECT_EQ(named.size(), 394u);

  // Dense 394 x 394 tables of the rotations (both directions) by view index.
  std::map<ViewId, std::size_t> index;
  for (ViewId v : named) index.emplace(v, index.size());
  const std::size_t n = index.size();
  std::vector<Eigen::Matrix3d> r(n * n);
  std::vector<char> has(n * n, 0);
  std::vector<std::vector<std::size_t>> adjacent(n);
  for (const auto& e : g.edges) {
    const std::size_t i = index[e.from], j = index[e.to];
    r[i * n + j] = e.rotation.toRotationMatrix();
    r[j * n + i] = r[i * n + j].transpose();
    if (!has[i * n + j]) adjacent[i].push_back(j), adjacent[j].push_back(i);
    has[i * n + j] = has[j * n + i] = 1;
  }
  auto angle = [](const Eigen::Matrix3d& m) { return std::acos(std::clamp((m.trace() - 1) / 2, -1.0, 1.0)); };
  const double big = 30 * kRadiansPerDegree, one = 1 * kRadiansPerDegree, five = 5 * kRadiansPerDegree;
  std::size_t triangles = 0, ours_1 = 0, other_1 = 0, ours_5 = 0, other_5 = 0;
  // Under the sanitizers (tests/monte_carlo.h) the triangles at the first
  // quarter of the views: the test's own loops, not the reader, were 40 s there.
  const std::size_t first_vertices = rotkit_test::kSanitized ? n / 4 : n;
  for (std::size_t i = 0; i < first_vertices; ++i) {
    for (std::size_t j : adjacent[i]) {
      const Eigen::Matrix3d& rij = r[i * n + j];
      if (angle(rij) < big) continue;
      for (std::size_t k : adjacent[j]) {
        if (k == i || !has[i * n + k]) continue;
        const Eigen::Matrix3d& rjk = r[j * n + k];
        if (angle(rjk) < big) continue;
        const Eigen::Matrix3d& rik = r[i * n + k];
        const double ours = angle(rij * rjk * rik.transpose());
        const double other = angle(rjk * rij * rik.transpose());
        ++triangles;
        ours_1 += ours < one;
        other_1 += other < one;
        ours_5 += ours < five;
        other_5 += other < five;
      }
    }
  }
  std::printf("[ measured ] %zu triangles: within 1 deg %zu (rotkit's order) vs %zu (transposed); within 5 deg %zu vs %zu\n",
              triangles, ours_1, other_1, ours_5, other_5);
  ASSERT_GT(triangles, rotkit_test::kSanitized ? 1000u : 10000u);
  EXPECT_GT(ours_1, 5 * other_1) << triangles << " triangles";
  EXPECT_GT(ours_5, 2 * other_5) << triangles << " triangles";
  EXPECT_GT(static_cast<double>(ours_1) / static_cast<double>(triangles), 0.005);
}
