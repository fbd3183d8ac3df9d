#include "rotkit/data/text_source.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iostream>

#include "rotkit/core/error.h"

#ifdef ROTKIT_DATA_HAVE_ZLIB
#include <zlib.h>
#endif

namespace rotkit {
namespace data {

namespace {

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

#ifdef ROTKIT_DATA_HAVE_ZLIB
// A read-only streambuf over zlib's gzread: constant memory (one 64 KiB
// buffer), so a compressed file streams like a plain one.
class GzipBuffer final : public std::streambuf {
 public:
  explicit GzipBuffer(const std::string& path) : file_(gzopen(path.c_str(), "rb")) {
    if (file_) gzbuffer(file_, 1 << 16);
  }
  ~GzipBuffer() override {
    if (file_) gzclose(file_);
  }
  bool is_open() const { return file_ != nullptr; }
  bool failed() const { return failed_; }
  std::string error_message() const { return message_; }

 protected:
  int_type underflow() override {
    if (gptr() < egptr()) return traits_type::to_int_type(*gptr());
    const int n = gzread(file_, buffer_, sizeof buffer_);
    if (n < 0) {
      int code = 0;
      const char* msg = gzerror(file_, &code);
      failed_ = true;
      message_ = msg ? msg : "gzip read error";
      return traits_type::eof();
    }
    if (n == 0) {
      // gzread returns 0 both at a clean end and when the compressed stream
      // is cut short: tell them apart so a truncated .gz is an error.
      int code = 0;
      const char* msg = gzerror(file_, &code);
      if (code != Z_OK && code != Z_STREAM_END) {
        failed_ = true;
        message_ = msg ? msg : "gzip read error";
      }
      return traits_type::eof();
    }
    setg(buffer_, buffer_, buffer_ + n);
    return traits_type::to_int_type(*gptr());
  }

 private:
  gzFile file_;
  char buffer_[1 << 16];
  bool failed_ = false;
  std::string message_;
};
#endif

}  // namespace

bool gzip_supported() {
#ifdef ROTKIT_DATA_HAVE_ZLIB
  return true;
#else
  return false;
#endif
}

TextLineReader::TextLineReader(std::istream& in, std::string source) : in_(&in), source_(std::move(source)) {}

TextLineReader::~TextLineReader() {
  // The stream refers to the buffer: destroy it first.
  owned_.reset();
  owned_buffer_.reset();
}

std::unique_ptr<TextLineReader> TextLineReader::open(const std::string& path) {
  if (path == "-") return std::make_unique<TextLineReader>(std::cin, "<stdin>");
  if (ends_with(path, ".gz")) {
#ifdef ROTKIT_DATA_HAVE_ZLIB
    {
      std::ifstream probe(path);
      if (!probe) throw InvalidInput(path + ": cannot open for reading");
    }
    auto buffer = std::make_unique<GzipBuffer>(path);
    if (!buffer->is_open()) throw InvalidInput(path + ": cannot open for reading");
    auto stream = std::make_unique<std::istream>(buffer.get());
    auto reader = std::make_unique<TextLineReader>(*stream, path);
    reader->owned_buffer_ = std::move(buffer);
    reader->owned_ = std::move(stream);
    return reader;
#else
    throw InvalidInput(path + ": this rotkit was built without zlib; decompress the file first (gunzip -k)");
#endif
  }
  auto file = std::make_unique<std::ifstream>(path);
  if (!*file) throw InvalidInput(path + ": cannot open for reading");
  auto reader = std::make_unique<TextLineReader>(*file, path);
  reader->owned_ = std::move(file);
  return reader;
}

void TextLineReader::fail(std::size_t line, const std::string& what) const {
  throw ParseError(source_, line, what);
}

bool TextLineReader::next_line(std::string& line) {
  if (!std::getline(*in_, line)) {
#ifdef ROTKIT_DATA_HAVE_ZLIB
    if (auto* gz = dynamic_cast<GzipBuffer*>(owned_buffer_.get()); gz && gz->failed()) {
      fail(line_ + 1, "gzip data is corrupt or cut short (" + gz->error_message() + ")");
    }
#endif
    if (in_->bad()) fail(line_ + 1, "read error");
    return false;
  }
  ++line_;
  // getline stops at end of input without a '\n' and sets eof: the last line
  // of a file that does not end in a newline.
  unterminated_ = in_->eof();
#ifdef ROTKIT_DATA_HAVE_ZLIB
  if (auto* gz = dynamic_cast<GzipBuffer*>(owned_buffer_.get()); gz && gz->failed()) {
    fail(line_, "gzip data is corrupt or cut short (" + gz->error_message() + ")");
  }
#endif
  if (!line.empty() && line.back() == '\r') line.pop_back();
  return true;
}

void BadRowPolicy::reject(std::size_t line, const std::string& what) {
  if (!lenient_) throw ParseError(source_, line, what);
  ++skipped_;
  if (messages_.size() < kKeptMessages) messages_.push_back(source_ + ":" + std::to_string(line) + ": " + what);
}

bool parse_number(const std::string& token, double* out) {
  if (token.empty()) return false;
  const char* begin = token.c_str();
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(begin, &end);
  if (end != begin + token.size()) return false;
  if (errno == ERANGE && std::abs(v) > 1.0) return false;  // overflow to inf
  *out = v;
  return true;
}

bool parse_integer(const std::string& token, long long* out) {
  if (token.empty()) return false;
  const char* begin = token.c_str();
  char* end = nullptr;
  errno = 0;
  const long long v = std::strtoll(begin, &end, 10);
  if (end != begin + token.size() || errno == ERANGE) return false;
  *out = v;
  return true;
}

std::vector<std::string> split_whitespace(const std::string& line) {
  std::vector<std::string> out;
  std::size_t i = 0;
  const std::size_t n = line.size();
  while (i < n) {
    while (i < n && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    if (i >= n) break;
    std::size_t j = i;
    while (j < n && line[j] != ' ' && line[j] != '\t' && line[j] != '\r') ++j;
    out.emplace_back(line, i, j - i);
    i = j;
  }
  return out;
}

}  // namespace data
}  // namespace rotkit
