#include "rotkit/data/number_table.h"

#include <pthread.h>

#include <algorithm>
#include <csignal>
#include <charconv>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <exception>
#include <mutex>
#include <thread>

#include "rotkit/core/error.h"

namespace rotkit {
namespace data {

namespace {

// The fields of one line as [begin, end) offsets, with the same rules as
// split_fields (commas and/or white space; an empty field between two commas
// is kept so that it can be reported). No allocation once `spans` has grown.
void field_spans(std::string_view line, std::vector<std::pair<std::size_t, std::size_t>>& spans) {
  spans.clear();
  bool after_comma = false;
  const char* const data = line.data();
  const std::size_t n = line.size();
  std::size_t i = 0;
  while (i < n) {
    const char ch = data[i];
    if (ch == ',') {
      if (after_comma || spans.empty()) spans.emplace_back(i, i);  // ",," or a leading ','
      after_comma = true;
      ++i;
    } else if (is_ascii_space(ch)) {
      ++i;
    } else {
      // A token: scan to the next separator in one tight loop.
      const std::size_t start = i;
      while (i < n && data[i] != ',' && !is_ascii_space(data[i])) ++i;
      spans.emplace_back(start, i);
      after_comma = false;
      // Blanks then a comma end this token; a comma right after the token
      // must not count as an empty field.
      std::size_t j = i;
      while (j < n && is_ascii_space(data[j])) ++j;
      if (j < n && data[j] == ',') {
        i = j + 1;
        after_comma = true;
        // "1," at the end of the line: a trailing empty field.
        std::size_t k = i;
        while (k < n && is_ascii_space(data[k])) ++k;
        if (k == n) spans.emplace_back(n, n);
      } else {
        i = j;
      }
    }
  }
  if (after_comma && (spans.empty() || spans.back().first != n)) {
    // The line ends in a comma not yet closed by an empty field (",,"-style
    // endings and a lone ",").
    if (n == 0 || data[n - 1] == ',' || is_ascii_space(data[n - 1])) spans.emplace_back(n, n);
  }
}

// A span of the line as a double, by the one number parser (text_source.h).
bool parse_span(std::string_view line, std::size_t b, std::size_t e, double* out) {
  return parse_number(line.substr(b, e - b), out);
}

constexpr char kUtf8Bom[] = "\xEF\xBB\xBF";

}  // namespace

std::vector<std::string> split_fields(const std::string& line) {
  std::vector<std::pair<std::size_t, std::size_t>> spans;
  field_spans(line, spans);
  std::vector<std::string> out;
  out.reserve(spans.size());
  for (const auto& s : spans) out.emplace_back(line, s.first, s.second - s.first);
  return out;
}

// ---- blocks -------------------------------------------------------------------

// One data line of a block (blank and comment lines have none).
struct NumberTableReader::BlockLine {
  std::size_t line;                   // 1-based, counted from the block's first line
  std::size_t text_begin, text_end;   // in Block::bytes, without '\n' and one trailing '\r'
  std::size_t first_value, values;    // in Block::values (fast lines)
  bool slow;                          // left to the line-by-line rules
};

// Whole lines of the input and, once parsed, their numbers.
struct NumberTableReader::Block {
  enum class State { own, queued, parsing, parsed };
  // Bytes without the zero fill of a std::vector (read(2) writes them).
  struct Bytes {
    std::unique_ptr<char[]> memory;
    std::size_t capacity = 0;
    char* data() { return memory.get(); }
    const char* data() const { return memory.get(); }
    std::size_t size() const { return capacity; }
    char operator[](std::size_t k) const { return memory[k]; }
    // Grows to at least `n` bytes, keeping the first `keep`.
    void reserve(std::size_t n, std::size_t keep) {
      if (n <= capacity) return;
      std::unique_ptr<char[]> bigger(new char[n]);
      if (keep > 0) std::memcpy(bigger.get(), memory.get(), keep);
      memory = std::move(bigger);
      capacity = n;
    }
  };
  Bytes bytes;
  std::size_t begin = 0, size = 0;  // the lines are bytes[begin, size) (begin 3 past a BOM)
  std::size_t lines = 0;            // lines in the block, the final unterminated one included
  bool last_unterminated = false;   // the block's last line ends the input without '\n'
  bool read_failed = false;         // the input failed after the block's lines
  std::string read_error;
  std::vector<double> values;
  std::vector<BlockLine> data_lines;
  std::exception_ptr failure;  // the parse itself threw (out of memory)
  State state = State::own;

  void clear() {
    begin = size = lines = 0;
    last_unterminated = read_failed = false;
    read_error.clear();
    values.clear();
    data_lines.clear();
    failure = nullptr;
    state = State::own;
  }
};

namespace {
using Block = NumberTableReader::Block;
using BlockLine = NumberTableReader::BlockLine;

// The fast scan of one line [p, e) (no '\n'; its first byte is not white
// space): every field a number that from_chars takes whole, separated as
// field_spans separates them. Values are appended to `out`; false (with
// `out` as it was) when the line has anything else: an empty field, a
// token that is not a number, a '+' sign (left to parse_number), a value out
// of range (underflow: strtod's denormal) or, unless allowed, nan/inf. Such a
// line goes to the line-by-line rules, so the scan only has to be right on
// the lines it takes: from_chars never reads a separator, so stopping at a
// separator or the line's end means the token was taken whole.
bool scan_line(const char* p, const char* e, bool allow_non_finite, std::vector<double>& out) {
  const std::size_t mark = out.size();
  while (true) {
    // At a token's first byte (p < e, not white space).
    if (*p == ',' || *p == '+') break;
    double v;
    const auto r = std::from_chars(p, e, v);
    if (r.ec != std::errc()) break;
    p = r.ptr;
    if (!allow_non_finite && !std::isfinite(v)) break;
    out.push_back(v);
    if (p == e) return true;
    if (*p != ',' && !is_ascii_space(*p)) break;  // "1.5x": the token goes on
    while (p < e && is_ascii_space(*p)) ++p;
    if (p == e) return true;
    if (*p == ',') {
      ++p;
      while (p < e && is_ascii_space(*p)) ++p;
      if (p == e) break;  // "1," : a trailing empty field
    }
  }
  out.resize(mark);
  return false;
}

// Which lines of a block are data lines and whether their numbers are scanned.
struct LineRules {
  bool allow_non_finite, comment_lines, blank_lines, scan_numbers;
};

void parse_block(Block& b, const LineRules& rules) {
  const char* const base = b.bytes.data();
  const char* p = base + b.begin;
  const char* const end = base + b.size;
  std::size_t line = 0;
  // Rows of four numbers in about 80 bytes: reserve once, grow rarely.
  if (rules.scan_numbers) b.values.reserve((b.size - b.begin) / 16 + 8);
  b.data_lines.reserve((b.size - b.begin) / 64 + 4);
  while (p < end) {
    const char* nl = static_cast<const char*>(std::memchr(p, '\n', static_cast<std::size_t>(end - p)));
    const char* line_end = nl ? nl : end;
    const char* next = nl ? nl + 1 : end;
    ++line;
    const char* text_end = line_end;
    if (text_end > p && text_end[-1] == '\r') --text_end;
    const char* q = p;
    while (q < text_end && is_ascii_space(*q)) ++q;
    const bool blank = q == text_end;
    if ((!blank || rules.blank_lines) && (blank || *q != '#' || !rules.comment_lines)) {
      BlockLine d;
      d.line = line;
      d.text_begin = static_cast<std::size_t>(p - base);
      d.text_end = static_cast<std::size_t>(text_end - base);
      d.first_value = b.values.size();
      d.slow = blank || !rules.scan_numbers || !scan_line(q, text_end, rules.allow_non_finite, b.values);
      d.values = b.values.size() - d.first_value;
      b.data_lines.push_back(d);
    }
    p = next;
  }
  b.lines = line;
}

}  // namespace

// The pipeline of blocks. The calling thread reads every block (so only it
// ever waits on the input: the helper never blocks in read(2), and joining
// it at destruction is immediate) and hands blocks out in file order. A
// helper thread, started once the input turns out to be longer than one
// block, parses the blocks queued for it; the caller parses a block itself
// when the oldest one is still queued (it takes it back) or, while the
// helper works on the oldest, reads and parses one further ahead.
class NumberTableReader::Blocks {
 public:
  Blocks(TextLineReader& lines, const Options& options)
      : lines_(lines),
        rules_{options.allow_non_finite, options.comment_lines, options.blank_lines, options.scan_numbers},
        // After a header the caller read line by line, the bytes go on
        // mid-file: a byte-order mark belongs only to the very start.
        first_block_(lines.line() == 0),
        block_bytes_(options.block_bytes > 0 ? options.block_bytes : kDefaultBlockBytes),
        threads_(options.threads == 0
                     ? std::min(kMaxParseThreads, std::max(1u, std::thread::hardware_concurrency()))
                     : std::min(kMaxParseThreads, options.threads)) {}

  ~Blocks() {
    if (helper_.joinable()) {
      {
        std::lock_guard<std::mutex> lock(mutex_);
        stop_ = true;
      }
      work_cv_.notify_all();
      helper_.join();
    }
  }

  // The next block in file order, parsed; nullptr at the end of the input.
  // The block returned before is recycled.
  Block* next() {
    if (current_) {
      current_->clear();
      spare_.push_back(std::move(current_));
    }
    if (window_.empty()) {
      std::unique_ptr<Block> b = read_block();
      if (!b) return nullptr;
      window_.push_back(std::move(b));
    }
    Block* front = window_.front().get();
    while (true) {
      feed_helper();
      std::unique_lock<std::mutex> lock(mutex_);
      if (front->state == Block::State::parsed) break;
      if (front->state == Block::State::queued) {
        // Still waiting for the helper: the oldest block is parsed here.
        queue_.erase(std::find(queue_.begin(), queue_.end(), front));
        front->state = Block::State::own;
      }
      if (front->state == Block::State::own) {
        lock.unlock();
        parse(*front);
        lock.lock();
        front->state = Block::State::parsed;
        break;
      }
      // The helper is parsing the oldest block: read and parse a later one
      // meanwhile, or wait when the window is full.
      if (window_.size() < kWindowBlocks && !input_done_) {
        lock.unlock();
        std::unique_ptr<Block> b = read_block();
        if (b) {
          parse(*b);
          b->state = Block::State::parsed;
          lock.lock();
          window_.push_back(std::move(b));
        }
        continue;
      }
      done_cv_.wait(lock, [&] { return front->state == Block::State::parsed; });
      break;
    }
    current_ = std::move(window_.front());
    window_.pop_front();
    return current_.get();
  }

 private:
  void parse(Block& b) {
    try {
      parse_block(b, rules_);
    } catch (...) {
      b.failure = std::current_exception();
    }
  }

  // Queues up to two blocks for the helper, within the window.
  void feed_helper() {
    if (threads_ < 2 || input_done_) return;
    if (!helper_.joinable()) {
      if (window_.empty()) return;  // the first block alone: maybe all of a small input
      // Signals go to the caller's thread only (the helper starts with all
      // of them blocked): a program that blocks them around a critical step
      // (the CLI's atomic output) or handles them (temporary file clean-up)
      // sees no difference from a one-thread reader.
      sigset_t all, old;
      sigfillset(&all);
      ::pthread_sigmask(SIG_BLOCK, &all, &old);
      try {
        helper_ = std::thread([this] { helper_loop(); });
      } catch (const std::system_error&) {
        threads_ = 1;  // no thread to be had: parse alone
      }
      ::pthread_sigmask(SIG_SETMASK, &old, nullptr);
      if (threads_ < 2) return;
    }
    while (window_.size() < kWindowBlocks && !input_done_) {
      {
        std::lock_guard<std::mutex> lock(mutex_);
        if (queue_.size() >= 2) return;
      }
      std::unique_ptr<Block> b = read_block();
      if (!b) return;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        b->state = Block::State::queued;
        queue_.push_back(b.get());
        window_.push_back(std::move(b));
      }
      work_cv_.notify_one();
    }
  }

  void helper_loop() {
    std::unique_lock<std::mutex> lock(mutex_);
    while (true) {
      work_cv_.wait(lock, [&] { return stop_ || !queue_.empty(); });
      if (stop_) return;
      Block* b = queue_.front();
      queue_.pop_front();
      b->state = Block::State::parsing;
      lock.unlock();
      parse(*b);
      lock.lock();
      b->state = Block::State::parsed;
      done_cv_.notify_all();
    }
  }

  // The next block of whole lines from the input (caller's thread only), or
  // nullptr when the input is done. Reads until the block holds
  // block_bytes_, or a read came back short (a pipe with nothing more for
  // now: the lines already there are delivered without waiting, as a
  // line-by-line reader would) once it holds a '\n'. The partial line after
  // the block's last '\n' is carried to the next block.
  std::unique_ptr<Block> read_block() {
    if (input_done_) return nullptr;
    std::unique_ptr<Block> b;
    if (!spare_.empty()) {
      b = std::move(spare_.back());
      spare_.pop_back();
    } else {
      b = std::make_unique<Block>();
    }
    std::size_t capacity = std::max(block_bytes_, carry_.size() + 1);
    b->bytes.reserve(capacity, 0);
    std::memcpy(b->bytes.data(), carry_.data(), carry_.size());
    std::size_t size = carry_.size();
    carry_.clear();
    bool have_newline = false;  // the carry has none
    bool at_end = false;
    while (true) {
      if (size == b->bytes.size()) {
        if (have_newline) break;
        b->bytes.reserve(b->bytes.size() * 2, size);  // one line longer than the block
      }
      const std::size_t want = b->bytes.size() - size;
      const long n = lines_.read_raw(b->bytes.data() + size, want, &b->read_error);
      if (n < 0) {
        b->read_failed = true;
        at_end = true;
        break;
      }
      if (n == 0) {
        at_end = true;
        break;
      }
      if (!have_newline) have_newline = std::memchr(b->bytes.data() + size, '\n', static_cast<std::size_t>(n)) != nullptr;
      size += static_cast<std::size_t>(n);
      if (have_newline && (size >= block_bytes_ || static_cast<std::size_t>(n) < want)) break;
    }
    if (!at_end || b->read_failed) {
      // Whole lines only: the rest waits for the next block, or is lost with
      // the read error, which names its line (as the line reader does).
      const char* data = b->bytes.data();
      std::size_t cut = size;
      while (cut > 0 && data[cut - 1] != '\n') --cut;
      if (!b->read_failed) carry_.assign(data + cut, size - cut);
      size = cut;
    } else {
      b->last_unterminated = size > 0 && b->bytes[size - 1] != '\n';
    }
    if (at_end) input_done_ = true;
    b->size = size;
    if (first_block_) {
      first_block_ = false;
      if (size >= 3 && std::memcmp(b->bytes.data(), kUtf8Bom, 3) == 0) b->begin = 3;  // Excel's "CSV UTF-8"
    }
    return b;
  }

  TextLineReader& lines_;
  const LineRules rules_;
  bool first_block_;
  const std::size_t block_bytes_;
  unsigned threads_;
  std::string carry_;
  bool input_done_ = false;
  std::deque<std::unique_ptr<Block>> window_;  // read, not yet handed out, in file order
  std::unique_ptr<Block> current_;             // handed out by next()
  std::vector<std::unique_ptr<Block>> spare_;

  std::mutex mutex_;
  std::condition_variable work_cv_, done_cv_;
  std::deque<Block*> queue_;  // blocks of window_ for the helper, in file order
  bool stop_ = false;
  std::thread helper_;
};

// ---- the reader -----------------------------------------------------------------

NumberTableReader::NumberTableReader(std::unique_ptr<TextLineReader> lines, Options options)
    : owned_(std::move(lines)),
      lines_(owned_.get()),
      options_(options),
      bad_rows_(options.lenient, lines_->source()),
      blocks_(std::make_unique<Blocks>(*lines_, options_)) {}

NumberTableReader::NumberTableReader(TextLineReader& lines, Options options)
    : lines_(&lines),
      options_(options),
      bad_rows_(options.lenient, lines_->source()),
      blocks_(std::make_unique<Blocks>(*lines_, options_)),
      line_(lines.line()),
      first_line_(lines.line()) {}

NumberTableReader::NumberTableReader(std::istream& in, std::string source, Options options)
    : NumberTableReader(std::make_unique<TextLineReader>(in, std::move(source)), options) {}

NumberTableReader::~NumberTableReader() = default;

std::unique_ptr<NumberTableReader> NumberTableReader::open(const std::string& path, Options options) {
  return std::unique_ptr<NumberTableReader>(new NumberTableReader(TextLineReader::open(path), options));
}

void NumberTableReader::fail(std::size_t line, const std::string& what) const { lines_->fail(line, what); }

void NumberTableReader::materialize_line() const {
  if (buffer_ready_) return;
  buffer_.assign(current_text_.data(), current_text_.size());
  buffer_ready_ = true;
}

const std::string& NumberTableReader::current_line_text() const {
  materialize_line();
  return buffer_;
}

std::string_view NumberTableReader::field_text(std::size_t k) const {
  materialize_line();
  if (!spans_ready_) {
    field_spans(buffer_, spans_);
    spans_ready_ = true;
  }
  if (k >= spans_.size()) return {};
  return std::string_view(buffer_).substr(spans_[k].first, spans_[k].second - spans_[k].first);
}

bool NumberTableReader::slow_line(std::string_view text, std::size_t line, NumberRow& row) {
  materialize_line();
  field_spans(buffer_, spans_);
  spans_ready_ = true;
  const auto& spans = spans_;
  row.line = line;
  row.values.resize(spans.size());
  std::size_t bad = spans.size();
  for (std::size_t k = 0; k < spans.size(); ++k) {
    if (!parse_span(text, spans[k].first, spans[k].second, &row.values[k])) {
      bad = k;
      break;
    }
  }
  if (bad < spans.size()) {
    // A header names every column: no field of it is a number.
    bool any_number = false;
    double ignored;
    for (const auto& s : spans) any_number = any_number || parse_span(text, s.first, s.second, &ignored);
    if (!seen_data_ && header_.empty() && options_.allow_header && !any_number) {
      header_ = split_fields(buffer_);
      header_line_ = line;
      return false;
    }
    const std::string_view field = field_text(bad);
    if (field.empty()) {
      bad_rows_.reject(line, "column " + std::to_string(bad + 1) + " is empty");
    } else {
      bad_rows_.reject(line, "column " + std::to_string(bad + 1) + " " + quote_for_message(field) + " is not a number");
    }
    return false;  // lenient: skipped
  }
  if (!options_.allow_non_finite) {
    for (std::size_t k = 0; k < row.values.size(); ++k) {
      if (!std::isfinite(row.values[k])) {
        // The text as written ("nan", "-inf"; "nan(chars)" can be long).
        bad_rows_.reject(line, "column " + std::to_string(k + 1) + " is " + quote_for_message(field_text(k)) +
                                   ", not a finite number");
        return false;
      }
    }
  }
  return true;
}

const NumberTableReader::BlockLine* NumberTableReader::advance() {
  while (block_ == nullptr || next_data_line_ == block_->data_lines.size()) {
    if (block_ != nullptr) {
      const Block* done = block_;
      block_ = nullptr;
      first_line_ += done->lines;
      line_ = first_line_;
      if (done->read_failed) {
        // After the block's lines, as the line reader reports it: at the
        // line being read when the input failed.
        input_failed_ = true;
        fail(first_line_ + 1, done->read_error);
      }
    }
    if (input_failed_) return nullptr;
    // The block of the current line is about to be recycled: its text is
    // kept for current_line_text() and field_text().
    materialize_line();
    block_ = blocks_->next();
    next_data_line_ = 0;
    if (block_ == nullptr) return nullptr;
    if (block_->failure) {
      const std::exception_ptr failure = block_->failure;
      block_ = nullptr;
      input_failed_ = true;
      std::rethrow_exception(failure);
    }
  }
  const BlockLine& d = block_->data_lines[next_data_line_++];
  line_ = first_line_ + d.line;
  current_text_ = std::string_view(block_->bytes.data() + d.text_begin, d.text_end - d.text_begin);
  buffer_ready_ = spans_ready_ = false;
  return &d;
}

bool NumberTableReader::next_line(ScannedLine& out) {
  const BlockLine* d = advance();
  if (d == nullptr) return false;
  out.line = line_;
  out.text = current_text_;
  out.fast = !d->slow;
  out.values = block_->values.data() + d->first_value;
  out.count = d->slow ? 0 : d->values;
  out.unterminated = block_->last_unterminated && d->line == block_->lines;
  return true;
}

bool NumberTableReader::next(NumberRow& row) {
  while (const BlockLine* d = advance()) {
    row.unterminated = block_->last_unterminated && d->line == block_->lines;
    if (!d->slow) {
      row.line = line_;
      const double* v = block_->values.data() + d->first_value;
      row.values.assign(v, v + d->values);
      seen_data_ = true;
      return true;
    }
    if (slow_line(current_text_, line_, row)) {
      seen_data_ = true;
      return true;
    }
  }
  return false;
}

}  // namespace data
}  // namespace rotkit
