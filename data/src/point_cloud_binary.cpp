// Binary point clouds (point_cloud.h): the value types, LZF, and the reader
// of binary records (PCD binary and binary_compressed, PLY binary little and
// big endian) behind PointCloudReader; the writers' shared helpers.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "formats/point_cloud_support.h"
#include "rotkit/core/error.h"
#include "rotkit/data/rotation_writer.h"

namespace rotkit {
namespace data {

std::size_t scalar_bytes(PointScalar type) {
  switch (type) {
    case PointScalar::int8:
    case PointScalar::uint8: return 1;
    case PointScalar::int16:
    case PointScalar::uint16: return 2;
    case PointScalar::int32:
    case PointScalar::uint32:
    case PointScalar::float32: return 4;
    case PointScalar::int64:
    case PointScalar::uint64:
    case PointScalar::float64: return 8;
  }
  return 1;
}

const char* to_string(PointCloudEncoding encoding) {
  switch (encoding) {
    case PointCloudEncoding::ascii: return "ascii";
    case PointCloudEncoding::binary: return "binary";
    case PointCloudEncoding::binary_big_endian: return "binary_big_endian";
    case PointCloudEncoding::binary_compressed: return "binary_compressed";
  }
  return "?";
}

PointCloudEncoding parse_point_cloud_encoding(std::string_view name) {
  for (PointCloudEncoding e : {PointCloudEncoding::ascii, PointCloudEncoding::binary,
                               PointCloudEncoding::binary_big_endian, PointCloudEncoding::binary_compressed}) {
    if (name == to_string(e)) return e;
  }
  if (name == "binary_little_endian") return PointCloudEncoding::binary;
  throw InvalidInput("unknown point-cloud encoding " + quote_for_message(name) +
                     " (expected ascii, binary, binary_big_endian or binary_compressed)");
}

// ---- LZF ----------------------------------------------------------------------------
//
// liblzf's format (Marc Lehmann; the one PCL's lzf.cpp and Open3D read and
// write). A stream is a sequence of chunks, each starting with a control
// byte c:
//   c < 32:  a literal run, the next c + 1 bytes copied as they are;
//   c >= 32: a back-reference of length L = (c >> 5) + 2, where c >> 5 == 7
//            means 7 + the next byte (L up to 264), then one more byte b:
//            the copy starts D = ((c & 31) << 8) + b + 1 bytes back in the
//            output (D in [1, 8192]); D < L repeats the last D bytes.
// Every length is checked against both buffers before the bytes are moved.

std::vector<std::uint8_t> lzf_decompress(const std::uint8_t* in, std::size_t size, std::size_t expected_size) {
  std::vector<std::uint8_t> out(expected_size);
  std::size_t ip = 0, op = 0;
  auto fail = [&](std::size_t at, const std::string& what) -> void {
    throw InvalidInput("byte offset " + std::to_string(at) + " of the compressed data: " + what);
  };
  while (ip < size) {
    const std::size_t chunk = ip;
    const unsigned ctrl = in[ip++];
    if (ctrl < 32) {
      const std::size_t run = ctrl + 1;
      if (run > size - ip) fail(chunk, "a literal run of " + std::to_string(run) + " bytes passes the end of the data");
      if (run > expected_size - op) {
        fail(chunk, "a literal run passes the declared uncompressed size " + std::to_string(expected_size));
      }
      std::memcpy(out.data() + op, in + ip, run);
      ip += run;
      op += run;
    } else {
      std::size_t length = ctrl >> 5;
      if (length == 7) {
        if (ip >= size) fail(chunk, "a back-reference is cut short");
        length += in[ip++];
      }
      length += 2;
      if (ip >= size) fail(chunk, "a back-reference is cut short");
      const std::size_t distance = (static_cast<std::size_t>(ctrl & 31) << 8) + in[ip++] + 1;
      if (distance > op) {
        fail(chunk, "a back-reference reaches " + std::to_string(distance) + " bytes back, before the start of the output (" +
                        std::to_string(op) + " bytes)");
      }
      if (length > expected_size - op) {
        fail(chunk, "a back-reference passes the declared uncompressed size " + std::to_string(expected_size));
      }
      if (distance >= length) {
        std::memcpy(out.data() + op, out.data() + op - distance, length);
        op += length;
      } else {
        // Byte by byte: the source and the destination overlap when D < L
        // (a run repeating the last D bytes).
        for (std::size_t k = 0; k < length; ++k, ++op) out[op] = out[op - distance];
      }
    }
  }
  if (op != expected_size) {
    fail(size, "the data decompresses to " + std::to_string(op) + " bytes, the header declares " +
                   std::to_string(expected_size));
  }
  return out;
}

std::vector<std::uint8_t> lzf_compress(const std::uint8_t* in, std::size_t size) {
  constexpr std::size_t kMaxDistance = 8192, kMaxLength = 264, kMaxLiteral = 32;
  constexpr unsigned kHashBits = 14;
  std::vector<std::size_t> last(std::size_t(1) << kHashBits, std::numeric_limits<std::size_t>::max());
  std::vector<std::uint8_t> out;
  out.reserve(size + size / 32 + 8);
  std::size_t literal_start = 0, ip = 0;
  auto flush_literals = [&](std::size_t end) {
    while (literal_start < end) {
      const std::size_t run = std::min(kMaxLiteral, end - literal_start);
      out.push_back(static_cast<std::uint8_t>(run - 1));
      out.insert(out.end(), in + literal_start, in + literal_start + run);
      literal_start += run;
    }
  };
  while (ip + 2 < size) {
    const std::uint32_t h =
        ((static_cast<std::uint32_t>(in[ip]) << 16 | static_cast<std::uint32_t>(in[ip + 1]) << 8 | in[ip + 2]) *
         2654435761u) >> (32 - kHashBits);
    const std::size_t candidate = last[h];
    last[h] = ip;
    if (candidate != std::numeric_limits<std::size_t>::max() && ip - candidate <= kMaxDistance &&
        std::memcmp(in + candidate, in + ip, 3) == 0) {
      std::size_t length = 3;
      while (length < kMaxLength && ip + length < size && in[candidate + length] == in[ip + length]) ++length;
      flush_literals(ip);
      const std::size_t distance = ip - candidate - 1;  // stored as D - 1
      const std::size_t l = length - 2;
      if (l < 7) {
        out.push_back(static_cast<std::uint8_t>((l << 5) | (distance >> 8)));
      } else {
        out.push_back(static_cast<std::uint8_t>((7u << 5) | (distance >> 8)));
        out.push_back(static_cast<std::uint8_t>(l - 7));
      }
      out.push_back(static_cast<std::uint8_t>(distance & 0xff));
      ip += length;
      literal_start = ip;
    } else {
      ++ip;
    }
  }
  flush_literals(size);
  return out;
}

namespace formats {

// ---- values -------------------------------------------------------------------------

namespace {
std::uint64_t load_bits(const std::uint8_t* p, std::size_t n, bool big_endian) {
  std::uint64_t v = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const std::uint64_t byte = p[big_endian ? k : n - 1 - k];
    v = (v << 8) | byte;
  }
  return v;
}
void store_bits(std::string& out, std::uint64_t v, std::size_t n, bool big_endian) {
  char bytes[8];
  for (std::size_t k = 0; k < n; ++k) bytes[big_endian ? n - 1 - k : k] = static_cast<char>((v >> (8 * k)) & 0xff);
  out.append(bytes, n);
}
}  // namespace

double decode_scalar(const std::uint8_t* p, PointScalar type, bool big_endian) {
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
  // The common case on the common hosts: the file's byte order is ours.
  if (!big_endian && type == PointScalar::float32) {
    float f;
    std::memcpy(&f, p, 4);
    return f;
  }
  if (!big_endian && type == PointScalar::float64) {
    double d;
    std::memcpy(&d, p, 8);
    return d;
  }
#endif
  const std::uint64_t bits = load_bits(p, scalar_bytes(type), big_endian);
  switch (type) {
    case PointScalar::int8: return static_cast<std::int8_t>(bits);
    case PointScalar::uint8: return static_cast<double>(bits);
    case PointScalar::int16: return static_cast<std::int16_t>(bits);
    case PointScalar::uint16: return static_cast<double>(bits);
    case PointScalar::int32: return static_cast<std::int32_t>(bits);
    case PointScalar::uint32: return static_cast<double>(bits);
    case PointScalar::int64: return static_cast<double>(static_cast<std::int64_t>(bits));
    case PointScalar::uint64: return static_cast<double>(bits);
    case PointScalar::float32: {
      const std::uint32_t b32 = static_cast<std::uint32_t>(bits);
      float f;
      std::memcpy(&f, &b32, 4);
      return f;
    }
    case PointScalar::float64: {
      double d;
      std::memcpy(&d, &bits, 8);
      return d;
    }
  }
  return 0;
}

void encode_scalar(std::string& out, double v, PointScalar type, bool big_endian) {
  std::uint64_t bits = 0;
  switch (type) {
    case PointScalar::float32: {
      const float f = static_cast<float>(v);
      std::uint32_t b32;
      std::memcpy(&b32, &f, 4);
      bits = b32;
      break;
    }
    case PointScalar::float64: std::memcpy(&bits, &v, 8); break;
    case PointScalar::int8:
    case PointScalar::int16:
    case PointScalar::int32:
    case PointScalar::int64: bits = static_cast<std::uint64_t>(static_cast<std::int64_t>(v)); break;
    default: bits = static_cast<std::uint64_t>(v); break;
  }
  store_bits(out, bits, scalar_bytes(type), big_endian);
}

void check_writable(const PointCloud& cloud, const char* format) {
  if (!cloud.points.allFinite()) {
    throw InvalidInput(std::string(format) + ": a point to write has a non-finite coordinate");
  }
  if (cloud.has_normals()) {
    if (cloud.normals.cols() != cloud.points.cols()) {
      throw InvalidInput(std::string(format) + ": " + std::to_string(cloud.normals.cols()) + " normals for " +
                         std::to_string(cloud.points.cols()) + " points");
    }
    if (!cloud.normals.allFinite()) throw InvalidInput(std::string(format) + ": a normal to write is not finite");
  }
}

void refuse_encoding(const char* format, PointCloudEncoding encoding, const char* writes) {
  throw InvalidInput(std::string(format) + " has no " + to_string(encoding) + " encoding (it writes " + writes + ")");
}

void write_text_rows(std::ostream& out, const PointCloud& cloud, bool single_precision) {
  char buffer[32];
  auto put = [&](std::string& line, double v) {
    if (!line.empty()) line += ' ';
    if (single_precision) {
      std::snprintf(buffer, sizeof buffer, "%.9g", static_cast<double>(static_cast<float>(v)));
      line += buffer;
    } else {
      line += format_exact(v);
    }
  };
  std::string line;
  for (Eigen::Index k = 0; k < cloud.points.cols(); ++k) {
    line.clear();
    for (int r = 0; r < 3; ++r) put(line, cloud.points(r, k));
    if (cloud.has_normals()) {
      for (int r = 0; r < 3; ++r) put(line, cloud.normals(r, k));
    }
    line += '\n';
    out << line;
  }
}

int index_of_name(const std::vector<std::string>& fields, const char* name) {
  for (std::size_t k = 0; k < fields.size(); ++k) {
    const std::string& f = fields[k];
    if (f.size() != std::strlen(name)) continue;
    bool same = true;
    for (std::size_t c = 0; c < f.size() && same; ++c) {
      same = std::tolower(static_cast<unsigned char>(f[c])) == static_cast<unsigned char>(name[c]);
    }
    if (same) return static_cast<int>(k);
  }
  return -1;
}

}  // namespace formats

// ---- the binary reader ------------------------------------------------------------

namespace {

// a * b, or SIZE_MAX when it overflows (the product is then larger than any
// file and reported as such).
std::size_t saturating_product(std::size_t a, std::size_t b) {
  if (a != 0 && b > std::numeric_limits<std::size_t>::max() / a) return std::numeric_limits<std::size_t>::max();
  return a * b;
}

}  // namespace

class PointCloudReader::Binary {
 public:
  Binary(TextLineReader& lines, const PointCloudLayout& layout)
      : lines_(lines), layout_(layout), big_endian_(layout.encoding == PointCloudEncoding::binary_big_endian),
        buffer_(1 << 16) {
    const std::size_t fields[6] = {layout.fx, layout.fy, layout.fz, layout.fnx, layout.fny, layout.fnz};
    std::size_t offset = 0;
    std::vector<std::size_t> field_offset(layout.record.size());
    for (std::size_t f = 0; f < layout.record.size(); ++f) {
      field_offset[f] = offset;
      offset += scalar_bytes(layout.record[f].type) * layout.record[f].count;  // counts bounded by the header readers
    }
    record_bytes_ = offset;
    const int wanted = layout.has_normals ? 6 : 3;
    for (int v = 0; v < wanted; ++v) {
      value_field_[v] = fields[v];
      value_type_[v] = layout.record[fields[v]].type;
      value_offset_[v] = field_offset[fields[v]];
    }
    wanted_ = wanted;
    for (int v = 0; v < wanted; ++v) by_offset_[v] = v;
    std::sort(by_offset_, by_offset_ + wanted, [&](int a, int b) { return value_offset_[a] < value_offset_[b]; });
  }

  // The values of the next point (x y z [nx ny nz]) and its index; false
  // after the last, once the data is checked to end there (PCD).
  bool next(double* values, std::size_t* index) {
    if (!started_) start();
    if (point_ >= layout_.declared) {
      if (!end_checked_) {
        end_checked_ = true;
        if (layout_.exact_count && layout_.encoding != PointCloudEncoding::binary_compressed) check_end("the last point");
      }
      return false;
    }
    const std::size_t k = point_++;
    *index = k;
    if (layout_.encoding == PointCloudEncoding::binary_compressed) {
      for (int v = 0; v < wanted_; ++v) {
        const std::size_t at = column_start_[v] + k * column_stride_[v];
        values[v] = formats::decode_scalar(unpacked_.data() + at, value_type_[v], false);
      }
      return true;
    }
    if (end_ - pos_ >= record_bytes_) {  // the whole record is buffered: decode in place
      const std::uint8_t* record = buffer_.data() + pos_;
      for (int v = 0; v < wanted_; ++v) {
        values[v] = formats::decode_scalar(record + value_offset_[v], value_type_[v], big_endian_);
      }
      pos_ += record_bytes_;
      offset_ += record_bytes_;
      return true;
    }
    // Only the wanted values are copied, the bytes between them passed over:
    // no buffer the size of a record a hostile COUNT can make megabytes long.
    const std::size_t at = offset_;
    std::size_t pos = 0, got = 0;
    std::uint8_t bytes[8];
    for (int j = 0; j < wanted_; ++j) {
      const int v = by_offset_[j];
      const std::size_t n = scalar_bytes(value_type_[v]);
      const std::size_t gap = value_offset_[v] - pos;  // >= 0: x y z and the normals are distinct fields
      got += skip(gap);
      const std::size_t r = got == pos + gap ? read(bytes, n) : 0;
      got += r;
      if (r < n) truncated_point(k, at, got);
      values[v] = formats::decode_scalar(bytes, value_type_[v], big_endian_);
      pos = value_offset_[v] + n;
    }
    got += skip(record_bytes_ - pos);
    if (got < record_bytes_) truncated_point(k, at, got);
    return true;
  }

  const std::string& field_name(int v) const { return layout_.record[value_field_[v]].name; }

 private:
  [[noreturn]] void truncated_point(std::size_t k, std::size_t at, std::size_t got) const {
    fail("truncated: the header declares " + std::to_string(layout_.declared) + " points of " +
         std::to_string(record_bytes_) + " bytes, the data ends in point " + std::to_string(k) + " (byte offset " +
         std::to_string(at) + ": " + std::to_string(got) + " of its " + std::to_string(record_bytes_) + " bytes)");
  }

  [[noreturn]] void fail(const std::string& what) const { lines_.fail(layout_.header_line, what); }

  // Up to n bytes into dst; fewer only at the end of the input.
  std::size_t read(std::uint8_t* dst, std::size_t n) {
    std::size_t done = 0;
    while (done < n) {
      if (pos_ == end_ && !fill()) break;
      const std::size_t take = std::min(n - done, end_ - pos_);
      std::memcpy(dst + done, buffer_.data() + pos_, take);
      pos_ += take;
      done += take;
      offset_ += take;
    }
    return done;
  }
  // Passes over n bytes; the count passed (fewer only at the end).
  std::size_t skip(std::size_t n) {
    std::size_t done = 0;
    while (done < n) {
      if (pos_ == end_ && !fill()) break;
      const std::size_t take = std::min(n - done, end_ - pos_);
      pos_ += take;
      done += take;
      offset_ += take;
    }
    return done;
  }
  bool fill() {
    if (eof_) return false;
    std::string error;
    const long n = lines_.read_raw(reinterpret_cast<char*>(buffer_.data()), buffer_.size(), &error);
    if (n < 0) fail(error + " (byte offset " + std::to_string(offset_) + ")");
    pos_ = 0;
    end_ = static_cast<std::size_t>(n);
    if (n == 0) eof_ = true;
    return n > 0;
  }
  void check_end(const char* after) {
    if (pos_ == end_ && !fill()) return;
    std::size_t extra = 0;
    const std::size_t at = offset_;
    extra = skip(std::numeric_limits<std::size_t>::max());
    fail(std::to_string(extra) + " bytes after " + after + " (byte offset " + std::to_string(at) +
         "): the header's SIZE, COUNT or POINTS do not describe this data");
  }

  void start() {
    started_ = true;
    skip_elements_before();
    if (layout_.encoding == PointCloudEncoding::binary_compressed) unpack_compressed();
  }

  // PLY: the elements before the vertices, row by row when they have lists.
  void skip_elements_before() {
    for (const PointElementSkip& e : layout_.elements_before) {
      bool lists = false;
      std::size_t row_bytes = 0;
      for (const PointField& p : e.properties) {
        lists = lists || p.list;
        if (!p.list) row_bytes += scalar_bytes(p.type);
      }
      if (!lists) {
        const std::size_t bytes = saturating_product(e.rows, row_bytes);
        const std::size_t at = offset_;
        if (skip(bytes) < bytes) {
          fail("truncated: the element '" + e.name + "' (" + std::to_string(e.rows) + " rows of " +
               std::to_string(row_bytes) + " bytes from byte offset " + std::to_string(at) + ") passes the end of the file");
        }
        continue;
      }
      // Every row reads at least one byte (a list's count), so the loop ends
      // with the input whatever the declared row count.
      std::uint8_t value[8];
      for (std::size_t r = 0; r < e.rows; ++r) {
        for (const PointField& p : e.properties) {
          const std::size_t at = offset_;
          if (!p.list) {
            if (skip(scalar_bytes(p.type)) < scalar_bytes(p.type)) truncated_element(e, r, p, at);
            continue;
          }
          const std::size_t count_bytes = scalar_bytes(p.list_count_type);
          if (read(value, count_bytes) < count_bytes) truncated_element(e, r, p, at);
          const double count = formats::decode_scalar(value, p.list_count_type, big_endian_);
          if (count < 0) {
            fail("element '" + e.name + "' row " + std::to_string(r) + ", property " + p.name + ": a negative list length " +
                 format_number(count) + " (byte offset " + std::to_string(at) + ")");
          }
          const std::size_t bytes = saturating_product(static_cast<std::size_t>(count), scalar_bytes(p.type));
          if (skip(bytes) < bytes) truncated_element(e, r, p, at);
        }
      }
    }
  }
  [[noreturn]] void truncated_element(const PointElementSkip& e, std::size_t row, const PointField& p, std::size_t at) {
    fail("truncated: the element '" + e.name + "' ends in row " + std::to_string(row) + ", property " + p.name +
         " (byte offset " + std::to_string(at) + ")");
  }

  // PCD binary_compressed: two little-endian uint32, the compressed and the
  // uncompressed size, then the LZF data; uncompressed, each field's values
  // for all points one after the other (PCL's pcd_io.cpp, writeBinaryCompressed).
  void unpack_compressed() {
    std::uint8_t sizes[8];
    if (read(sizes, 8) < 8) fail("truncated: binary_compressed data needs 8 bytes of sizes (byte offset 0)");
    const std::size_t compressed = static_cast<std::size_t>(formats::decode_scalar(sizes, PointScalar::uint32, false));
    const std::size_t uncompressed = static_cast<std::size_t>(formats::decode_scalar(sizes + 4, PointScalar::uint32, false));
    const std::size_t expected = saturating_product(layout_.declared, record_bytes_);
    if (uncompressed != expected) {
      fail("binary_compressed: the uncompressed size is " + std::to_string(uncompressed) + " bytes, POINTS x bytes per point is " +
           std::to_string(layout_.declared) + " x " + std::to_string(record_bytes_) + " (byte offset 4)");
    }
    // The compressed bytes, as many as the file has (the vector grows with
    // what arrives, never to a size only the header claims).
    std::vector<std::uint8_t> packed;
    while (packed.size() < compressed) {
      const std::size_t chunk = std::min<std::size_t>(compressed - packed.size(), 1 << 20);
      const std::size_t old = packed.size();
      packed.resize(old + chunk);
      const std::size_t got = read(packed.data() + old, chunk);
      if (got < chunk) {
        fail("truncated: binary_compressed declares " + std::to_string(compressed) + " compressed bytes, the file has " +
             std::to_string(old + got) + " (byte offset 8)");
      }
    }
    check_end("the compressed data");
    if (layout_.declared == 0) return;  // PCL writes 8 filler bytes for an empty cloud
    // LZF makes at most 264 bytes of 3: a larger declared size is corrupt,
    // refused before its buffer is allocated.
    if (static_cast<std::uint64_t>(uncompressed) > 88 * static_cast<std::uint64_t>(compressed)) {
      fail("binary_compressed: " + std::to_string(compressed) + " compressed bytes cannot hold " +
           std::to_string(uncompressed) + " (LZF expands at most 88 times)");
    }
    try {
      unpacked_ = lzf_decompress(packed.data(), packed.size(), uncompressed);
    } catch (const ParseError&) {
      throw;
    } catch (const InvalidInput& e) {
      fail(std::string("binary_compressed: corrupt LZF data at ") + e.what());
    }
    std::vector<std::size_t> start(layout_.record.size());
    std::size_t at = 0;
    for (std::size_t f = 0; f < layout_.record.size(); ++f) {
      start[f] = at;
      at += layout_.declared * scalar_bytes(layout_.record[f].type) * layout_.record[f].count;
    }
    for (int v = 0; v < wanted_; ++v) {
      const PointField& f = layout_.record[value_field_[v]];
      column_start_[v] = start[value_field_[v]];
      column_stride_[v] = scalar_bytes(f.type) * f.count;
    }
  }

  TextLineReader& lines_;
  const PointCloudLayout& layout_;
  bool big_endian_;
  std::vector<std::uint8_t> buffer_;
  std::size_t pos_ = 0, end_ = 0, offset_ = 0;
  bool eof_ = false, started_ = false, end_checked_ = false;
  std::size_t record_bytes_ = 0, point_ = 0;
  std::vector<std::uint8_t> unpacked_;
  int by_offset_[6] = {};
  int wanted_ = 3;
  std::size_t value_field_[6] = {}, value_offset_[6] = {}, column_start_[6] = {}, column_stride_[6] = {};
  PointScalar value_type_[6] = {};
};

// The reader's binary path (the text path is point_cloud.cpp).
bool PointCloudReader::next(CloudPoint& p) {
  if (finished_) return false;
  if (layout_.encoding == PointCloudEncoding::ascii) return next_text(p);
  if (!binary_) binary_ = std::make_unique<Binary>(*lines_, layout_);
  double v[6];
  std::size_t k = 0;
  while (true) {
    if (!binary_->next(v, &k)) {
      finished_ = true;
      return false;
    }
    p.point = Eigen::Vector3d(v[0], v[1], v[2]);
    p.normal = layout_.has_normals ? Eigen::Vector3d(v[3], v[4], v[5])
                                   : Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
    if (p.point.allFinite()) return true;
    if (layout_.nan_is_invalid_point && p.point.hasNaN()) {
      ++skipped_nan_;  // PCL marks invalid points with NaN
      continue;
    }
    int bad = 0;
    while (bad < 2 && std::isfinite(v[bad])) ++bad;
    bad_.reject(layout_.header_line, "point " + std::to_string(k) + ", field " + binary_->field_name(bad) +
                                         ": the point has a non-finite coordinate (" + format_number(v[bad]) + ")");
  }
}

// Here, where Binary is a complete type (the unique_ptr member needs it).
PointCloudReader::PointCloudReader(std::unique_ptr<TextLineReader> lines, PointCloudLayout layout, bool lenient)
    : lines_(std::move(lines)), layout_(std::move(layout)), bad_(lenient, lines_->source()) {}

PointCloudReader::~PointCloudReader() = default;

}  // namespace data
}  // namespace rotkit
