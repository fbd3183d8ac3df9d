// Hostile input for the data module, one group per root cause:
// 1. white space: lines of only ' ', \t, \r, \v, \f are blank in every
//    format, and every such byte separates tokens (a g2o line " \t\r\r" used
//    to index an empty token list);
// 2. integers out of range are refused with FILE:LINE or kept exactly, never
//    wrapped (EuRoC nanoseconds, ids, PCD/PLY counts);
// 3. a read error (a directory, a failing stream) is an error with the
//    system's reason, not a short file;
// 4. input echoed in messages is quoted: a BOM, NUL and control bytes are
//    visible escapes, a 10 MB field gives a short message; a BOM at the start
//    of a file is skipped;
// 5. the synthetic generators give finite unit quaternions (or refuse) for
//    every finite option.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "data_test_util.h"
#include "rotkit/core/error.h"
#include "rotkit/data/broad.h"
#include "rotkit/data/number_table.h"
#include "rotkit/data/point_cloud.h"
#include "rotkit/data/rotation_reader.h"
#include "rotkit/data/rotation_writer.h"
#include "rotkit/data/synthetic.h"
#include "rotkit/data/text_source.h"

using namespace rotkit;
using namespace rotkit::data;
using rotkit_data_test::angle_between;
using rotkit_data_test::FailingBuffer;
using rotkit_data_test::read_text;
using rotkit_data_test::scratch;
using rotkit_data_test::write_text;

namespace {

using rotkit_data_test::kPi;
using rotkit_data_test::error_of;

// One well-formed file per rotation format; records are separated by "\n"
// and `{blank}` marks where a white-space-only line may go (COLMAP: not
// between an image line and its POINTS2D line, which may itself be blank).
struct FormatText {
  std::string format;
  std::vector<std::string> records;  // each one or more lines, joined by '\n'
};

std::vector<FormatText> well_formed_files() {
  const std::string broad_header =
      "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z,opt_qw,opt_qx,opt_qy,opt_qz,opt_px,opt_py,opt_pz,"
      "movement";
  return {
      {"csv", {"1,0,0,0", "0.5,0.5,0.5,0.5", "0,0,0,1"}},
      {"tum", {"1.5 1 2 3 0 0 0 1", "2.5 1 2 3 0.5 0.5 0.5 0.5"}},
      {"euroc", {"1403715273262142976,0.8,2.1,0.9,1,0,0,0", "1403715273267142912,0.8,2.1,0.9,0.5,0.5,0.5,0.5"}},
      {"kitti", {"1 0 0 1 0 1 0 2 0 0 1 3", "0 -1 0 0 1 0 0 0 0 0 1 0"}},
      {"colmap",
       {"1 1 0 0 0 0.5 0.5 0.5 1 a.jpg\n1 2 -1 3 4 5", "2 0.5 0.5 0.5 0.5 0 0 1 1 name with spaces.jpg\n \t\r\r"}},
      {"g2o",
       {"VERTEX_SE3:QUAT 0 0 0 0 0 0 0 1", "VERTEX_SE3:QUAT 1 1 0 0 0.5 0.5 0.5 0.5", "FIX 0"}},
      {"toro", {"VERTEX3 0 0 0 0 0 0 0", "VERTEX3 1 1 0 0 0.1 -0.2 1.5"}},
      {"egs", {"0 1 1 0 0 0 1 0 0 0 1 0 0 1", "1 2 0 -1 0 1 0 0 0 0 1 0.5 0.5 0"}},
      {"broad",
       {broad_header, "0,0.1,0.2,0.3,0,0,9.8,20,0,40,1,0,0,0,0,0,0,0",
        "0.0035,0.1,0.2,0.3,0,0,9.8,20,0,40,0.5,0.5,0.5,0.5,0,0,0,1"}},
  };
}

const std::vector<std::string> kBlankLines = {" \t\r\r", "\r", "\t", "\v\f", " \r \t ", "\f", ""};

std::string join(const std::vector<std::string>& records, const std::string& between) {
  std::string out;
  for (std::size_t k = 0; k < records.size(); ++k) out += (k ? between : std::string()) + records[k] + "\n";
  return out;
}

std::vector<RotationSample> read_text_as(const std::string& name, const std::string& text, std::string f,
                                         RotationReaderOptions o = {}) {
  return read_rotations(write_text(name, text), f, o);
}

void expect_same_rotations(const std::vector<RotationSample>& a, const std::vector<RotationSample>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(a[k].rotation.coeffs(), b[k].rotation.coeffs()) << "sample " << k;
    EXPECT_EQ(a[k].id, b[k].id);
    EXPECT_EQ(a[k].time_ns, b[k].time_ns);
  }
}

// The escapes of a message: every byte printable ASCII.
bool printable(const std::string& s) {
  for (char c : s) {
    if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) > 0x7e) return false;
  }
  return true;
}


}  // namespace

// ---- 1. white space ------------------------------------------------------------

TEST(DataHardeningWhiteSpace, IsAsciiSpaceIsCIsspaceInTheCLocale) {
  for (int c = 0; c < 256; ++c) {
    const bool c_locale = c == ' ' || c == '\t' || c == '\n' || c == '\v' || c == '\f' || c == '\r';
    EXPECT_EQ(is_ascii_space(static_cast<char>(c)), c_locale) << c;
  }
}

TEST(DataHardeningWhiteSpace, BlankLinesOfAnyWhiteSpaceChangeNoFormat) {
  for (const auto& f : well_formed_files()) {
    SCOPED_TRACE(f.format);
    const auto clean = read_text_as("ws_clean", join(f.records, ""), f.format);
    ASSERT_FALSE(clean.empty());
    for (const auto& blank : kBlankLines) {
      SCOPED_TRACE("blank line of bytes " + quote_for_message(blank));
      // Before, between and after the records (BROAD: after its header).
      const std::string between = blank + "\n";
      std::string text = join(f.records, between) + between;
      if (f.format != "broad") text = between + text;
      expect_same_rotations(read_text_as("ws_blank", text, f.format), clean);
    }
  }
}

TEST(DataHardeningWhiteSpace, TheWellFormedFilesCoverEveryRotationReaderOfTheRegistry) {
  std::vector<std::string> covered;
  for (const auto& f : well_formed_files()) covered.push_back(f.format);
  std::vector<std::string> readers;
  for (const FileFormat& f : file_formats(FormatUse::read_rotations)) readers.push_back(f.name);
  EXPECT_EQ(covered, readers) << "well_formed_files() needs one file per rotation format, in the registry's order";
}

TEST(DataHardeningWhiteSpace, TheReportedLineOfSpaceTabAndCarriageReturns) {
  // ' \t\r\r': used to crash the g2o and TORO readers (tokens_[0] of none).
  for (std::string f : {"g2o", "toro", "colmap", "egs"}) {
    for (GraphElements g : {GraphElements::automatic, GraphElements::edges}) {
      if (f == "colmap" && g != GraphElements::automatic) continue;
      RotationReaderOptions o;
      o.graph = g;
      EXPECT_TRUE(read_text_as("ws_reported", " \t\r\r\n", f, o).empty()) << f;
      EXPECT_TRUE(read_text_as("ws_reported2", " \t\r\r", f, o).empty()) << f;  // no final '\n'
    }
  }
}

TEST(DataHardeningWhiteSpace, FilesOfOnlyWhiteSpace) {
  const std::string text = " \t\r\r\n\r\n\v\f\n\t";
  for (const FileFormat& f : file_formats(FormatUse::read_rotations)) {
    EXPECT_TRUE(read_text_as("ws_only", text, f.name).empty()) << f.name;
  }
  EXPECT_EQ(read_point_cloud(write_text("ws_only.xyz", text), "xyz").cols(), 0);
  EXPECT_NE(error_of([&] { read_point_cloud(write_text("ws_only.pcd", text), "pcd"); })
                .find("the PCD header ends without a DATA line"),
            std::string::npos);
  EXPECT_NE(error_of([&] { read_point_cloud(write_text("ws_only.ply", text), "ply"); })
                .find("a PLY file starts with 'ply'"),
            std::string::npos);
  std::istringstream in(text);
  NumberTableReader table(in, "mem");
  NumberRow row;
  EXPECT_FALSE(table.next(row));
}

TEST(DataHardeningWhiteSpace, EveryWhiteSpaceByteSeparatesTokens) {
  // The same records with \v, \f, \t, \r for the spaces.
  const std::string seps[] = {"\v", "\f", "\t", "\r", " \v\f "};
  for (const std::string& sep : seps) {
    SCOPED_TRACE(quote_for_message(sep));
    auto with = [&](std::string line) {
      for (std::size_t p = line.find(' '); p != std::string::npos; p = line.find(' ', p + sep.size())) line.replace(p, 1, sep);
      return line;
    };
    const std::string g2o = "VERTEX_SE3:QUAT 1 1 0 0 0.5 0.5 0.5 0.5\n";
    expect_same_rotations(read_text_as("sep.g2o", with(g2o), "g2o"),
                          read_text_as("ref.g2o", g2o, "g2o"));
    const std::string tum = "1.5 1 2 3 0.5 0.5 0.5 0.5\n";
    expect_same_rotations(read_text_as("sep.tum", with(tum), "tum"),
                          read_text_as("ref.tum", tum, "tum"));
    const auto cloud = read_point_cloud(write_text("sep.xyz", with("1 2 3\n4 5 6\n")), "xyz");
    ASSERT_EQ(cloud.cols(), 2);
    EXPECT_EQ(cloud(2, 1), 6.0);
  }
  // The COLMAP NAME is the rest of the line, inner white space kept, outer trimmed.
  const auto c = read_text_as("name.txt", "7 1 0 0 0 0 0 0 1\f\tmy image.jpg \v\r\n\n", "colmap");
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[0].name, "my image.jpg");
}

TEST(DataHardeningWhiteSpace, PlyHeaderAndCrLfPointClouds) {
  const std::string ply = "ply \r\nformat ascii 1.0\r\nelement vertex 1\r\nproperty float x\r\nproperty float y\r\n"
                          "property float z\r\nend_header\r\n1 2 3\r\n";
  const auto p = read_point_cloud(write_text("crlf.ply", ply), "ply");
  ASSERT_EQ(p.cols(), 1);
  EXPECT_EQ(p(1, 0), 2.0);
  const std::string pcd = "VERSION 0.7\r\nFIELDS x y z\r\n \t\r\r\nPOINTS 1\r\nDATA ascii\r\n\v\n1 2 3\r\n";
  EXPECT_EQ(read_point_cloud(write_text("crlf.pcd", pcd), "pcd").cols(), 1);
}

// ---- 2. integers ---------------------------------------------------------------

TEST(DataHardeningIntegers, ParseIntegerRefusesWhatInt64CannotHold) {
  long long v = 0;
  EXPECT_TRUE(parse_integer("9223372036854775807", &v));
  EXPECT_EQ(v, std::numeric_limits<long long>::max());
  EXPECT_TRUE(parse_integer("-9223372036854775808", &v));
  EXPECT_EQ(v, std::numeric_limits<long long>::min());
  EXPECT_TRUE(parse_integer("+17", &v));
  EXPECT_EQ(v, 17);
  for (const char* bad : {"9223372036854775808", "-9223372036854775809", "18446744073709551616",
                          "99999999999999999999", "", "-", "+", "++1", "+-1", " 1", "1 ", "1.0", "0x10", "1e3"}) {
    EXPECT_FALSE(parse_integer(bad, &v)) << quote_for_message(bad);
  }
}

TEST(DataHardeningIntegers, EurocTimestampBeyondInt64IsRefusedWithFileLine) {
  for (const char* ns : {"18446744073709551616", "99999999999999999999", "-9223372036854775809", "1e20",
                         "-9223372036854775808"}) {  // the last: int64's minimum marks "no time"
    SCOPED_TRACE(ns);
    const std::string path =
        write_text("euroc_big.csv", "1403715273262142976,0,0,0,1,0,0,0\n" + std::string(ns) + ",0,0,0,1,0,0,0\n");
    try {
      read_rotations(path, "euroc");
      ADD_FAILURE() << "read without an error";
    } catch (const ParseError& e) {
      EXPECT_EQ(e.line(), 2u);
      EXPECT_NE(e.reason().find("out of range"), std::string::npos) << e.what();
    }
    RotationReaderOptions lenient;
    lenient.lenient = true;
    auto reader = open_rotation_reader(path, "euroc", lenient);
    RotationSample s;
    std::size_t n = 0;
    while (reader->next(s)) ++n;
    EXPECT_EQ(n, 1u);
    EXPECT_EQ(reader->skipped_rows(), 1u);
  }
}

TEST(DataHardeningIntegers, EurocNanosecondsAtTheInt64LimitAreWrittenBackExactly) {
  const std::string text = "9223372036854775807,0,0,0,1,0,0,0\n-9223372036854775807,0,0,0,1,0,0,0\n";
  const auto samples = read_text_as("euroc_max.csv", text, "euroc");
  ASSERT_EQ(samples.size(), 2u);
  EXPECT_EQ(samples[0].time_ns, std::numeric_limits<std::int64_t>::max());
  std::ostringstream out;
  RotationWriterOptions wo;
  wo.header = false;
  auto writer = make_rotation_writer(out, "euroc", wo);
  for (const auto& s : samples) writer->write(s);
  const std::string written = out.str();
  EXPECT_EQ(written.rfind("9223372036854775807,", 0), 0u) << written;
  EXPECT_NE(written.find("\n-9223372036854775807,"), std::string::npos) << written;
}

TEST(DataHardeningIntegers, EurocWriterRefusesTimesBeyondInt64Nanoseconds) {
  for (double t : {1e300, 9.3e9, -9.3e9, 1e19}) {
    RotationSample s;
    s.time = t;
    std::ostringstream out;
    auto writer = make_rotation_writer(out, "euroc");
    EXPECT_THROW(writer->write(s), InvalidInput) << t;
  }
  // 9.1e9 s is 9100000000000000000 ns, in range.
  RotationSample s;
  s.time = 9.1e9;
  std::ostringstream out;
  RotationWriterOptions wo;
  wo.header = false;
  make_rotation_writer(out, "euroc", wo)->write(s);
  EXPECT_EQ(out.str().rfind("9100000000000000000,", 0), 0u) << out.str();
}

TEST(DataHardeningIntegers, IdsBeyondInt64AreRefusedAndTheLimitIsKept) {
  const std::string max = "9223372036854775807", past = "9223372036854775808";
  struct Case {
    std::string format;
    std::string line;  // with ID for the id under test
  };
  const Case cases[] = {
      {"g2o", "VERTEX_SE3:QUAT ID 0 0 0 0 0 0 1"},
      {"g2o",
       "EDGE_SE3:QUAT 0 ID 0 0 0 0 0 0 1 1 0 0 0 0 0 1 0 0 0 0 1 0 0 0 1 0 0 1 0 1"},
      {"toro", "VERTEX3 ID 0 0 0 0 0 0"},
      {"colmap", "ID 1 0 0 0 0 0 0 1 a.jpg\n"},
      {"colmap", "1 1 0 0 0 0 0 0 ID a.jpg\n"},
      {"egs", "ID 1 1 0 0 0 1 0 0 0 1 0 0 0"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.line);
    auto with = [&](const std::string& id) {
      std::string l = c.line;
      l.replace(l.find("ID"), 2, id);
      return l + "\n";
    };
    const std::string err = error_of([&] { read_text_as("id_past", with(past), c.format); });
    EXPECT_NE(err.find("out of range"), std::string::npos) << err;
    EXPECT_NE(err.find(":1: "), std::string::npos) << err;
    const auto ok = read_text_as("id_max", with(max), c.format);
    ASSERT_EQ(ok.size(), 1u);
    const long long expect = std::numeric_limits<long long>::max();
    EXPECT_TRUE(ok[0].id == expect || ok[0].to_id == expect || ok[0].from_id == expect || ok[0].camera_id == expect);
    // Written back: the same digits.
    std::ostringstream out;
    make_rotation_writer(out, c.format)->write(ok[0]);
    EXPECT_NE(out.str().find(max), std::string::npos) << out.str();
  }
}

TEST(DataHardeningIntegers, PointCloudCountsCannotWrap) {
  const std::string pcd = "FIELDS x y z\nCOUNT 9223372036854775807 9223372036854775807 3\nPOINTS 1\nDATA ascii\n1 2 3\n";
  const std::string err = error_of([&] { read_point_cloud(write_text("count.pcd", pcd), "pcd"); });
  EXPECT_NE(err.find("COUNT"), std::string::npos) << err;
  EXPECT_NE(err.find(":2: "), std::string::npos) << err;
  const std::string sum = "FIELDS x y z w\nCOUNT 1 1 1 1048576\nPOINTS 1\nDATA ascii\n1 2 3\n";
  EXPECT_NE(error_of([&] { read_point_cloud(write_text("sum.pcd", sum), "pcd"); }).find("COUNT adds up"),
            std::string::npos);
  const std::string ply = "ply\nformat ascii 1.0\nelement a 9223372036854775807\nelement b 9223372036854775807\n"
                          "element c 9223372036854775807\nelement vertex 1\nproperty float x\nproperty float y\n"
                          "property float z\nend_header\n";
  EXPECT_NE(error_of([&] { read_point_cloud(write_text("rows.ply", ply), "ply"); }).find(":5: "),
            std::string::npos);
}

TEST(DataHardeningIntegers, BroadMovementIsZeroOrOne) {
  const std::string header =
      "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z,opt_qw,opt_qx,opt_qy,opt_qz,opt_px,opt_py,opt_pz,"
      "movement\n";
  for (const char* m : {"2", "1e300", "0.5", "-1"}) {
    const std::string path = write_text("movement.csv", header + "0,0,0,0,0,0,9.8,1,0,0,1,0,0,0,0,0,0," + m + "\n");
    const std::string err = error_of([&] { read_broad(path); });
    EXPECT_NE(err.find(":2: column 18 (movement)"), std::string::npos) << err;
  }
}

TEST(DataHardeningIntegers, OverflowingTranslationsAreRefusedNotWrittenAsInf) {
  // COLMAP's centre -R^T T of a 45 degree turn about z adds two components of 1.7e308.
  const double c8 = std::cos(kPi / 8), s8 = std::sin(kPi / 8);
  const std::string line = "1 " + format_exact(c8) + " 0 0 " + format_exact(s8) + " 1.7e308 1.7e308 0 1 a.jpg\n\n";
  const std::string err = error_of([&] { read_text_as("centre.txt", line, "colmap"); });
  EXPECT_NE(err.find("overflows"), std::string::npos) << err;
  // The writer moving a finite centre into COLMAP's frame: refused, not inf.
  RotationSample s;
  s.rotation = Eigen::Quaterniond(c8, 0, 0, s8);
  s.has_translation = true;
  s.translation = Eigen::Vector3d(1.7e308, -1.7e308, 0);
  std::ostringstream out;
  EXPECT_THROW(make_rotation_writer(out, "colmap")->write(s), InvalidInput);
  EXPECT_EQ(out.str().find("inf"), std::string::npos);
}

// ---- 3. read errors ------------------------------------------------------------

TEST(DataHardeningReadErrors, ADirectoryIsAnErrorWithTheSystemsReason) {
  const std::string dir = scratch("a_directory.csv");
  ::mkdir(dir.c_str(), 0700);
  const std::string reason = std::strerror(EISDIR);
  const std::string errors[] = {
      error_of([&] { TextLineReader::open(dir); }),
      error_of([&] { read_rotations(dir, "csv"); }),
      error_of([&] { read_rotations(dir, "g2o"); }),
      error_of([&] { read_point_cloud(dir, "pcd"); }),
      error_of([&] { NumberTableReader::open(dir); }),
      error_of([&] { read_broad(dir); }),
  };
  for (const auto& e : errors) {
    EXPECT_NE(e.find(dir), std::string::npos) << e;
    EXPECT_NE(e.find(reason), std::string::npos) << e;
  }
  if (gzip_supported()) {
    const std::string gz = scratch("a_directory.csv.gz");
    ::mkdir(gz.c_str(), 0700);
    EXPECT_NE(error_of([&] { read_rotations(gz, "csv"); }).find(reason), std::string::npos);
    ::rmdir(gz.c_str());
  }
  ::rmdir(dir.c_str());
}

TEST(DataHardeningReadErrors, StandardInputThatFailsIsNotTheEndOfInput) {
  // Standard input redirected from a directory (`rotkit convert - < dir`):
  // every read(2) fails with EISDIR, which std::cin reported as end of file.
  const std::string dir = scratch("stdin_dir");
  ::mkdir(dir.c_str(), 0700);
  const int saved = ::dup(0);
  ASSERT_GE(saved, 0);
  const int fd = ::open(dir.c_str(), O_RDONLY);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::dup2(fd, 0), 0);
  ::close(fd);
  std::string what = "(no error)";
  try {
    read_rotations("-", "csv");
  } catch (const ParseError& e) {
    what = e.what();
  } catch (const std::exception& e) {
    what = std::string("other exception: ") + e.what();
  }
  ::dup2(saved, 0);
  ::close(saved);
  ::rmdir(dir.c_str());
  EXPECT_EQ(what, "<stdin>:1: read error: " + std::string(std::strerror(EISDIR)));
}

TEST(DataHardeningReadErrors, AStreamFailingMidwayStopsWithTheLineAfterTheGoodOnes) {
  FailingBuffer buffer("1,0,0,0\n0,1,0,0\n");
  std::istream in(&buffer);
  NumberTableReader table(in, "mem");
  NumberRow row;
  ASSERT_TRUE(table.next(row));
  ASSERT_TRUE(table.next(row));
  try {
    table.next(row);
    ADD_FAILURE() << "the failure was taken as the end of input";
  } catch (const ParseError& e) {
    EXPECT_EQ(e.line(), 3u);
    EXPECT_NE(e.reason().find("read error"), std::string::npos) << e.what();
  }
}

TEST(DataHardeningReadErrors, MissingAndUnreadableFilesSayWhy) {
  const std::string missing = scratch("no_such_file.csv");
  EXPECT_NE(error_of([&] { read_rotations(missing, "csv"); }).find(std::strerror(ENOENT)),
            std::string::npos);
  if (::geteuid() == 0) GTEST_SKIP() << "root reads files of mode 000";
  const std::string locked = write_text("locked.csv", "1,0,0,0\n");
  ::chmod(locked.c_str(), 0);
  EXPECT_NE(error_of([&] { read_rotations(locked, "csv"); }).find(std::strerror(EACCES)),
            std::string::npos);
}

// ---- 4. messages ---------------------------------------------------------------

TEST(DataHardeningMessages, QuoteForMessage) {
  EXPECT_EQ(quote_for_message("abc"), "'abc'");
  EXPECT_EQ(quote_for_message(""), "''");
  EXPECT_EQ(quote_for_message("\xEF\xBB\xBF" "1"), "'\\xEF\\xBB\\xBF1'");
  EXPECT_EQ(quote_for_message(std::string("a\0b", 3)), "'a\\x00b'");
  EXPECT_EQ(quote_for_message("\x1b[31mred"), "'\\x1B[31mred'");
  EXPECT_EQ(quote_for_message("\t\r\n\x7f"), "'\\t\\r\\n\\x7F'");
  EXPECT_EQ(quote_for_message("it's a\\b"), "'it\\'s a\\\\b'");
  const std::string big(10 * 1024 * 1024, 'x');
  EXPECT_EQ(quote_for_message(big), "'" + std::string(40, 'x') + "'... (10485760 bytes)");
  EXPECT_EQ(quote_for_message(std::string(40, 'y')), "'" + std::string(40, 'y') + "'");
}

TEST(DataHardeningMessages, BadFieldsAreEscapedAndBounded) {
  struct Case {
    std::string format;
    std::string text;
    std::string expect;  // in the message
  };
  const std::string big(10 * 1024 * 1024, '7');
  const Case cases[] = {
      {"csv", std::string("1,0,0,\0x\n", 9), "column 4 '\\x00x' is not a number"},
      {"csv", "1,0,0,\x1b[2J\n", "column 4 '\\x1B[2J' is not a number"},
      {"csv", "1,0,0,0\n\xEF\xBB\xBF" "1,0,0,0\n", ":2: column 1 '\\xEF\\xBB\\xBF1' is not a number"},
      {"csv", "1,0,0,x" + big + "\n", "'x" + std::string(39, '7') + "'... (10485761 bytes) is not a number"},
      {"g2o", std::string("VERTEX\0EVIL 1\n", 14), "unknown record type 'VERTEX\\x00EVIL'"},
      {"g2o", big + "\n", "unknown record type '" + std::string(40, '7') + "'... (10485760 bytes)"},
      {"g2o", "VERTEX_SE3:QUAT 0 0 0 \x01 0 0 0 1\n", "field 5 '\\x01' is not a number"},
      {"toro", "VERTEX3 0 0 0 0 0 0 nan(" + big + ")\n", "... (10485765 bytes), a finite number is required"},
      {"colmap", "\x80\xff 1 0 0 0 0 0 0 1 a.jpg\n\n", "IMAGE_ID '\\x80\\xFF' is not a non-negative integer"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(quote_for_message(c.text));
    const std::string err = error_of([&] { read_text_as("message", c.text, c.format); });
    EXPECT_NE(err.find(c.expect), std::string::npos) << err;
    EXPECT_LT(err.size(), 400u);
    EXPECT_TRUE(printable(err)) << quote_for_message(err, 400);
  }
  // Point clouds and headers.
  const std::string pcd = "FIELDS x y z\n\x07WHAT 1\n";
  const std::string err = error_of([&] { read_point_cloud(write_text("m.pcd", pcd), "pcd"); });
  EXPECT_NE(err.find("unknown PCD header entry '\\x07WHAT'"), std::string::npos) << err;
  const std::string xyz = "1 2 3\n1 2 " + big + "z\n";
  const std::string err2 = error_of([&] { read_point_cloud(write_text("m.xyz", xyz), "xyz"); });
  EXPECT_LT(err2.size(), 400u);
  EXPECT_NE(err2.find("(10485761 bytes) is not a number"), std::string::npos) << err2.substr(0, 400);
}

TEST(DataHardeningMessages, AByteOrderMarkAtTheStartOfAFileIsSkipped) {
  const std::string bom = "\xEF\xBB\xBF";
  const std::vector<std::pair<std::string, std::string>> files = {
      {"csv", "w,x,y,z\r\n1,0,0,0\r\n0,0,0,1\r\n"},
      {"csv", "0.5,0.5,0.5,0.5\n"},
      {"tum", "1 0 0 0 0 0 0 1\n"},
      {"g2o", "VERTEX_SE3:QUAT 0 0 0 0 0 0 0 1\n"},
      {"euroc", "#timestamp\n1403715273262142976,0,0,0,1,0,0,0\n"},
  };
  for (const auto& f : files) {
    SCOPED_TRACE(f.second);
    const auto plain = read_text_as("bom_plain", f.second, f.first);
    expect_same_rotations(read_text_as("bom", bom + f.second, f.first), plain);
  }
  const std::string ply = "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                          "property float z\nend_header\n1 2 3\n";
  EXPECT_EQ(read_point_cloud(write_text("bom.ply", bom + ply), "ply").cols(), 1);
  // Only at the very start: a BOM on line 1 of a second, concatenated file is data.
  const std::string err = error_of([&] { read_text_as("bom_twice", bom + "1,0,0,0\n" + bom + "1,0,0,0\n", "csv"); });
  EXPECT_NE(err.find(":2: column 1 '\\xEF\\xBB\\xBF1'"), std::string::npos) << err;
}

// ---- 5. synthetic generators ---------------------------------------------------

namespace {
const double kNoises[] = {0,    1e-300, 1e-200, 1e-160, 1e-9,  1e-3,  1,     90,   180,
                          720,  1e6,    1e20,   1e154,  1e155, 1e300, std::numeric_limits<double>::max()};

void expect_unit_canonical(const Eigen::Quaterniond& q, const std::string& what) {
  ASSERT_TRUE(q.coeffs().allFinite()) << what;
  EXPECT_NEAR(q.norm(), 1.0, 1e-12) << what;
  EXPECT_GE(q.w(), 0.0) << what;
}

// Rotation angle without squaring tiny components (stableNorm).
double angle_of(const Eigen::Quaterniond& q) { return 2.0 * std::atan2(q.vec().stableNorm(), std::abs(q.w())); }
}  // namespace

TEST(DataHardeningSynthetic, OrientationsAreUnitQuaternionsForEveryFiniteNoise) {
  for (NoiseModel m : {NoiseModel::gaussian, NoiseModel::vmf, NoiseModel::bounded}) {
    for (double noise : kNoises) {
      for (bool weights : {false, true}) {
        OrientationSetOptions o;
        o.count = 200;
        o.noise = m;
        o.noise_deg = noise;
        o.weights = weights;
        o.outlier_fraction = 0.1;
        const std::string what = std::string(to_string(m)) + " " + format_number(noise) + (weights ? " weighted" : "");
        const OrientationSet set = generate_orientations(o);
        ASSERT_EQ(set.samples.size(), 200u);
        for (const auto& q : set.samples) expect_unit_canonical(q, what);
        for (double w : set.weights) EXPECT_TRUE(std::isfinite(w) && w > 0) << what;
        // The file the CLI writes reads back: no NaN row.
        std::ostringstream data, truth;
        write_orientations(data, truth, o);
        RotationReaderOptions ro;
        ro.weights = weights;
        EXPECT_EQ(read_text_as("gen.csv", data.str(), "csv", ro).size(), 200u) << what;
      }
    }
  }
}

TEST(DataHardeningSynthetic, NonFiniteOrNegativeNoiseAndCountsAreRefused) {
  for (double bad : {std::nan(""), std::numeric_limits<double>::infinity(), -1.0, -1e-300}) {
    OrientationSetOptions o;
    o.noise_deg = bad;
    EXPECT_THROW(generate_orientations(o), InvalidInput);
    RotationGraphOptions g;
    g.noise_deg = bad;
    EXPECT_THROW(generate_rotation_graph(g), InvalidInput);
    PointPairOptions p;
    p.noise_sigma = bad;
    EXPECT_THROW(generate_point_pairs(p), InvalidInput);
    VectorObservationOptions v;
    v.sensor_sigmas_deg = {1.0, bad};
    EXPECT_THROW(generate_vector_observations(v), InvalidInput);
  }
  OrientationSetOptions o;
  o.count = kMaxGeneratedCount + 1;
  EXPECT_THROW(generate_orientations(o), InvalidInput);
  o.count = std::numeric_limits<std::size_t>::max();
  EXPECT_THROW(generate_orientations(o), InvalidInput);
  for (std::size_t nodes : {std::size_t(1) << 33, std::numeric_limits<std::size_t>::max()}) {
    RotationGraphOptions g;
    g.nodes = nodes;  // n (n - 1) / 2 would wrap
    EXPECT_THROW(generate_rotation_graph(g), InvalidInput);
  }
  RotationGraphOptions g;
  g.nodes = 10;
  g.edges = 46;  // more than 10 * 9 / 2
  EXPECT_THROW(generate_rotation_graph(g), InvalidInput);
  for (double f : {-0.1, 1.5, std::nan("")}) {
    OrientationSetOptions of;
    of.outlier_fraction = f;
    EXPECT_THROW(generate_orientations(of), InvalidInput);
  }
}

TEST(DataHardeningSynthetic, HugeNoiseAnglesAreReducedModTwoPi) {
  // e = sigma z with sigma -> inf: |e| mod 2 pi is uniform on [0, 2 pi), so
  // the rotation angle is uniform on [0, pi]: mean pi/2, E cos(theta) = 0.
  // vmf with kappa -> 0 is uniform on S^3 (Haar): angle density
  // (1 - cos theta) / pi, mean pi/2 + 2/pi. 20000 samples: standard errors
  // 0.0064 (uniform angle) and 0.005 (Haar); the bounds are ~5 of them.
  for (NoiseModel m : {NoiseModel::gaussian, NoiseModel::bounded, NoiseModel::vmf}) {
    for (double noise : {1e300, 1e200, 1e30}) {
      OrientationSetOptions o;
      o.count = 20000;
      o.noise = m;
      o.noise_deg = noise;
      o.seed = 11;
      const OrientationSet set = generate_orientations(o);
      double mean = 0;
      for (const auto& q : set.samples) mean += angle_between(set.truth, q);
      mean /= static_cast<double>(set.samples.size());
      const double expect = m == NoiseModel::vmf ? kPi / 2 + 2 / kPi : kPi / 2;
      EXPECT_NEAR(mean, expect, 0.03) << to_string(m) << " " << noise;
    }
  }
}

TEST(DataHardeningSynthetic, TinyNoiseKeepsItsSpread) {
  // E|e|^2 = 3 sigma^2 for gaussian and (small sigma) vmf, even where sigma^2
  // underflows: measured as (theta / sigma)^2.
  for (NoiseModel m : {NoiseModel::gaussian, NoiseModel::vmf}) {
    // (Below ~1e-14 deg the noise is under the rounding of the O(1)
    // components of R exp(e) and cannot be measured; those sizes are checked
    // for unit, finite output above.)
    for (double noise_deg : {1e-3, 1e-6, 1e-9}) {
      OrientationSetOptions o;
      o.count = 20000;
      o.noise = m;
      o.noise_deg = noise_deg;
      o.seed = 5;
      const OrientationSet set = generate_orientations(o);
      const double sigma = noise_deg * kPi / 180;
      double mean = 0;
      for (const auto& q : set.samples) {
        const double r = angle_of(Eigen::Quaterniond(set.truth.conjugate() * q)) / sigma;
        mean += r * r;
      }
      mean /= static_cast<double>(set.samples.size());
      // chi^2_3 / 3 has standard error sqrt(2/3) / sqrt(N) = 0.006; gaussian
      // and vmf at these sigmas agree to 1e-6.
      EXPECT_NEAR(mean / 3.0, 1.0, 0.04) << to_string(m) << " " << noise_deg;
    }
  }
}

TEST(DataHardeningSynthetic, GraphsAtExtremeNoiseAreReadableG2o) {
  for (NoiseModel m : {NoiseModel::gaussian, NoiseModel::vmf, NoiseModel::bounded}) {
    for (double noise : {0.0, 1e-300, 1e300, std::numeric_limits<double>::max()}) {
      RotationGraphOptions o;
      o.nodes = 12;
      o.noise = m;
      o.noise_deg = noise;
      o.outlier_fraction = 0.2;
      const RotationGraph g = generate_rotation_graph(o);
      for (const auto& e : g.graph.edges) expect_unit_canonical(canonical(e.rotation), to_string(m));
      std::ostringstream data, truth;
      write_rotation_graph(data, truth, o, g);
      RotationReaderOptions ro;
      ro.graph = GraphElements::edges;
      const auto edges = read_text_as("graph.g2o", data.str(), "g2o", ro);
      ASSERT_EQ(edges.size(), g.graph.edges.size()) << to_string(m) << " " << noise;
      for (const auto& e : edges) EXPECT_TRUE(std::isfinite(e.weight) && e.weight > 0);
    }
  }
}

TEST(DataHardeningSynthetic, PointsAndVectorsAtExtremeScales) {
  for (double noise : {0.0, 1e-300, 1e6, 1e300}) {
    PointPairOptions o;
    o.count = 50;
    o.noise_sigma = noise;
    o.outlier_fraction = 0.1;
    const PointPairSet set = generate_point_pairs(o);
    EXPECT_TRUE(set.source.allFinite() && set.target.allFinite()) << noise;
  }
  PointPairOptions huge;
  huge.noise_sigma = 1e301;
  EXPECT_THROW(generate_point_pairs(huge), InvalidInput);
  for (double sigma : {1e-150, 1.0, 1e6, 1e300, std::numeric_limits<double>::max()}) {
    VectorObservationOptions o;
    o.count = 50;
    o.sensor_sigmas_deg = {sigma, 0.0};
    const VectorObservationSet set = generate_vector_observations(o);
    for (Eigen::Index k = 0; k < set.body.cols(); ++k) {
      ASSERT_TRUE(set.body.col(k).allFinite()) << sigma;
      EXPECT_NEAR(set.body.col(k).norm(), 1.0, 1e-12) << sigma;
    }
    std::ostringstream data, truth;
    write_vector_observations(data, truth, o, set);
    EXPECT_EQ(data.str().find("inf"), std::string::npos);
    EXPECT_EQ(data.str().find("nan"), std::string::npos);
  }
  VectorObservationOptions tiny;
  tiny.sensor_sigmas_deg = {1e-200};  // weight 1/sigma^2 would be inf
  EXPECT_THROW(generate_vector_observations(tiny), InvalidInput);
}

TEST(DataHardeningMessages, CsvValuesOfAnyFiniteSizeAreRotations) {
  // A rotation vector or angle of any finite size is a rotation (its angle mod
  // 360 degrees): the csv reader delivers it, never NaN and never a refusal.
  // Reference: the closed form q = (cos(a/2), sin(a/2) n) for an angle a
  // reduced exactly mod 360 (std::remainder by 360 is exact).
  struct Case {
    const char* rep;
    const char* row;
    double angle_deg;  // about the axis below; NaN: only check it is a unit rotation
    Eigen::Vector3d axis;
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const Case cases[] = {
      {"rotvec", "1e200,0,0", 1e200, Eigen::Vector3d::UnitX()},
      {"rotvec", "0,-1e300,0", -1e300, Eigen::Vector3d::UnitY()},
      {"axis-angle", "1,0,0,1e300", 1e300, Eigen::Vector3d::UnitX()},
      {"axis-angle", "0,0,1,-7e307", -7e307, Eigen::Vector3d::UnitZ()},
      {"mrp", "1e200,1e200,1e200", nan, Eigen::Vector3d::Zero()},
      {"euler:ZYX", "1e300,1e300,1e300", nan, Eigen::Vector3d::Zero()}};
  for (const auto& c : cases) {
    SCOPED_TRACE(std::string(c.rep) + " " + c.row);
    RotationReaderOptions o;
    o.representation = Representation::parse(c.rep);
    o.values.unit = AngleUnit::degrees;
    const auto samples = read_text_as("huge.csv", std::string(c.row) + "\n", "csv", o);
    ASSERT_EQ(samples.size(), 1u);
    const Eigen::Quaterniond& q = samples[0].rotation;
    ASSERT_TRUE(q.coeffs().allFinite());
    EXPECT_NEAR(q.norm(), 1.0, 1e-12);
    if (std::isnan(c.angle_deg)) continue;
    const double half = std::remainder(c.angle_deg, 360.0) * M_PI / 360.0;
    Eigen::Quaterniond expected(std::cos(half), std::sin(half) * c.axis.x(), std::sin(half) * c.axis.y(),
                                std::sin(half) * c.axis.z());
    EXPECT_LT(std::min((q.coeffs() - expected.coeffs()).norm(), (q.coeffs() + expected.coeffs()).norm()), 1e-12);
  }
  // A quaternion, unlike a rotation vector, must have unit norm: a huge one
  // is refused at its line, not normalized and not NaN.
  RotationReaderOptions quat;
  try {
    read_text_as("huge.csv", "1,0,0,0\n1e308,1e308,1e308,1e308\n", "csv", quat);
    ADD_FAILURE() << "a quaternion of norm 2e308 was accepted";
  } catch (const ParseError& e) {
    EXPECT_EQ(e.line(), 2u) << e.what();
  }
}

TEST(DataHardeningIntegers, AHugeDeclaredPointCountIsNotAllocatedUpFront) {
  // POINTS 9e18 with one point: a truncation error, not std::length_error
  // from reserving 9e18 points.
  const std::string pcd = "FIELDS x y z\nPOINTS 9223372036854775807\nDATA ascii\n1 2 3\n";
  const std::string err = error_of([&] { read_point_cloud(write_text("huge_points.pcd", pcd), "pcd"); });
  EXPECT_NE(err.find("truncated: the header declares 9223372036854775807 points, the file has 1"), std::string::npos)
      << err;
  const std::string ply = "ply\nformat ascii 1.0\nelement vertex 9223372036854775807\nproperty float x\n"
                          "property float y\nproperty float z\nend_header\n1 2 3\n";
  EXPECT_NE(error_of([&] { read_point_cloud(write_text("huge_points.ply", ply), "ply"); }).find("truncated"),
            std::string::npos);
}
