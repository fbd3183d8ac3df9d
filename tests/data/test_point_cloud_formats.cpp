// Point-cloud files in every encoding (point_cloud.h): round trips through
// rotkit's writers, files built byte by byte here (independent of the
// writers: little-endian binary PCD, hand-made LZF streams for
// binary_compressed, big-endian PLY), lying and truncated headers, normals,
// and the real scans in ../shared/data/point-clouds.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <functional>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>

#include "data_test_util.h"
#include "rotkit/core/error.h"
#include "rotkit/data/point_cloud.h"

using namespace rotkit;
using namespace rotkit::data;
using rotkit_data_test::shared_data;
using rotkit_data_test::write_text;

namespace {

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const ParseError& e) {
    return e.what();
  } catch (const Error& e) {
    return std::string("(not a ParseError) ") + e.what();
  }
  return "(no error)";
}

// ---- bytes, written here without rotkit's encoder ------------------------------

// n bytes of v, least significant first (little-endian) or last.
void put_int(std::string& out, std::uint64_t v, int n, bool big = false) {
  for (int k = 0; k < n; ++k) {
    const int shift = 8 * (big ? n - 1 - k : k);
    out += static_cast<char>((v >> shift) & 0xff);
  }
}
void put_f32(std::string& out, float f, bool big = false) {
  std::uint32_t bits;
  std::memcpy(&bits, &f, 4);
  put_int(out, bits, 4, big);
}
void put_f64(std::string& out, double d, bool big = false) {
  std::uint64_t bits;
  std::memcpy(&bits, &d, 8);
  put_int(out, bits, 8, big);
}

Eigen::Matrix3Xd random_points(int n, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-3, 3);
  Eigen::Matrix3Xd p(3, n);
  for (int k = 0; k < n; ++k) p.col(k) = Eigen::Vector3d(u(rng), u(rng), u(rng));
  return p;
}

Eigen::Matrix3Xd random_normals(int n, unsigned seed) {
  Eigen::Matrix3Xd m = random_points(n, seed);
  for (int k = 0; k < n; ++k) m.col(k).normalize();
  return m;
}

Eigen::Matrix3Xd as_float(const Eigen::Matrix3Xd& m) { return m.cast<float>().cast<double>(); }

std::string pcd_header(const std::string& fields, const std::string& size, const std::string& type,
                       const std::string& count, std::size_t width, std::size_t height, const std::string& data) {
  return "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS " + fields + "\nSIZE " + size +
         "\nTYPE " + type + "\nCOUNT " + count + "\nWIDTH " + std::to_string(width) + "\nHEIGHT " +
         std::to_string(height) + "\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " + std::to_string(width * height) + "\nDATA " +
         data + "\n";
}

}  // namespace

// ---- round trips ---------------------------------------------------------------

TEST(DataPointCloudFormats, RoundTripEveryEncodingPrecisionAndNormals) {
  const Eigen::Matrix3Xd points = random_points(301, 5);
  const Eigen::Matrix3Xd normals = random_normals(301, 6);
  struct Case {
    const char* format;
    PointCloudEncoding encoding;
  };
  const Case cases[] = {{"pcd", PointCloudEncoding::ascii},  {"pcd", PointCloudEncoding::binary},
                        {"pcd", PointCloudEncoding::binary_compressed}, {"ply", PointCloudEncoding::ascii},
                        {"ply", PointCloudEncoding::binary}, {"ply", PointCloudEncoding::binary_big_endian},
                        {"xyz", PointCloudEncoding::ascii}};
  for (const Case& c : cases) {
    for (bool single : {false, true}) {
      for (bool with_normals : {false, true}) {
        SCOPED_TRACE(std::string(c.format) + " " + to_string(c.encoding) + (single ? " float" : " double") +
                     (with_normals ? " normals" : ""));
        PointCloud cloud;
        cloud.points = points;
        if (with_normals) cloud.normals = normals;
        PointCloudWriteOptions o;
        o.encoding = c.encoding;
        o.single_precision = single;
        std::ostringstream out;
        write_point_cloud(out, cloud, file_format(c.format), o);
        const std::string path = write_text(std::string("rt_") + c.format + "." + c.format, out.str());
        PointCloudReadReport report;
        const PointCloud back = read_point_cloud_with_normals(path, c.format, &report);
        EXPECT_EQ(report.encoding, c.encoding);
        ASSERT_EQ(back.size(), points.cols());
        // double: bit-exact; float: exactly the float of each coordinate.
        if (single && c.encoding == PointCloudEncoding::ascii) {
          // Text keeps the digits: 9 of them read back as the nearest double.
          EXPECT_LT((back.points - as_float(points)).cwiseAbs().maxCoeff(), 1e-6);
        } else {
          EXPECT_EQ(back.points, single ? as_float(points) : points);
        }
        EXPECT_EQ(read_point_cloud(path, c.format), back.points);
        ASSERT_EQ(back.has_normals(), with_normals);
        EXPECT_EQ(report.file_has_normals, with_normals);
        EXPECT_EQ(report.dropped_normals, 0u);
        if (with_normals) {
          // Read back normalized: equal to the written unit normals up to the
          // rounding of their storage and of the normalization.
          EXPECT_LT((back.normals - normals).cwiseAbs().maxCoeff(), single ? 2e-7 : 4e-16);
          EXPECT_LT((back.normals.colwise().norm().array() - 1.0).abs().maxCoeff(), 4e-16);
        }
      }
    }
  }
}

TEST(DataPointCloudFormats, WritersRefuseEncodingsTheirFormatLacksAndNonFiniteValues) {
  std::ostringstream out;
  PointCloudWriteOptions o;
  o.encoding = PointCloudEncoding::binary_compressed;
  EXPECT_NE(error_of([&] { write_point_cloud(out, random_points(2, 1), file_format("ply"), o); }).find("ply has no binary_compressed"),
            std::string::npos);
  o.encoding = PointCloudEncoding::binary_big_endian;
  EXPECT_NE(error_of([&] { write_point_cloud(out, random_points(2, 1), file_format("pcd"), o); }).find("pcd has no binary_big_endian"),
            std::string::npos);
  o.encoding = PointCloudEncoding::binary;
  EXPECT_NE(error_of([&] { write_point_cloud(out, random_points(2, 1), file_format("xyz"), o); }).find("xyz has no binary"),
            std::string::npos);
  PointCloud bad;
  bad.points = random_points(3, 2);
  bad.normals = random_normals(2, 3);
  EXPECT_NE(error_of([&] { write_point_cloud(out, bad, file_format("pcd")); }).find("2 normals for 3 points"), std::string::npos);
  bad.points(1, 1) = std::numeric_limits<double>::infinity();
  bad.normals.resize(3, 0);
  EXPECT_NE(error_of([&] { write_point_cloud(out, bad, file_format("ply")); }).find("non-finite"), std::string::npos);
  EXPECT_EQ(parse_point_cloud_encoding("binary_little_endian"), PointCloudEncoding::binary);
  EXPECT_NE(error_of([&] { parse_point_cloud_encoding("zip"); }).find("expected ascii, binary"), std::string::npos);
}

// ---- PCD, byte by byte ------------------------------------------------------------

TEST(DataPointCloudFormats, HandBuiltBinaryPcdWithMixedTypesPaddingCountsAndInvalidPoints) {
  // An organized 2x2 cloud as PCL lays it out: x F4, y F8, z I2, a 3-byte
  // "_" padding (U1 COUNT 3), rgb U4, a 5-value histogram F4, normals F4; the
  // point (1, 0) is invalid (NaN x y z).
  const std::string header =
      pcd_header("x y z _ rgb hist normal_x normal_y normal_z", "4 8 2 1 4 4 4 4 4", "F F I U U F F F F",
                 "1 1 1 3 1 5 1 1 1", 2, 2, "binary");
  const double xs[4] = {0.5, std::nan(""), -2.25, 1e-3};
  const double ys[4] = {-1.0 / 3, std::nan(""), 7.0, 1e300};
  const int zs[4] = {-32768, 0, 32767, -5};
  const float nrm[4][3] = {{0, 0, 2}, {0, 0, 0}, {3, 4, 0}, {0, -1, 0}};
  std::string data;
  for (int k = 0; k < 4; ++k) {
    put_f32(data, static_cast<float>(xs[k]));
    put_f64(data, ys[k]);
    put_int(data, static_cast<std::uint16_t>(zs[k]), 2);
    data += std::string("\xAA\xBB\xCC", 3);
    put_int(data, 0xFF00FFu, 4);
    for (int h = 0; h < 5; ++h) put_f32(data, std::nanf(""));  // never read
    for (int c = 0; c < 3; ++c) put_f32(data, nrm[k][c]);
  }
  ASSERT_EQ(data.size(), 4u * (4 + 8 + 2 + 3 + 4 + 20 + 12));
  const std::string path = write_text("hand.pcd", header + data);
  PointCloudReadReport report;
  const PointCloud cloud = read_point_cloud_with_normals(path, "pcd", &report);
  ASSERT_EQ(cloud.size(), 3);
  EXPECT_EQ(report.invalid_points, 1u);
  EXPECT_EQ(report.declared_points, 4u);
  EXPECT_EQ(cloud.points.col(0), Eigen::Vector3d(0.5, -1.0 / 3, -32768));
  EXPECT_EQ(cloud.points.col(1), Eigen::Vector3d(-2.25, 7.0, 32767));
  EXPECT_EQ(cloud.points.col(2), Eigen::Vector3d(static_cast<float>(1e-3), 1e300, -5));
  ASSERT_TRUE(cloud.has_normals());
  EXPECT_EQ(cloud.normals.col(0), Eigen::Vector3d(0, 0, 1));
  EXPECT_NEAR((cloud.normals.col(1) - Eigen::Vector3d(0.6, 0.8, 0)).norm(), 0, 1e-16);
  EXPECT_EQ(cloud.normals.col(2), Eigen::Vector3d(0, -1, 0));
  // One byte more or less: the header does not describe the data.
  EXPECT_NE(error_of([&] { read_point_cloud(write_text("long.pcd", header + data + "x"), "pcd"); })
                .find(":11: 1 bytes after the last point (byte offset 212)"),
            std::string::npos);
  EXPECT_NE(error_of([&] { read_point_cloud(write_text("short.pcd", header + data.substr(1)), "pcd"); })
                .find(":11: truncated: the header declares 4 points of 53 bytes, the data ends in point 3"),
            std::string::npos);
}

TEST(DataPointCloudFormats, EveryPcdTypeAndSizeReadsInBinaryAndAscii) {
  struct Type {
    const char* type;
    int size;
    bool is_float, is_signed;
  };
  const Type types[] = {{"F", 4, true, true},  {"F", 8, true, true},  {"I", 1, false, true}, {"I", 2, false, true},
                        {"I", 4, false, true}, {"I", 8, false, true}, {"U", 1, false, false}, {"U", 2, false, false},
                        {"U", 4, false, false}, {"U", 8, false, false}};
  for (const Type& t : types) {
    SCOPED_TRACE(std::string(t.type) + std::to_string(t.size));
    // Values at the ends of each range where they are exact in a double.
    const double lo = t.is_float ? -1.5 : t.is_signed ? -std::ldexp(1.0, std::min(8 * t.size - 1, 53)) : 0;
    const double hi = t.is_float ? 2.75 : std::ldexp(1.0, std::min(8 * t.size - (t.is_signed ? 1 : 0), 53)) - 1;
    const double values[3] = {lo, hi, t.is_float ? 0.125 : 7};
    const std::string s = std::to_string(t.size) + " " + std::to_string(t.size) + " " + std::to_string(t.size);
    const std::string ty = std::string(t.type) + " " + t.type + " " + t.type;
    std::string data;
    for (double v : values) {
      if (t.is_float && t.size == 4) put_f32(data, static_cast<float>(v));
      else if (t.is_float) put_f64(data, v);
      else put_int(data, static_cast<std::uint64_t>(static_cast<std::int64_t>(v)), t.size);
    }
    const Eigen::Vector3d expected(values[0], values[1], values[2]);
    const std::string bin = pcd_header("x y z", s, ty, "1 1 1", 1, 1, "binary") + data;
    const Eigen::Matrix3Xd b = read_point_cloud(write_text("type.pcd", bin), "pcd");
    ASSERT_EQ(b.cols(), 1);
    EXPECT_EQ(b.col(0), expected);
    std::ostringstream row;
    row.precision(17);
    row << values[0] << " " << values[1] << " " << values[2] << "\n";
    const std::string ascii = pcd_header("x y z", s, ty, "1 1 1", 1, 1, "ascii") + row.str();
    EXPECT_EQ(read_point_cloud(write_text("type_ascii.pcd", ascii), "pcd").col(0), expected);
  }
  // A type and size PCL does not write.
  const std::string f2 = pcd_header("x y z", "2 4 4", "F F F", "1 1 1", 1, 1, "binary") + std::string(10, '\0');
  EXPECT_NE(error_of([&] { read_point_cloud(write_text("f2.pcd", f2), "pcd"); }).find("TYPE F with SIZE 2 is not a PCD type"),
            std::string::npos);
}

TEST(DataPointCloudFormats, HandBuiltCompressedPcdWithLiteralRunsAndBackReferences) {
  // Two points (1, 1, 2) and (1, 1, 2), x y z F4, stored field after field:
  // x0 x1 y0 y1 z0 z1 = 4 x [00 00 80 3F] then 2 x [00 00 00 40].
  std::string lzf;
  lzf += '\x03';                                // literal run of 4 bytes
  lzf += std::string("\x00\x00\x80\x3F", 4);
  lzf += std::string("\xE0\x03\x03", 3);        // back-reference: 7 + 3 + 2 = 12 bytes, 4 back (overlapping)
  lzf += '\x03';                                // literal run of 4 bytes
  lzf += std::string("\x00\x00\x00\x40", 4);
  lzf += std::string("\x40\x03", 2);            // back-reference: 2 + 2 = 4 bytes, 4 back
  std::string sizes;
  put_int(sizes, lzf.size(), 4);
  put_int(sizes, 24, 4);
  const std::string header = pcd_header("x y z", "4 4 4", "F F F", "1 1 1", 2, 1, "binary_compressed");
  const Eigen::Matrix3Xd p = read_point_cloud(write_text("hand_lzf.pcd", header + sizes + lzf), "pcd");
  ASSERT_EQ(p.cols(), 2);
  EXPECT_EQ(p.col(0), Eigen::Vector3d(1, 1, 2));
  EXPECT_EQ(p.col(1), Eigen::Vector3d(1, 1, 2));

  // The same bytes with each fault: every one a clear error at the DATA line.
  auto with = [&](const std::string& sz, const std::string& body) {
    return error_of([&] { read_point_cloud(write_text("bad_lzf.pcd", header + sz + body), "pcd"); });
  };
  auto sizes_of = [](std::uint64_t c, std::uint64_t u) {
    std::string s;
    put_int(s, c, 4);
    put_int(s, u, 4);
    return s;
  };
  EXPECT_NE(with(sizes_of(lzf.size(), 28), lzf).find(":11: binary_compressed: the uncompressed size is 28 bytes, POINTS x bytes per point is 2 x 12"),
            std::string::npos);
  EXPECT_NE(with(sizes_of(4000000000u, 24), lzf).find("declares 4000000000 compressed bytes, the file has 15"),
            std::string::npos);
  EXPECT_NE(with(sizes_of(lzf.size(), 24), lzf + "z").find("1 bytes after the compressed data"), std::string::npos);
  std::string past = lzf;
  past[5] = '\xE0';  // first back-reference 4 back: fine; now 8 bytes back from offset 4
  past[7] = '\x07';
  EXPECT_NE(with(sizes_of(lzf.size(), 24), past).find("corrupt LZF data at byte offset 5 of the compressed data: a back-reference reaches 8 bytes back"),
            std::string::npos);
  std::string literal = lzf;
  literal[0] = '\x1F';  // a run of 32 bytes in a 17-byte stream
  EXPECT_NE(with(sizes_of(lzf.size(), 24), literal).find("a literal run of 32 bytes passes the end"), std::string::npos);
  EXPECT_NE(with(sizes_of(lzf.size() - 1, 24), lzf.substr(0, lzf.size() - 1)).find("a back-reference is cut short"),
            std::string::npos);
  EXPECT_NE(with(sizes_of(lzf.size() - 2, 24), lzf.substr(0, lzf.size() - 2)).find("decompresses to 20 bytes, the header declares 24"),
            std::string::npos);
  EXPECT_NE(with(sizes_of(0, 24), "").find("0 compressed bytes cannot hold 24"), std::string::npos);
  EXPECT_NE(with("\x05\x00\x00", "").find("needs 8 bytes of sizes"), std::string::npos);
}

TEST(DataPointCloudFormats, LzfRoundTripsAndRefusesEveryOverrun) {
  std::mt19937 rng(3);
  for (std::size_t n : {0u, 1u, 2u, 3u, 40u, 1000u, 70000u}) {
    for (int kind = 0; kind < 3; ++kind) {
      std::vector<std::uint8_t> in(n);
      for (std::size_t k = 0; k < n; ++k) {
        in[k] = kind == 0 ? static_cast<std::uint8_t>(rng()) : kind == 1 ? static_cast<std::uint8_t>(k % 7)
                                                                          : static_cast<std::uint8_t>((k / 300) & 1);
      }
      const auto packed = lzf_compress(in.data(), in.size());
      if (kind > 0 && n >= 1000) {
        EXPECT_LT(packed.size(), n / 4) << "repetitive data must compress";
      }
      EXPECT_EQ(lzf_decompress(packed.data(), packed.size(), n), in) << n << " " << kind;
      // Every truncation of the stream is refused (or gives fewer bytes).
      for (std::size_t cut = 0; cut < std::min<std::size_t>(packed.size(), 40); ++cut) {
        EXPECT_THROW(lzf_decompress(packed.data(), cut, n), InvalidInput);
      }
    }
  }
  // Random streams: an error or exactly the declared size, never a crash
  // (ASan runs this too).
  for (int trial = 0; trial < 2000; ++trial) {
    std::vector<std::uint8_t> junk(1 + rng() % 64);
    for (auto& b : junk) b = static_cast<std::uint8_t>(rng());
    const std::size_t expect = rng() % 300;
    try {
      EXPECT_EQ(lzf_decompress(junk.data(), junk.size(), expect).size(), expect);
    } catch (const InvalidInput&) {
    }
  }
}

TEST(DataPointCloudFormats, PcdHeadersThatLie) {
  const std::string three = "1 2 3\n";
  auto err = [](const std::string& text) { return error_of([&] { read_point_cloud(write_text("lie.pcd", text), "pcd"); }); };
  // WIDTH x HEIGHT against POINTS.
  std::string h = pcd_header("x y z", "4 4 4", "F F F", "1 1 1", 2, 3, "ascii");
  h.replace(h.find("POINTS 6"), 8, "POINTS 5");
  EXPECT_NE(err(h + three).find(":11: WIDTH 2 x HEIGHT 3 is not POINTS 5"), std::string::npos);
  EXPECT_NE(err("FIELDS x y z\nWIDTH 4294967296\nHEIGHT 4294967296\nPOINTS 0\nDATA ascii\n").find("x HEIGHT 4294967296 is not POINTS 0"),
            std::string::npos);
  // PCD 0.5 without POINTS: WIDTH x HEIGHT.
  EXPECT_EQ(read_point_cloud(write_text("v5.pcd", "FIELDS x y z\nWIDTH 1\nHEIGHT 2\nDATA ascii\n1 2 3\n4 5 6\n"), "pcd").cols(), 2);
  // More rows than POINTS.
  EXPECT_NE(err(pcd_header("x y z", "4 4 4", "F F F", "1 1 1", 1, 1, "ascii") + three + three)
                .find(":13: a row after the 1 points the header declares"),
            std::string::npos);
  // SIZE / TYPE / COUNT entries that do not match FIELDS, x with COUNT 2.
  EXPECT_NE(err(pcd_header("x y z", "4 4", "F F F", "1 1 1", 1, 1, "binary")).find(":4: SIZE has 2 entries for 3 FIELDS"),
            std::string::npos);
  EXPECT_NE(err(pcd_header("x y z", "4 4 4", "F F F F", "1 1 1", 1, 1, "binary")).find(":5: TYPE has 4 entries"),
            std::string::npos);
  EXPECT_NE(err(pcd_header("x y z", "4 4 4", "F F F", "2 1 1", 1, 1, "binary")).find("field x has COUNT 2, not 1"),
            std::string::npos);
  EXPECT_NE(err("FIELDS x y z\nPOINTS 1\nDATA binary\n").find(":3: DATA binary needs a SIZE line"), std::string::npos);
  EXPECT_NE(err("FIELDS x y z\nSIZE 4 4 3\n").find(":2: SIZE '3' is not 1, 2, 4 or 8"), std::string::npos);
  EXPECT_NE(err("FIELDS x y z\nTYPE F F D\n").find(":2: TYPE 'D' is not F, I or U"), std::string::npos);
  EXPECT_NE(err("FIELDS x y z\nPOINTS 1\nDATA zip\n").find(":3: DATA 'zip' is not ascii, binary or binary_compressed"),
            std::string::npos);
  // A huge POINTS over 12 bytes of data: an error after reading them, without
  // allocating for the declared count.
  std::string huge = pcd_header("x y z", "4 4 4", "F F F", "1 1 1", 1, 1, "binary");
  huge.replace(huge.find("WIDTH 1"), 7, "WIDTH 9223372036854775807");
  huge.replace(huge.find("POINTS 1"), 8, "POINTS 9223372036854775807");
  std::string one;
  for (float v : {1.f, 2.f, 3.f}) put_f32(one, v);
  EXPECT_NE(err(huge + one).find("declares 9223372036854775807 points of 12 bytes, the data ends in point 1"),
            std::string::npos);
  // The same in binary_compressed: the uncompressed size cannot match.
  std::string zhuge = huge;
  zhuge.replace(zhuge.find("DATA binary"), 11, "DATA binary_compressed");
  EXPECT_NE(err(zhuge + std::string("\x01\0\0\0\xff\xff\xff\xff\0", 9)).find("the uncompressed size is 4294967295"),
            std::string::npos);
}

TEST(DataPointCloudFormats, BinaryNonFinitePointsNameThePointAndField) {
  const std::string header = pcd_header("x y z", "4 4 4", "F F F", "1 1 1", 3, 1, "binary");
  std::string data;
  for (float v : {1.f, 2.f, 3.f, 4.f, std::numeric_limits<float>::infinity(), 6.f, std::nanf(""), 8.f, 9.f}) put_f32(data, v);
  const std::string path = write_text("inf.pcd", header + data);
  EXPECT_NE(error_of([&] { read_point_cloud(path, "pcd"); }).find(":11: point 1, field y: the point has a non-finite coordinate (inf)"),
            std::string::npos);
  auto lenient = PointCloudReader::open(path, "pcd", true);
  Eigen::Vector3d p;
  int n = 0;
  while (lenient->next(p)) ++n;
  EXPECT_EQ(n, 1);
  EXPECT_EQ(lenient->invalid_points(), 1u);  // the NaN point
  EXPECT_EQ(lenient->skipped(), 2u);         // and the inf one
  ASSERT_EQ(lenient->skipped_messages().size(), 1u);
}

// ---- PLY, byte by byte -------------------------------------------------------------

TEST(DataPointCloudFormats, HandBuiltBigEndianPlyWithElementsBeforeAndAfter) {
  for (bool big : {true, false}) {
    SCOPED_TRACE(big ? "big-endian" : "little-endian");
    const std::string header = std::string("ply\nformat ") + (big ? "binary_big_endian" : "binary_little_endian") +
                               " 1.0\ncomment hand-built\nelement camera 1\nproperty float32 fx\nproperty uint16 w\n"
                               "element material 2\nproperty list uint8 int32 ids\nproperty char tag\n"
                               "element vertex 3\nproperty double x\nproperty uchar red\nproperty float y\n"
                               "property int z\nproperty short nx\nproperty ushort ny\nproperty int8 nz\n"
                               "element face 1\nproperty list uchar uint vertex_indices\nend_header\n";
    std::string data;
    put_f32(data, 500.0f, big);  // camera
    put_int(data, 640, 2, big);
    put_int(data, 2, 1, big);    // material 0: 2 ids, a tag
    put_int(data, 7, 4, big);
    put_int(data, 8, 4, big);
    put_int(data, 'a', 1, big);
    put_int(data, 0, 1, big);    // material 1: no ids, a tag
    put_int(data, 'b', 1, big);
    const double xs[3] = {0.1, -2.5, 1e-200};
    for (int k = 0; k < 3; ++k) {
      put_f64(data, xs[k], big);
      put_int(data, 255, 1, big);
      put_f32(data, 0.5f * static_cast<float>(k), big);
      put_int(data, static_cast<std::uint32_t>(-1000 * k), 4, big);
      put_int(data, static_cast<std::uint16_t>(-3), 2, big);  // normal (-3, 4, 0): unit (-0.6, 0.8, 0)
      put_int(data, 4, 2, big);
      put_int(data, 0, 1, big);
    }
    put_int(data, 3, 1, big);  // the face: not read
    for (int v = 0; v < 3; ++v) put_int(data, static_cast<std::uint64_t>(v), 4, big);
    const std::string path = write_text("hand.ply", header + data);
    const PointCloud cloud = read_point_cloud_with_normals(path, "ply");
    ASSERT_EQ(cloud.size(), 3);
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(cloud.points.col(k), Eigen::Vector3d(xs[k], 0.5 * k, -1000.0 * k)) << k;
      ASSERT_TRUE(cloud.has_normals());
      EXPECT_NEAR((cloud.normals.col(k) - Eigen::Vector3d(-0.6, 0.8, 0)).norm(), 0, 1e-16);
    }
    // Cut inside the second material, inside the last vertex.
    const std::size_t first_vertex = 6 + 10 + 2;
    EXPECT_NE(error_of([&] { read_point_cloud(write_text("cut.ply", header + data.substr(0, 17)), "ply"); })
                  .find(":20: truncated: the element 'material' ends in row 1, property tag (byte offset 17)"),
              std::string::npos);
    EXPECT_NE(error_of([&] { read_point_cloud(write_text("cut.ply", header + data.substr(0, first_vertex + 60)), "ply"); })
                  .find(":20: truncated: the header declares 3 points of 22 bytes, the data ends in point 2"),
              std::string::npos);
  }
}

TEST(DataPointCloudFormats, PlyHeadersAndListsThatLie) {
  auto err = [](const std::string& text) { return error_of([&] { read_point_cloud(write_text("lie.ply", text), "ply"); }); };
  const std::string vertex = "element vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
  EXPECT_NE(err("ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float128 x\n").find(":4: unknown PLY type 'float128'"),
            std::string::npos);
  EXPECT_NE(err("ply\nformat binary_little_endian 2.0\n").find(":2: PLY format binary_little_endian needs the version 1.0"),
            std::string::npos);
  EXPECT_NE(err("ply\nformat ascii 1.0\nelement face 1\nproperty list float int v\n").find("count type must be an integer"),
            std::string::npos);
  EXPECT_NE(err("ply\nformat ascii 1.0\nelement vertex 1\nproperty list uchar float x\n").find("list properties of vertices"),
            std::string::npos);
  // A negative list length (int8 -1), and a list claiming 2^32 - 1 items.
  EXPECT_NE(err("ply\nformat binary_little_endian 1.0\nelement face 1\nproperty list int8 int v\n" + vertex + "\xff")
                .find(":9: element 'face' row 0, property v: a negative list length -1 (byte offset 0)"),
            std::string::npos);
  EXPECT_NE(err("ply\nformat binary_little_endian 1.0\nelement face 1\nproperty list uint int v\n" + vertex +
                std::string("\xff\xff\xff\xff", 4))
                .find("truncated: the element 'face' ends in row 0, property v (byte offset 0)"),
            std::string::npos);
  // 9e18 rows of lists before the vertices: ends with the bytes, not the count.
  EXPECT_NE(err("ply\nformat binary_little_endian 1.0\nelement face 9223372036854775807\nproperty list uchar int v\n" + vertex +
                std::string(100, '\0'))
                .find("truncated: the element 'face' ends in row 100"),
            std::string::npos);
  // A non-finite vertex coordinate in binary: its point and field.
  std::string data;
  put_f32(data, 1);
  put_f32(data, 2);
  put_f32(data, std::nanf(""));
  EXPECT_NE(err("ply\nformat binary_little_endian 1.0\n" + vertex + data).find(":7: point 0, field z: the point has a non-finite coordinate (nan)"),
            std::string::npos);
}

// ---- normals, text headers ---------------------------------------------------------

TEST(DataPointCloudFormats, NonFiniteNormalsDropTheCloudsNormalsWithAReport) {
  const std::string pcd = "FIELDS x y z normal_x normal_y normal_z\nPOINTS 4\nDATA ascii\n"
                          "1 2 3 0 0 1\nnan nan nan nan nan nan\n4 5 6 nan nan nan\n7 8 9 0 0 0\n";
  PointCloudReadReport report;
  const PointCloud cloud = read_point_cloud_with_normals(write_text("nrm.pcd", pcd), "pcd", &report);
  EXPECT_EQ(cloud.size(), 3);
  EXPECT_FALSE(cloud.has_normals());
  EXPECT_TRUE(report.file_has_normals);
  EXPECT_EQ(report.invalid_points, 1u);
  EXPECT_EQ(report.dropped_normals, 2u);
  EXPECT_NE(report.note.find("2 of 3 points have a NaN, infinite or zero normal (the first: point 1, line 6)"),
            std::string::npos)
      << report.note;
}

TEST(DataPointCloudFormats, CsvAndXyzHeadersNameTheColumns) {
  const std::string csv = "# scan\nz,x,y,nz,nx,ny\n3,1,2,1,0,0\n6,4,5,0,1,0\n";
  const PointCloud c = read_point_cloud_with_normals(write_text("cloud.csv", csv));
  ASSERT_EQ(c.size(), 2);
  EXPECT_EQ(c.points.col(0), Eigen::Vector3d(1, 2, 3));
  ASSERT_TRUE(c.has_normals());
  EXPECT_EQ(c.normals.col(0), Eigen::Vector3d(0, 0, 1));
  EXPECT_EQ(c.normals.col(1), Eigen::Vector3d(1, 0, 0));
  // A header without x y z names: the first three columns; only the first row may be one.
  const Eigen::Matrix3Xd t = read_point_cloud(write_text("cloud.txt", "a b c d\n1 2 3 4\n"));
  EXPECT_EQ(t.col(0), Eigen::Vector3d(1, 2, 3));
  EXPECT_NE(error_of([&] { read_point_cloud(write_text("twice.xyz", "x y z\nx y z\n")); }).find(":2: column 1 'x' is not a number"),
            std::string::npos);
  EXPECT_NE(error_of([&] { read_point_cloud(write_text("narrow.csv", "x,y\n1,2\n")); }).find(":1: a header row needs at least 3"),
            std::string::npos);
  for (const char* ext : {".xyz", ".txt", ".csv", ".pcd", ".ply", ".pcd.gz"}) {
    EXPECT_EQ(std::string(point_cloud_format_of(std::string("a") + ext).name),
              std::string(ext).find("pcd") != std::string::npos   ? "pcd"
              : std::string(ext).find("ply") != std::string::npos ? "ply"
                                                                  : "xyz");
  }
}

// Text clouds as other tools write them: CloudCompare's "//X Y Z ..." header
// and title lines, PTS's count line (Leica, Open3D), colour columns, CRLF.
TEST(DataPointCloudFormats, TextCloudsOfOtherTools) {
  // A title that names no x y z fixes no column count: rows of 6 read (x y z first).
  const Eigen::Matrix3Xd titled = read_point_cloud(write_text("titled.xyz", "exported by a scanner\n1 2 3 9 9 9\n4 5 6 9 9 9\n"));
  ASSERT_EQ(titled.cols(), 2);
  EXPECT_EQ(titled.col(1), Eigen::Vector3d(4, 5, 6));
  // A header that names x y z still fixes it: a shorter row is an error at its line.
  EXPECT_NE(error_of([&] { read_point_cloud(write_text("named.xyz", "x y z r g b\n1 2 3 4 5 6\n1 2 3\n")); })
                .find("named.xyz:3: a point row has 6 values, found 3"),
            std::string::npos);
  // CloudCompare: "//X Y Z Nx Ny Nz" with CRLF line ends.
  const PointCloud cc =
      read_point_cloud_with_normals(write_text("cc.txt", "//X,Y,Z,Nx,Ny,Nz\r\n1,2,3,0,0,2\r\n4,5,6,0,3,0\r\n"));
  ASSERT_EQ(cc.size(), 2);
  EXPECT_EQ(cc.points.col(0), Eigen::Vector3d(1, 2, 3));
  ASSERT_TRUE(cc.has_normals());
  EXPECT_EQ(cc.normals.col(1), Eigen::Vector3d(0, 1, 0));
  EXPECT_EQ(read_point_cloud(write_text("cc.asc", "// X Y Z\n1 2 3\n")).col(0), Eigen::Vector3d(1, 2, 3));
  // Open3D's .xyzn: normals in columns 4-6 without a header.
  const PointCloud xyzn = read_point_cloud_with_normals(write_text("o3d.xyzn", "1 2 3 0 0 2\n4 5 6 0 3 0\n"));
  ASSERT_TRUE(xyzn.has_normals());
  EXPECT_EQ(xyzn.normals.col(0), Eigen::Vector3d(0, 0, 1));
  EXPECT_NE(error_of([&] { read_point_cloud(write_text("bad.xyzn", "1 2 3\n")); }).find("bad.xyzn:1: a point row has 6 values, found 3"),
            std::string::npos);
  // PTS: the count line, then "x y z intensity r g b"; the count is checked both ways.
  const Eigen::Matrix3Xd pts = read_point_cloud(write_text("scan.pts", "2\n1 2 3 -120 10 20 30\n4 5 6 -80 10 20 30\n"));
  ASSERT_EQ(pts.cols(), 2);
  EXPECT_EQ(pts.col(0), Eigen::Vector3d(1, 2, 3));
  EXPECT_NE(error_of([&] { read_point_cloud(write_text("short.pts", "3\n1 2 3\n4 5 6\n")); })
                .find("short.pts:3: truncated: line 1 declares 3 points, the file has 2"),
            std::string::npos);
  EXPECT_NE(error_of([&] { read_point_cloud(write_text("long.pts", "1\n1 2 3\n4 5 6\n")); })
                .find("long.pts:3: a row after the 1 points line 1 declares"),
            std::string::npos);
  EXPECT_EQ(read_point_cloud(write_text("none.pts", "0\n")).cols(), 0);
  // One number that is no count (not whole) is a short point row.
  EXPECT_NE(error_of([&] { read_point_cloud(write_text("half.xyz", "2.5\n1 2 3\n")); })
                .find("half.xyz:1: a point needs at least 3 numbers"),
            std::string::npos);
  // ';' is not a separator, and the message says so.
  EXPECT_NE(error_of([&] { read_point_cloud(write_text("semi.csv", "1;2;3\n4;5;6\n")); })
                .find("semi.csv:1: a header row needs at least 3 columns (x y z), found 1 (fields are separated by "
                      "commas or white space, not ';')"),
            std::string::npos);
}

// ---- the real scans ------------------------------------------------------------------

// The first data row of a text PCD, parsed here with the C library.
Eigen::Vector3d first_ascii_row(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line) && line.rfind("DATA", 0) != 0) {
  }
  std::getline(in, line);
  Eigen::Vector3d p;
  EXPECT_EQ(std::sscanf(line.c_str(), "%lf %lf %lf", &p.x(), &p.y(), &p.z()), 3) << line;
  return p;
}

TEST(DataPointCloudFormats, EveryRealScanReadsAndSurvivesEveryEncoding) {
  const std::string dir = shared_data("point-clouds");
  if (!std::filesystem::is_directory(dir)) GTEST_SKIP() << dir << " is absent: shared data not here";
  std::size_t files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() != ".pcd") continue;
    const std::string path = entry.path().string();
    SCOPED_TRACE(path);
    ++files;
    PointCloudReadReport report;
    const PointCloud cloud = read_point_cloud_with_normals(path, "pcd", &report);
    ASSERT_GT(cloud.size(), 100);
    EXPECT_EQ(static_cast<std::size_t>(cloud.size()) + report.invalid_points, report.declared_points);
    EXPECT_LT(cloud.points.cwiseAbs().maxCoeff(), 1.0);  // the bunny: metres, a 0.15 m object
    if (report.encoding == PointCloudEncoding::ascii) {
      EXPECT_EQ(cloud.points.col(0), first_ascii_row(path));
    }
    if (report.file_has_normals && report.dropped_normals == 0) {
      EXPECT_LT((cloud.normals.colwise().norm().array() - 1).abs().maxCoeff(), 1e-15);
    }
    // Through every encoding of PCD and PLY: the same points and normals.
    for (const char* format : {"pcd", "ply"}) {
      for (PointCloudEncoding e : {PointCloudEncoding::binary, PointCloudEncoding::binary_compressed,
                                   PointCloudEncoding::binary_big_endian}) {
        const bool pcd = format == std::string("pcd");
        if (pcd ? e == PointCloudEncoding::binary_big_endian : e == PointCloudEncoding::binary_compressed) continue;
        std::ostringstream out;
        PointCloudWriteOptions o;
        o.encoding = e;
        write_point_cloud(out, cloud, file_format(format), o);
        const PointCloud back =
            read_point_cloud_with_normals(write_text(std::string("real.") + format, out.str()), format);
        EXPECT_EQ(back.points, cloud.points) << format << " " << to_string(e);
        EXPECT_EQ(back.has_normals(), cloud.has_normals());
        if (back.has_normals()) {
          EXPECT_LT((back.normals - cloud.normals).cwiseAbs().maxCoeff(), 4e-16);
        }
      }
    }
  }
  EXPECT_GE(files, 3u);
  const PointCloud bun0 = read_point_cloud_with_normals(dir + "/bun0.pcd");
  EXPECT_EQ(bun0.size(), 397);
  EXPECT_TRUE(bun0.has_normals());  // FIELDS x y z normal_x normal_y normal_z curvature
}

// ---- another writer: PCL -------------------------------------------------------------

TEST(DataPointCloudFormats, FilesWrittenByPcl) {
  // tests/data/point_clouds/README.md: the program and its formulas.
  const std::string dir = std::string(ROTKIT_SOURCE_DIR) + "/tests/data/point_clouds/";
  PointCloudReadReport report;
  const PointCloud organized = read_point_cloud_with_normals(dir + "pcl_organized_normals_compressed.pcd", "pcd", &report);
  EXPECT_EQ(report.encoding, PointCloudEncoding::binary_compressed);
  EXPECT_EQ(report.declared_points, 200u);
  EXPECT_EQ(report.invalid_points, 12u);  // k % 17 == 3 for k < 200
  ASSERT_EQ(organized.size(), 188);
  ASSERT_TRUE(organized.has_normals());
  Eigen::Index i = 0;
  for (int k = 0; k < 200; ++k) {
    if (k % 17 == 3) continue;
    const Eigen::Vector3d expected(0.01f * static_cast<float>(k), std::sin(0.1f * static_cast<float>(k)),
                                   -0.5f + 0.003f * static_cast<float>(k));
    EXPECT_LT((organized.points.col(i) - expected).norm(), 1e-7) << k;  // sinf may differ by an ulp
    EXPECT_EQ(organized.points(0, i), static_cast<double>(0.01f * static_cast<float>(k))) << k;
    ++i;
  }
  const Eigen::Vector3d unit = Eigen::Vector3d(0.0f, 0.6f, 0.8f).normalized();
  EXPECT_LT((organized.normals.colwise() - unit).cwiseAbs().maxCoeff(), 1e-15);
  for (const char* file : {"pcl_rgb_normals_compressed.pcd", "pcl_rgb_normals_binary.ply"}) {
    SCOPED_TRACE(file);
    const PointCloud c = read_point_cloud_with_normals(dir + file);
    ASSERT_EQ(c.size(), 50);
    ASSERT_TRUE(c.has_normals());
    for (int k = 0; k < 50; ++k) {
      EXPECT_EQ(c.points.col(k), Eigen::Vector3d(k, 2 * k, 0.25 * k)) << k;
      EXPECT_EQ(c.normals.col(k), Eigen::Vector3d(1, 0, 0)) << k;
    }
  }
}
