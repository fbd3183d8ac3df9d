#include "rotkit/data/text_source.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>

#include "rotkit/core/error.h"

#ifdef ROTKIT_DATA_HAVE_ZLIB
#include <zlib.h>
#endif

namespace rotkit {
namespace data {

std::string_view trim_ascii_space(std::string_view text) {
  std::size_t b = 0, e = text.size();
  while (b < e && is_ascii_space(text[b])) ++b;
  while (e > b && is_ascii_space(text[e - 1])) --e;
  return text.substr(b, e - b);
}

bool is_blank_line(std::string_view text) { return trim_ascii_space(text).empty(); }

// read() into `buffer`: the count (0 at the end), or -1 with `error` set to
// the reason. Implementations retry EINTR themselves.
class TextLineReader::ByteSource {
 public:
  virtual ~ByteSource() = default;
  virtual long read(char* buffer, std::size_t size, std::string* error) = 0;
};

namespace {

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

std::string errno_text(int code) { return std::strerror(code); }

// A POSIX file descriptor: read(2) reports an error (EIO, EISDIR for a
// directory on standard input, ...) as -1 with errno, where stdio's getc --
// and so std::cin -- returns the same EOF as at the end of the data.
class FdSource final : public TextLineReader::ByteSource {
 public:
  FdSource(int fd, bool owned) : fd_(fd), owned_(owned) {}
  ~FdSource() override {
    if (owned_) ::close(fd_);
  }
  long read(char* buffer, std::size_t size, std::string* error) override {
    while (true) {
      const ssize_t n = ::read(fd_, buffer, size);
      if (n >= 0) return static_cast<long>(n);
      if (errno == EINTR) continue;
      *error = errno_text(errno);
      return -1;
    }
  }

 private:
  int fd_;
  bool owned_;
};

// A stream the caller owns (tests, in-memory text). Read through its
// streambuf directly: the bytes already buffered first, then one underflow,
// so that a device that fails (its underflow throws, as std::istream would
// turn into badbit after dropping the bytes sgetn had copied) loses nothing
// before the error, which is reported with the streambuf's reason.
class StreamSource final : public TextLineReader::ByteSource {
 public:
  explicit StreamSource(std::istream& in) : in_(in) {}
  long read(char* buffer, std::size_t size, std::string* error) override {
    std::streambuf* sb = in_.rdbuf();
    if (!sb) return 0;
    using traits = std::char_traits<char>;
    try {
      std::streamsize avail = sb->in_avail();
      if (avail < 0) return 0;
      if (avail == 0) {
        if (traits::eq_int_type(sb->sgetc(), traits::eof())) return 0;
        avail = sb->in_avail();
        if (avail <= 0) {  // an unbuffered streambuf: one character
          buffer[0] = traits::to_char_type(sb->sbumpc());
          return 1;
        }
      }
      const std::streamsize want = std::min<std::streamsize>(avail, static_cast<std::streamsize>(size));
      return static_cast<long>(sb->sgetn(buffer, want));
    } catch (const std::exception& e) {
      *error = e.what();
    } catch (...) {
      *error = "the input stream failed";
    }
    try {
      in_.setstate(std::ios::badbit);  // throws if the caller asked the stream for exceptions
    } catch (...) {
    }
    return -1;
  }

 private:
  std::istream& in_;
};

#ifdef ROTKIT_DATA_HAVE_ZLIB
// zlib over a descriptor we opened (gzdopen takes it over): constant memory,
// so a compressed file streams like a plain one.
class GzipSource final : public TextLineReader::ByteSource {
 public:
  explicit GzipSource(int fd) : file_(gzdopen(fd, "rb")) {
    if (file_) {
      gzbuffer(file_, 1 << 16);
    } else {
      ::close(fd);
    }
  }
  ~GzipSource() override {
    if (file_) gzclose(file_);
  }
  bool is_open() const { return file_ != nullptr; }
  long read(char* buffer, std::size_t size, std::string* error) override {
    const int n = gzread(file_, buffer, static_cast<unsigned>(size));
    if (n > 0) return n;
    // gzread returns 0 both at a clean end and when the compressed stream
    // is cut short: gzerror tells them apart, so a truncated .gz is an error.
    int code = 0;
    const char* msg = gzerror(file_, &code);
    if (n == 0 && (code == Z_OK || code == Z_STREAM_END)) return 0;
    const std::string reason = code == Z_ERRNO ? errno_text(errno) : (msg && *msg ? msg : "gzip read error");
    *error = "gzip data is corrupt or cut short (" + reason + ")";
    return -1;
  }

 private:
  gzFile file_;
};
#endif

// open(2) and the checks std::ifstream does not make: a directory opens
// fine but every read fails with EISDIR.
int open_for_reading(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw InvalidInput(path + ": cannot open for reading (" + errno_text(errno) + ")");
  struct stat st;
  if (::fstat(fd, &st) == 0 && S_ISDIR(st.st_mode)) {
    ::close(fd);
    throw InvalidInput(path + ": cannot read (" + errno_text(EISDIR) + ")");
  }
  return fd;
}

constexpr std::size_t kBufferBytes = 1 << 16;
constexpr char kUtf8Bom[] = "\xEF\xBB\xBF";

}  // namespace

bool gzip_supported() {
#ifdef ROTKIT_DATA_HAVE_ZLIB
  return true;
#else
  return false;
#endif
}

TextLineReader::TextLineReader(std::unique_ptr<ByteSource> bytes, std::string source)
    : bytes_(std::move(bytes)), source_(std::move(source)), buffer_(kBufferBytes) {}

TextLineReader::TextLineReader(std::istream& in, std::string source)
    : TextLineReader(std::make_unique<StreamSource>(in), std::move(source)) {}

TextLineReader::~TextLineReader() = default;

std::unique_ptr<TextLineReader> TextLineReader::open(const std::string& path) {
  if (path == "-") {
    return std::unique_ptr<TextLineReader>(new TextLineReader(std::make_unique<FdSource>(0, false), "<stdin>"));
  }
  if (ends_with(path, ".gz")) {
#ifdef ROTKIT_DATA_HAVE_ZLIB
    auto gz = std::make_unique<GzipSource>(open_for_reading(path));
    if (!gz->is_open()) throw InvalidInput(path + ": cannot open for reading (zlib)");
    return std::unique_ptr<TextLineReader>(new TextLineReader(std::move(gz), path));
#else
    throw InvalidInput(path + ": this rotkit was built without zlib; decompress the file first (gunzip -k)");
#endif
  }
  return std::unique_ptr<TextLineReader>(
      new TextLineReader(std::make_unique<FdSource>(open_for_reading(path), true), path));
}

void TextLineReader::fail(std::size_t line, const std::string& what) const {
  throw ParseError(source_, line, what);
}

// More bytes into the buffer; false at the end of input. A read error stops
// the reading for good (a retry would return the next bytes, losing some).
// GzipSource's reasons are whole messages ("gzip data is corrupt or cut
// short (...)"); the others are the system's text after "read error: ".
bool TextLineReader::fill() {
  if (at_end_) return false;
  std::string error;
  const long n = bytes_->read(buffer_.data(), buffer_.size(), &error);
  if (n < 0) {
    at_end_ = true;
    const bool gzip = error.compare(0, 4, "gzip") == 0;
    fail(line_ + 1, gzip ? error : "read error: " + error);
  }
  pos_ = 0;
  end_ = static_cast<std::size_t>(n);
  if (n == 0) at_end_ = true;
  return n > 0;
}

long TextLineReader::read_raw(char* buffer, std::size_t size, std::string* error) {
  if (pos_ < end_) {
    const std::size_t n = std::min(size, end_ - pos_);
    std::memcpy(buffer, buffer_.data() + pos_, n);
    pos_ += n;
    return static_cast<long>(n);
  }
  if (at_end_) return 0;
  const long n = bytes_->read(buffer, size, error);
  if (n <= 0) at_end_ = true;  // an error stops the reading for good, as in fill()
  if (n < 0 && error->compare(0, 4, "gzip") != 0) *error = "read error: " + *error;
  return n;
}

bool TextLineReader::next_line(std::string& line) {
  line.clear();
  bool any = false;
  while (true) {
    if (pos_ == end_ && !fill()) break;
    const char* start = buffer_.data() + pos_;
    const std::size_t avail = end_ - pos_;
    const void* newline = std::memchr(start, '\n', avail);
    if (newline) {
      const std::size_t len = static_cast<std::size_t>(static_cast<const char*>(newline) - start);
      line.append(start, len);
      pos_ += len + 1;
      unterminated_ = false;
      any = true;
      break;
    }
    line.append(start, avail);
    pos_ = end_;
    any = true;
    unterminated_ = true;  // unless a '\n' follows in the next block
  }
  if (!any) return false;
  ++line_;
  if (line_ == 1 && line.compare(0, 3, kUtf8Bom) == 0) line.erase(0, 3);  // Excel's "CSV UTF-8"
  if (!line.empty() && line.back() == '\r') line.pop_back();
  return true;
}

void BadRowPolicy::reject(std::size_t line, const std::string& what) {
  if (!lenient_) throw ParseError(source_, line, what);
  ++skipped_;
  if (messages_.size() < kKeptMessages) messages_.push_back(source_ + ":" + std::to_string(line) + ": " + what);
}

bool parse_number(std::string_view token, double* out) {
  if (token.empty()) return false;
  const char* begin = token.data();
  const char* end = begin + token.size();
  // from_chars takes no '+': skip one, but not a second sign ("+-1", "++1").
  const char* first = (*begin == '+' && token.size() > 1 && begin[1] != '-' && begin[1] != '+') ? begin + 1 : begin;
  double v = 0;
  const auto result = std::from_chars(first, end, v);
  if (result.ptr != end) return false;
  if (result.ec == std::errc()) {
    *out = v;
    return true;
  }
  if (result.ec != std::errc::result_out_of_range) return false;
  // Out of range: overflow is refused; underflow takes strtod's denormal or
  // zero (from_chars leaves the value unset). The token has no white space
  // here (from_chars matched all of it), so strtod reads exactly it.
  const std::string copy(token);
  errno = 0;
  char* stop = nullptr;
  v = std::strtod(copy.c_str(), &stop);
  if (stop != copy.c_str() + copy.size()) return false;
  if (errno == ERANGE && std::abs(v) > 1.0) return false;  // overflow to inf
  *out = v;
  return true;
}

bool parse_integer(std::string_view token, long long* out) {
  if (token.empty()) return false;
  const char* begin = token.data();
  const char* end = begin + token.size();
  const char* first = (*begin == '+' && token.size() > 1 && begin[1] != '-' && begin[1] != '+') ? begin + 1 : begin;
  long long v = 0;
  const auto result = std::from_chars(first, end, v, 10);
  if (result.ec != std::errc() || result.ptr != end) return false;  // out of range: refused, never wrapped
  *out = v;
  return true;
}

std::vector<std::string> split_whitespace(std::string_view line) {
  std::vector<std::string> out;
  std::size_t i = 0;
  const std::size_t n = line.size();
  while (i < n) {
    while (i < n && is_ascii_space(line[i])) ++i;
    if (i >= n) break;
    std::size_t j = i;
    while (j < n && !is_ascii_space(line[j])) ++j;
    out.emplace_back(line.substr(i, j - i));
    i = j;
  }
  return out;
}

}  // namespace data
}  // namespace rotkit
