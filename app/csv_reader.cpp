#include "csv_reader.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace glint::app {

namespace {

std::string where(const std::string& path, std::size_t line) {
  return line ? path + ":" + std::to_string(line) : path;
}

inline bool is_blank(char c) { return c == ' ' || c == '\t'; }

inline void trim(const char*& b, const char*& e) {
  while (b < e && is_blank(*b)) ++b;
  while (e > b && is_blank(e[-1])) --e;
}

// Returns the first ',' or '\n' at or after p. Reads 8 bytes at a time, so
// it needs a '\n' no later than the buffer's sentinel and 8 readable bytes
// after that (CsvTraceReader::kSlack).
inline const char* skip_field(const char* p) {
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
  constexpr uint64_t kOnes = 0x0101010101010101ull;
  constexpr uint64_t kHigh = 0x8080808080808080ull;
  for (;;) {
    uint64_t x;
    std::memcpy(&x, p, 8);
    const uint64_t a = x ^ (kOnes * ','), b = x ^ (kOnes * '\n');
    // Lowest flagged byte = first zero byte of a or b (borrows only go up).
    const uint64_t m = (((a - kOnes) & ~a) | ((b - kOnes) & ~b)) & kHigh;
    if (m) return p + (__builtin_ctzll(m) >> 3);
    p += 8;
  }
#else
  while (*p != ',' && *p != '\n') ++p;
  return p;
#endif
}

// The offending text, shortened and made printable, for an error message.
std::string shown(const char* b, const char* e) {
  constexpr std::size_t kMax = 32;
  std::string s;
  for (const char* p = b; p < e && s.size() < kMax; ++p) {
    const auto c = static_cast<unsigned char>(*p);
    s.push_back(c >= 0x20 && c < 0x7f ? static_cast<char>(c) : '?');
  }
  if (static_cast<std::size_t>(e - b) > kMax) s += "...";
  return s;
}

}  // namespace

CsvError::CsvError(const std::string& path, std::size_t line, const std::string& message)
    : std::runtime_error(where(path, line) + ": " + message), line_(line), message_(message) {}

CsvTraceReader::CsvTraceReader(const std::string& path, unsigned adc_bits,
                               std::size_t buffer_size)
    : path_(path), adc_max_((1u << adc_bits) - 1u), adc_bits_(adc_bits),
      buf_((buffer_size < 64 ? 64 : buffer_size) + kSlack) {
  buf_[0] = '\n';  // sentinel: buf_[end_] is always '\n' (see parse_fast)
  if (adc_bits < 1 || adc_bits > 16) throw CsvError(path_, 0, "unsupported ADC resolution");
  fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd_ < 0) throw CsvError(path_, 0, std::string("cannot open: ") + std::strerror(errno));
  try {
    const char* b;
    const char* e;
    bool any_line = false;
    while (next_line(b, e)) {
      any_line = true;
      if (b < e && *b == '#') continue;
      const char* tb = b;
      const char* te = e;
      trim(tb, te);
      if (tb == te) continue;
      parse_header(b, e);
      return;
    }
    if (!any_line)
      throw CsvError(path_, 1, "file is empty, expected a header row naming the columns (e.g. 'adc')");
    fail("no header row (only comments or blank lines)");
  } catch (...) {
    ::close(fd_);
    fd_ = -1;
    throw;
  }
}

CsvTraceReader::~CsvTraceReader() {
  if (fd_ >= 0) ::close(fd_);
}

void CsvTraceReader::fail(const std::string& message) const {
  throw CsvError(path_, line_, message);
}

void CsvTraceReader::fail_field(const char* b, const char* e, const char* column,
                                const std::string& what) const {
  fail("'" + shown(b, e) + "' in column " + column + " " + what);
}

bool CsvTraceReader::refill() {
  if (eof_) return false;
  if (pos_ > 0) {
    std::memmove(buf_.data(), buf_.data() + pos_, end_ - pos_);
    end_ -= pos_;
    pos_ = 0;
  }
  if (end_ + kSlack == buf_.size()) buf_.resize(buf_.size() * 2);  // a line longer than the buffer
  for (;;) {
    const ssize_t n = ::read(fd_, buf_.data() + end_, buf_.size() - kSlack - end_);
    if (n > 0) {
      end_ += static_cast<std::size_t>(n);
      buf_[end_] = '\n';
      return true;
    }
    if (n == 0) {
      eof_ = true;
      return false;
    }
    if (errno == EINTR) continue;
    throw CsvError(path_, line_ ? line_ + 1 : 0,
                   std::string("read error: ") + std::strerror(errno));
  }
}

bool CsvTraceReader::next_line(const char*& b, const char*& e) {
  std::size_t scanned = pos_;  // bytes before this offset hold no '\n'
  for (;;) {
    const char* base = buf_.data();
    const void* nl = scanned < end_ ? std::memchr(base + scanned, '\n', end_ - scanned) : nullptr;
    if (nl) {
      b = base + pos_;
      e = static_cast<const char*>(nl);
      pos_ = static_cast<std::size_t>(e - base) + 1;
      break;
    }
    const std::size_t scanned_rel = end_ - pos_;
    if (!refill()) {
      if (pos_ == end_) return false;
      b = buf_.data() + pos_;  // last line without a terminator
      e = buf_.data() + end_;
      pos_ = end_;
      break;
    }
    scanned = pos_ + scanned_rel;
  }
  if (e > b && e[-1] == '\r') --e;
  ++line_;
  return true;
}

void CsvTraceReader::parse_header(const char* b, const char* e) {
  header_line_ = line_;
  if (line_ == 1 && e - b >= 3 && std::memcmp(b, "\xEF\xBB\xBF", 3) == 0) b += 3;  // UTF-8 BOM
  for (;;) {
    const char* comma = static_cast<const char*>(std::memchr(b, ',', static_cast<std::size_t>(e - b)));
    const char* fe = comma ? comma : e;
    const char* nb = b;
    const char* ne = fe;
    trim(nb, ne);
    if (ne - nb >= 2 && *nb == '"' && ne[-1] == '"') {
      ++nb;
      --ne;
    }
    std::string name(nb, ne);
    const int idx = static_cast<int>(columns_.size());
    if (name == "adc") {
      if (adc_col_ >= 0) fail("header names the column 'adc' twice");
      adc_col_ = idx;
    } else if (name == "driven") {
      if (driven_col_ >= 0) fail("header names the column 'driven' twice");
      driven_col_ = idx;
    }
    columns_.push_back(std::move(name));
    if (!comma) break;
    b = comma + 1;
  }
  ncols_ = static_cast<int>(columns_.size());
  if (adc_col_ < 0) {
    std::string list;
    for (const auto& c : columns_) list += (list.empty() ? "" : ",") + c;
    fail("header has no 'adc' column (columns: " + shown(list.data(), list.data() + list.size()) + ")");
  }
}

bool CsvTraceReader::next(TraceSample& out) { return next_batch(&out, 1) == 1; }

// The common case, in one pass over the bytes: a complete line (ending in
// '\n' before the sentinel at buf_[end_]) of unpadded fields with a plain
// decimal adc and a 0/1 driven. Anything else -- a comment, a blank line,
// spaces, an error, the last line of a file without '\n' -- is Slow and goes
// through parse_slow(), which knows every rule and words the errors.
CsvTraceReader::Fast CsvTraceReader::parse_fast(TraceSample& out) {
  const char* const base = buf_.data();
  const char* const end = base + end_;  // *end == '\n'
  const char* p = base + pos_;
  if (p == end) return Fast::NeedMore;
  TraceSample s{0, true};
  int field = 0;
  for (;;) {
    if (field == adc_col_) {
      const char* q = p;
      unsigned v = 0;
      for (unsigned d; (d = static_cast<unsigned char>(*p) - unsigned{'0'}) <= 9; ++p) v = v * 10 + d;
      if (p == q || p - q > 5 || v > adc_max_) return p == end ? Fast::NeedMore : Fast::Slow;
      s.adc = static_cast<uint16_t>(v);
    } else if (field == driven_col_) {
      const char c = *p;
      if (c != '0' && c != '1') return p == end ? Fast::NeedMore : Fast::Slow;
      s.driven = c == '1';
      ++p;
    } else {
      p = skip_field(p);
    }
    char c = *p;
    if (c == ',') {
      ++field;
      ++p;
      continue;
    }
    if (c == '\r') c = *++p;
    if (c != '\n') return Fast::Slow;
    if (p == end) return Fast::NeedMore;
    break;
  }
  if (field + 1 != ncols_) return Fast::Slow;
  out = s;
  pos_ = static_cast<std::size_t>(p + 1 - base);
  ++line_;
  return Fast::Ok;
}

bool CsvTraceReader::parse_slow(TraceSample& out) {
  const char* b;
  const char* e;
  while (next_line(b, e)) {
    if (b < e && *b == '#') continue;
    {
      const char* tb = b;
      const char* te = e;
      trim(tb, te);
      if (tb == te) continue;
    }
    TraceSample s{0, true};
    int field = 0;
    const char* p = b;
    for (;;) {
      const char* comma = static_cast<const char*>(std::memchr(p, ',', static_cast<std::size_t>(e - p)));
      const char* fe = comma ? comma : e;
      if (field == adc_col_ || field == driven_col_) {
        const char* vb = p;
        const char* ve = fe;
        trim(vb, ve);
        const bool is_adc = field == adc_col_;
        const char* col = is_adc ? "adc" : "driven";
        // Decimal; at most 9 significant digits are accumulated (no overflow).
        const char* q = vb;
        const bool neg = q < ve && *q == '-';
        if (neg || (q < ve && *q == '+')) ++q;
        if (q == ve) fail_field(vb, ve, col, vb == ve ? "is empty" : "is not an integer");
        uint32_t v = 0;
        int digits = 0;
        for (; q < ve; ++q) {
          const unsigned d = static_cast<unsigned char>(*q) - static_cast<unsigned>('0');
          if (d > 9) fail_field(vb, ve, col, "is not an integer");
          if (digits < 9) v = v * 10 + d;
          if (v != 0 || digits > 0) ++digits;  // leading zeros do not count
        }
        if (is_adc) {
          if (neg ? v != 0 : (digits > 9 || v > adc_max_))
            fail_field(vb, ve, col,
                       "is out of range 0.." + std::to_string(adc_max_) + " (" +
                           std::to_string(adc_bits_) + "-bit ADC)");
          s.adc = static_cast<uint16_t>(v);
        } else {
          if ((neg && v != 0) || digits > 1 || v > 1) fail_field(vb, ve, col, "is not 0 or 1");
          s.driven = v != 0;
        }
      }
      ++field;
      if (!comma) break;
      p = comma + 1;
    }
    if (field != ncols_)
      fail(std::to_string(field) + (field == 1 ? " field" : " fields") + ", expected " +
           std::to_string(ncols_) + " (header at line " + std::to_string(header_line_) + ")");
    out = s;
    return true;
  }
  return false;
}

std::size_t CsvTraceReader::next_batch(TraceSample* out, std::size_t max) {
  std::size_t got = 0;
  while (got < max) {
    const Fast r = parse_fast(out[got]);
    if (r == Fast::Ok) {
      ++got;
      continue;
    }
    if (r == Fast::NeedMore && refill()) continue;  // then retry the line from its start
    if (!parse_slow(out[got])) break;               // end of file
    ++got;
  }
  samples_ += got;
  return got;
}

ThreadedTraceReader::ThreadedTraceReader(const std::string& path, unsigned adc_bits)
    : reader_(path, adc_bits) {
  for (auto& c : ring_) c.samples.resize(kChunk);
  thread_ = std::thread([this] { produce(); });
}

ThreadedTraceReader::~ThreadedTraceReader() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  cv_.notify_all();
  thread_.join();
}

void ThreadedTraceReader::produce() {
  std::exception_ptr error;
  for (;;) {
    std::size_t slot;
    {
      std::unique_lock<std::mutex> lock(mu_);
      cv_.wait(lock, [&] { return stop_ || produced_ - consumed_ < kChunks; });
      if (stop_) return;
      slot = produced_ % kChunks;
    }
    // The slot is ours: the consumer never touches chunks in [consumed_ + held, produced_].
    Chunk& c = ring_[slot];
    std::size_t n = 0;
    try {
      n = reader_.next_batch(c.samples.data(), kChunk);
    } catch (...) {
      error = std::current_exception();
    }
    c.n = n;
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (n) ++produced_;
      if (!n || error) {
        done_ = true;
        error_ = error;
        end_line_ = reader_.line();
      }
    }
    cv_.notify_all();
    if (!n || error) return;
  }
}

std::size_t ThreadedTraceReader::next_chunk(const TraceSample*& data) {
  std::unique_lock<std::mutex> lock(mu_);
  if (holding_) {
    ++consumed_;
    holding_ = false;
    cv_.notify_all();
  }
  cv_.wait(lock, [&] { return produced_ > consumed_ || done_; });
  if (produced_ > consumed_) {
    const Chunk& c = ring_[consumed_ % kChunks];
    holding_ = true;
    data = c.samples.data();
    return c.n;
  }
  if (error_) std::rethrow_exception(error_);
  return 0;
}

std::size_t ThreadedTraceReader::line() const {
  std::lock_guard<std::mutex> lock(mu_);
  return end_line_;
}

}  // namespace glint::app
