#include "fuzz_targets.h"

#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <algorithm>
#include <fstream>
#include <memory>
#include <set>
#include <sstream>
#include <string_view>

#include <Eigen/Geometry>

#include "rotkit/core/error.h"
#include "rotkit/data/broad.h"
#include "rotkit/data/formats.h"
#include "rotkit/data/number_table.h"
#include "rotkit/data/point_cloud.h"
#include "rotkit/data/pose_graph.h"
#include "rotkit/data/rotation_reader.h"
#include "rotkit/data/rotation_writer.h"
#include "rotkit/data/text_source.h"

namespace rotkit_fuzz {

using namespace rotkit;
using namespace rotkit::data;

void fail(const std::string& what) {
  std::fprintf(stderr, "rotkit fuzz property broken: %s\n", what.c_str());
  std::fflush(stderr);
  std::abort();
}

namespace {

// ---- scratch files ----------------------------------------------------------

class ScratchDir {
 public:
  ScratchDir() {
    const char* tmp = std::getenv("TMPDIR");
    std::string pattern = std::string(tmp && *tmp ? tmp : "/tmp") + "/rotkit_fuzz_XXXXXX";
    std::vector<char> buf(pattern.begin(), pattern.end());
    buf.push_back('\0');
    if (!::mkdtemp(buf.data())) fail(std::string("mkdtemp: ") + std::strerror(errno));
    dir_ = buf.data();
  }
  ~ScratchDir() {
    for (const auto& f : files_) std::remove(f.c_str());
    ::rmdir(dir_.c_str());
  }
  // Writes `size` bytes to DIR/name and returns the path.
  std::string write(const std::string& name, const void* data, std::size_t size) {
    const std::string path = dir_ + "/" + name;
    {
      std::ofstream out(path, std::ios::binary | std::ios::trunc);
      out.write(static_cast<const char*>(data), static_cast<std::streamsize>(size));
      if (!out) fail("cannot write scratch file " + path);
    }
    files_.insert(path);  // a set: the same names every run, so no growth (libFuzzer
                          // runs LeakSanitizer after any run that allocates more than it frees)
    return path;
  }
  std::string write(const std::string& name, const std::string& text) { return write(name, text.data(), text.size()); }

 private:
  std::string dir_;
  std::set<std::string> files_;
};

ScratchDir& scratch() {
  static ScratchDir dir;  // destroyed at exit: the files go with it
  return dir;
}

// ---- properties ---------------------------------------------------------------

double angle_between(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  const Eigen::Quaterniond d = a.conjugate() * b;
  return 2.0 * std::atan2(d.vec().norm(), std::abs(d.w()));
}

std::string where(const RotationSample& s) { return "line " + std::to_string(s.line); }

// What every reader promises of a sample (rotation_reader.h): a canonical
// unit quaternion, finite numbers, NaN only as "no time".
void check_sample(const RotationSample& s, const char* format) {
  const Eigen::Quaterniond& q = s.rotation;
  const std::string at = std::string(format) + " " + where(s);
  if (!q.coeffs().allFinite()) fail(at + ": non-finite rotation");
  if (!(std::abs(q.norm() - 1.0) <= 1e-12)) fail(at + ": rotation is not unit");
  if (!(q.w() >= 0)) fail(at + ": rotation is not canonical (w < 0)");
  if (!std::isfinite(s.weight) || !(s.weight >= 0)) fail(at + ": weight is not finite and >= 0");
  if (std::isinf(s.time)) fail(at + ": infinite time");
  if (s.has_translation && !s.translation.allFinite()) fail(at + ": non-finite translation");
  if (s.has_information && !s.information.allFinite()) fail(at + ": non-finite information");
  // Graph readers mark their edges (ids may be negative there); an edge
  // recognized by its ids alone must have both.
  if (s.is_edge() && !s.edge && s.from_id < 0) fail(at + ": edge without a from id");
}

// Graph formats: vertices or edges (RotationReaderOptions::graph).
bool is_graph(const FileFormat& f) { return f.traits.relative_rotations; }

// Reads everything; false when the reader refused the input (a rotkit error).
bool read_all(const std::string& path, const FileFormat& format, const RotationReaderOptions& options,
              std::vector<RotationSample>* out) {
  out->clear();
  try {
    // One parsing thread: a helper thread per open (every variant, every
    // round trip) made the csv target ~50 times slower per input. The
    // number_table target fuzzes the two-thread path against this one.
    RotationReaderOptions one_thread = options;
    one_thread.parse_threads = 1;
    // 4 KiB blocks, not the default 512 KiB: an instrumented 512 KiB
    // allocation per open (every variant, every round trip) was most of the
    // text targets' time; inputs longer than a block cross block boundaries,
    // which read the same (tests/data's block-boundary tests).
    one_thread.parse_block_bytes = 4096;
    auto reader = open_rotation_reader(path, format, one_thread);
    RotationSample s;
    while (reader->next(s)) {
      check_sample(s, format.name);
      out->push_back(s);
    }
    // Lenient reading counts what it skipped; the messages are bounded.
    for (const auto& m : reader->skipped_messages()) {
      if (m.size() > 4096) fail("a skipped-row message of " + std::to_string(m.size()) + " bytes");
    }
    return true;
  } catch (const ParseError& e) {
    if (std::strlen(e.what()) > 4096 + e.file().size()) fail("an error message of " + std::to_string(std::strlen(e.what())) + " bytes");
    return false;
  } catch (const Error&) {
    return false;
  }
}

// Tolerance of a written-and-read-back rotation. 17 significant digits
// reproduce quaternions and matrices to rounding (~1e-16); TORO's roll pitch
// yaw near gimbal lock (pitch -> +-pi/2) lose up to sqrt(eps) in the angles,
// so its bound is looser.
double round_trip_tolerance(const FileFormat& f) { return f.traits.rotation == RotationLayout::roll_pitch_yaw ? 1e-7 : 1e-10; }

// Writes `samples` in every writable format that can hold them, reads each
// file back and compares: the same count, rotations, ids and edge ends.
void round_trip(const std::vector<RotationSample>& samples, const char* from) {
  if (samples.empty()) return;
  const bool edges = samples.front().is_edge();
  for (const FileFormat& w : file_formats(FormatUse::write_rotations)) {
    std::ostringstream text;
    try {
      auto writer = make_rotation_writer(text, w);
      for (const auto& s : samples) writer->write(s);
    } catch (const InvalidInput&) {
      continue;  // the format cannot hold these samples (edges as TUM, a time beyond int64 ns, ...)
    }
    const std::string path = scratch().write(std::string("round_trip.") + w.name, text.str());
    RotationReaderOptions options;
    options.parse_threads = 1;
    options.parse_block_bytes = 4096;
    if (is_graph(w)) options.graph = edges ? GraphElements::edges : GraphElements::vertices;
    std::vector<RotationSample> back;
    const std::string what = std::string(from) + " -> " + w.name;
    try {
      auto reader = open_rotation_reader(path, w, options);
      RotationSample s;
      while (reader->next(s)) back.push_back(s);
    } catch (const Error& e) {
      fail(what + ": the reader refuses what the writer wrote: " + e.what());
    }
    if (back.size() != samples.size()) {
      fail(what + ": " + std::to_string(samples.size()) + " samples written, " + std::to_string(back.size()) + " read back");
    }
    for (std::size_t k = 0; k < samples.size(); ++k) {
      const RotationSample& a = samples[k];
      const RotationSample& b = back[k];
      check_sample(b, w.name);
      const double angle = angle_between(a.rotation, b.rotation);
      if (!(angle <= round_trip_tolerance(w))) {
        fail(what + ": sample " + std::to_string(k) + " (" + where(a) + ") comes back " + format_number(angle) + " rad off");
      }
      if (edges && is_graph(w) && (a.from_id != b.from_id || a.to_id != b.to_id)) fail(what + ": edge ends changed");
      if (!edges && w.traits.ids && a.id >= 0 && a.id != b.id) fail(what + ": vertex id changed");
      if (std::string_view(w.name) == "euroc" && a.time_ns != RotationSample::kNoTimeNs && a.time_ns != b.time_ns) {
        fail(what + ": EuRoC nanoseconds changed from " + std::to_string(a.time_ns) + " to " + std::to_string(b.time_ns));
      }
    }
  }
}

// Graph formats as a whole (pose_graph.h): what read_pose_graph promises of
// the graph it returns, strict and lenient, and read_view_graph either
// refuses the input or returns a graph core's check accepts.
void view_graph_check(const std::string& path, const FileFormat& format) {
  for (bool lenient : {false, true}) {
    GraphReadOptions o;
    o.lenient = lenient;
    PoseGraph p;
    try {
      p = read_pose_graph(path, format, o);
    } catch (const Error&) {
      continue;  // refused with a message
    }
    const std::string at = std::string(format.name) + " read_pose_graph";
    std::set<ViewId> views(p.graph.views.begin(), p.graph.views.end());
    if (views.size() != p.graph.views.size()) fail(at + ": a view declared twice was kept");
    if (p.vertices.size() != p.graph.views.size()) fail(at + ": vertices and views differ in number");
    for (const RelativeRotation& e : p.graph.edges) {
      const std::string edge = at + " line " + std::to_string(e.line);
      if (e.from == e.to) fail(edge + ": a self-loop was kept");
      if (!views.empty() && (!views.count(e.from) || !views.count(e.to))) fail(edge + ": an undeclared end was kept");
      if (!(std::abs(e.rotation.norm() - 1.0) <= 1e-15)) fail(edge + ": the rotation is not renormalized");
      if (!e.information.allFinite() || e.information != e.information.transpose()) {
        fail(edge + ": the information is not finite and symmetric");
      }
    }
    try {
      const ViewGraph g = read_view_graph(path, format, o);
      if (g.edges.size() != p.graph.edges.size()) fail(at + ": read_view_graph and read_pose_graph differ");
    } catch (const Error&) {
      // refused with a message (an empty graph, core's check): fine
    }
  }
}

void rotation_target(const FileFormat& format, const std::uint8_t* data, std::size_t size) {
  const std::string path = scratch().write(std::string("input.") + format.name, data, size);
  std::vector<RotationSample> samples;
  std::vector<RotationReaderOptions> variants;
  if (format.traits.caller_columns) {
    // The representations and columns of the csv reader.
    RotationReaderOptions o;
    variants.push_back(o);
    o.values.order = QuatOrder::xyzw;
    o.weights = true;
    variants.push_back(o);
    for (const char* rep : {"matrix", "rotvec", "axis-angle", "mrp", "euler:ZYX", "euler:xzx"}) {
      RotationReaderOptions r;
      r.representation = Representation::parse(rep);
      r.times = rep[0] == 'r' || rep[0] == 'e';
      r.values.unit = rep[0] == 'e' ? AngleUnit::degrees : AngleUnit::radians;
      variants.push_back(r);
    }
  } else if (is_graph(format)) {
    for (GraphElements g : {GraphElements::automatic, GraphElements::vertices, GraphElements::edges}) {
      RotationReaderOptions o;
      o.graph = g;
      variants.push_back(o);
    }
  } else {
    variants.emplace_back();
  }
  for (const auto& base : variants) {
    for (bool lenient : {false, true}) {
      RotationReaderOptions o = base;
      o.lenient = lenient;
      if (!format.traits.orientations && o.graph == GraphElements::vertices) {
        // egs has no vertices: refused when opened, never a silent empty read.
        bool refused = false;
        try {
          open_rotation_reader(path, format, o);
        } catch (const InvalidInput&) {
          refused = true;
        }
        if (!refused) fail(std::string(format.name) + " vertices were not refused");
        continue;
      }
      if (read_all(path, format, o, &samples) && !lenient) round_trip(samples, format.name);
    }
  }
  if (is_graph(format)) view_graph_check(path, format);
}


// ---- point clouds -------------------------------------------------------------

// The encodings each point-cloud writer takes (write_point_cloud refuses the others).
std::vector<PointCloudEncoding> encodings_of(const FileFormat& w) {
  const std::string name = w.name;
  if (name == "pcd") {
    return {PointCloudEncoding::ascii, PointCloudEncoding::binary, PointCloudEncoding::binary_compressed};
  }
  if (name == "ply") return {PointCloudEncoding::ascii, PointCloudEncoding::binary, PointCloudEncoding::binary_big_endian};
  return {PointCloudEncoding::ascii};
}

void cloud_target(const FileFormat& format, const std::uint8_t* data, std::size_t size) {
  const char* ext = format.name;
  const std::string path = scratch().write(std::string("input.") + ext, data, size);
  // The whole-file readers (they reserve from the header's count).
  try {
    const Eigen::Matrix3Xd all = read_point_cloud(path, format);
    if (!all.allFinite()) fail(std::string(ext) + ": read_point_cloud gave a non-finite point");
  } catch (const Error&) {
  }
  PointCloud with_normals;
  bool read_normals = false;
  try {
    PointCloudReadReport report;
    with_normals = read_point_cloud_with_normals(path, format, &report);
    read_normals = true;
    if (!with_normals.points.allFinite()) fail(std::string(ext) + ": a non-finite point with normals");
    if (with_normals.has_normals()) {
      if (with_normals.normals.cols() != with_normals.points.cols()) fail(std::string(ext) + ": normals not one per point");
      if (!with_normals.normals.allFinite() ||
          ((with_normals.normals.colwise().norm().array() - 1.0).abs() > 1e-12).any()) {
        fail(std::string(ext) + ": a normal that is not a finite unit vector");
      }
      if (report.dropped_normals != 0) fail(std::string(ext) + ": normals kept although some were dropped");
    }
  } catch (const Error&) {
  }
  for (bool lenient : {false, true}) {
    std::vector<Eigen::Vector3d> points;
    try {
      auto reader = PointCloudReader::open(path, format, lenient);
      Eigen::Vector3d p;
      while (reader->next(p)) {
        if (!p.allFinite()) fail(std::string(ext) + ": a non-finite point");
        points.push_back(p);
      }
    } catch (const Error&) {
      continue;
    }
    if (lenient) continue;
    // Written in each format and encoding and read back: the same points,
    // exactly (17 digits, or float64 records), and the same normals.
    Eigen::Matrix3Xd m(3, static_cast<Eigen::Index>(points.size()));
    for (std::size_t k = 0; k < points.size(); ++k) m.col(static_cast<Eigen::Index>(k)) = points[k];
    if (read_normals && with_normals.points != m) fail(std::string(ext) + ": the two readers disagree");
    PointCloud cloud;
    cloud.points = m;
    if (read_normals) cloud.normals = with_normals.normals;
    for (const FileFormat& w : file_formats(FormatUse::write_point_clouds)) {
      for (PointCloudEncoding e : encodings_of(w)) {
        std::ostringstream text;
        PointCloudWriteOptions o;
        o.encoding = e;
        write_point_cloud(text, cloud, w, o);
        const std::string wext = std::string(w.name) + " " + to_string(e);
        const std::string back_path = scratch().write(std::string("round_trip.") + w.name, text.str());
        PointCloud back;
        try {
          back = read_point_cloud_with_normals(back_path, w);
        } catch (const Error& err) {
          fail(std::string(ext) + " -> " + wext + ": the reader refuses what the writer wrote: " + err.what());
        }
        if (back.points.cols() != m.cols() || back.points != m) fail(std::string(ext) + " -> " + wext + ": points changed");
        if (back.has_normals() != cloud.has_normals() ||
            (cloud.has_normals() && ((back.normals - cloud.normals).cwiseAbs().array() > 1e-15).any())) {
          fail(std::string(ext) + " -> " + wext + ": normals changed");
        }
      }
    }
  }
}

// LZF (PCD binary_compressed): the first two bytes give the declared size;
// the rest is decompressed (an error or exactly that size), and compressed
// and decompressed again (the same bytes).
void lzf(const std::uint8_t* data, std::size_t size) {
  if (size < 2) return;
  const std::size_t expected = static_cast<std::size_t>(data[0]) << 8 | data[1];
  try {
    const auto out = lzf_decompress(data + 2, size - 2, expected);
    if (out.size() != expected) fail("lzf: the output is not the declared size");
  } catch (const InvalidInput&) {
  }
  const auto packed = lzf_compress(data, size);
  std::vector<std::uint8_t> back;
  try {
    back = lzf_decompress(packed.data(), packed.size(), size);
  } catch (const InvalidInput& e) {
    fail(std::string("lzf: the decompressor refuses what the compressor wrote: ") + e.what());
  }
  if (!std::equal(back.begin(), back.end(), data)) fail("lzf: the round trip changed the bytes");
}


// ---- number table, number parser ----------------------------------------------

void number_table(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  for (int variant = 0; variant < 4; ++variant) {
    NumberTableReader::Options o;
    o.allow_non_finite = (variant & 1) != 0;
    o.lenient = (variant & 2) != 0;
    std::istringstream in(text);
    NumberTableReader reader(in, "fuzz", o);
    NumberRow row;
    try {
      while (reader.next(row)) {
        for (std::size_t k = 0; k < row.values.size(); ++k) {
          if (!o.allow_non_finite && !std::isfinite(row.values[k])) fail("number_table: a non-finite value passed");
          double again = 0;
          if (!parse_number(reader.field_text(k), &again)) fail("number_table: a value whose field does not parse");
          const bool same = again == row.values[k] || (std::isnan(again) && std::isnan(row.values[k]));
          if (!same) fail("number_table: a value differs from its field");
        }
      }
    } catch (const Error&) {
    }
  }
  // Blocks of a few bytes (boundaries inside every line) and the helper
  // thread: the same rows, lines, messages and header as one default block.
  auto outcome = [&](NumberTableReader::Options o) {
    std::istringstream in(text);
    NumberTableReader reader(in, "fuzz", o);
    NumberRow row;
    std::string out;
    try {
      while (reader.next(row)) {
        out += std::to_string(row.line) + (row.unterminated ? "u:" : ":");
        for (double v : row.values) out += format_exact(v) + ",";
        out += reader.current_line_text() + "\n";
      }
    } catch (const Error& e) {
      out += std::string("error ") + e.what();
    }
    for (const std::string& m : reader.skipped_messages()) out += "skipped " + m + "\n";
    for (const std::string& h : reader.header()) out += "header " + h + "\n";
    return out + std::to_string(reader.header_line()) + " " + std::to_string(reader.skipped());
  };
  for (int lenient = 0; lenient < 2; ++lenient) {
    NumberTableReader::Options o;
    o.lenient = lenient != 0;
    const std::string one_block = outcome(o);
    o.block_bytes = 1 + size % 7;
    o.threads = 2;
    if (outcome(o) != one_block) fail("number_table: small blocks and two threads read differently");
  }
}

// An independent integer reference: the digits accumulated by hand, with
// the int64 bounds checked on the magnitude.
bool reference_integer(std::string_view t, long long* out) {
  std::size_t k = 0;
  bool negative = false;
  if (k < t.size() && (t[k] == '+' || t[k] == '-')) negative = t[k++] == '-';
  if (k == t.size()) return false;
  const unsigned long long limit = negative ? 9223372036854775808ULL : 9223372036854775807ULL;
  unsigned long long v = 0;
  for (; k < t.size(); ++k) {
    if (t[k] < '0' || t[k] > '9') return false;
    const unsigned long long d = static_cast<unsigned long long>(t[k] - '0');
    if (v > (limit - d) / 10) return false;
    v = v * 10 + d;
  }
  *out = negative ? (v == 9223372036854775808ULL ? INT64_MIN : -static_cast<long long>(v)) : static_cast<long long>(v);
  return true;
}

void number_parser(const std::uint8_t* data, std::size_t size) {
  const std::string_view token(reinterpret_cast<const char*>(data), size);
  double v = 0;
  if (parse_number(token, &v)) {
    // Accepted: strtod reads the whole token to the same double.
    for (char c : token) {
      if (is_ascii_space(c) || c == '\0') fail("parse_number accepted white space or NUL");
    }
    const std::string copy(token);
    char* end = nullptr;
    const double ref = std::strtod(copy.c_str(), &end);
    if (end != copy.c_str() + copy.size()) fail("parse_number accepted what strtod does not read whole: " + quote_for_message(token));
    const bool same = ref == v || (std::isnan(ref) && std::isnan(v));
    if (!same) fail("parse_number and strtod differ on " + quote_for_message(token));
    if (std::isinf(v) && copy.find_first_of("iI") == std::string::npos) fail("parse_number overflowed to inf");
  }
  long long i = 0, ref = 0;
  const bool ok = parse_integer(token, &i);
  const bool ref_ok = reference_integer(token, &ref);
  if (ok != ref_ok || (ok && i != ref)) fail("parse_integer and the 128-bit reference differ on " + quote_for_message(token));
  // Messages: printable ASCII, bounded.
  const std::string q = quote_for_message(token);
  if (q.size() > 4 * 40 + 2 + 32) fail("quote_for_message is not bounded");
  for (char c : q) {
    if (c < 0x20 || c > 0x7e) fail("quote_for_message let a non-printable byte through");
  }
  // The splitters: no token holds white space, none is empty.
  for (const auto& t : split_whitespace(token)) {
    if (t.empty()) fail("split_whitespace gave an empty token");
    for (char c : t) {
      if (is_ascii_space(c)) fail("split_whitespace kept white space in a token");
    }
  }
}

// ---- BROAD ---------------------------------------------------------------------

void broad(const std::uint8_t* data, std::size_t size) {
  const std::string path = scratch().write("input.broad.csv", data, size);
  for (bool lenient : {false, true}) {
    BroadReader::Options o;
    o.lenient = lenient;
    try {
      auto reader = BroadReader::open(path, o);
      StillSegmentDetector detector;
      BroadSample s;
      while (reader->next(s)) {
        if (!std::isfinite(s.time_s) || !s.gyr.allFinite() || !s.acc.allFinite() || !s.mag.allFinite()) {
          fail("broad: a non-finite sensor value");
        }
        if (s.has_optical && (!s.optical.coeffs().allFinite() || std::abs(s.optical.norm() - 1) > 1e-12)) {
          fail("broad: optical quaternion not unit");
        }
        if (s.movement != 0 && s.movement != 1) fail("broad: movement not 0 or 1");
        detector.add(s.index, s.time_s, s.gyr);
      }
      for (const auto& seg : detector.finish()) {
        if (seg.end <= seg.begin) fail("broad: an empty still segment");
      }
    } catch (const Error&) {
    }
  }
  rotation_target(file_format("broad", FormatUse::read_rotations), data, size);
}

}  // namespace

const std::vector<Target>& targets() {
  // One target per format of the registry (formats.h): rotation_NAME for
  // the rotation readers, cloud_NAME for the point-cloud readers; a sensor
  // recording (traits.imu: broad) is its own target NAME, which also reads
  // its rotations.
  static const std::vector<Target> all = [] {
    std::vector<Target> t;
    // Pointers into file_formats() (the table lives as long as the program;
    // file_formats(use) would be a copy).
    for (const FileFormat& f : file_formats()) {
      if (!serves(f, FormatUse::read_rotations) || f.traits.imu) continue;
      const FileFormat* format = &f;
      t.push_back({std::string("rotation_") + f.name,
                   [format](const std::uint8_t* d, std::size_t n) { rotation_target(*format, d, n); }});
    }
    t.push_back({"broad", broad});
    for (const FileFormat& f : file_formats()) {
      if (!serves(f, FormatUse::read_point_clouds)) continue;
      const FileFormat* format = &f;
      t.push_back({std::string("cloud_") + f.name,
                   [format](const std::uint8_t* d, std::size_t n) { cloud_target(*format, d, n); }});
    }
    t.push_back({"lzf", lzf});
    t.push_back({"number_table", number_table});
    t.push_back({"number_parser", number_parser});
    return t;
  }();
  return all;
}

const Target* find_target(const std::string& name) {
  for (const auto& t : targets()) {
    if (name == t.name) return &t;
  }
  return nullptr;
}

}  // namespace rotkit_fuzz
