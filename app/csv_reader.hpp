// Streaming reader for glint trace CSV files (the TRACE.csv of `glint detect`).
//
// Format (docs: DESIGN.md "app/: the glint command", README.md):
//   - the first line that is neither a comment nor blank is the header; it
//     names the columns. `adc` is required; `driven` is optional (1 if
//     absent); every other column is ignored (its text is not parsed);
//   - lines whose first character is '#' are comments, blank lines are
//     skipped anywhere, "\r\n" line endings and a UTF-8 BOM are tolerated;
//   - every data line has exactly as many fields as the header;
//   - `adc` is a decimal integer in 0 .. 2^adc_bits - 1, `driven` is 0 or 1;
//     spaces or tabs around a field are allowed.
//
// Memory is bounded by the longest line, not by the file length: the file is
// read through one fixed buffer (grown only for a line longer than it), and
// numbers are parsed by hand, without iostreams or locale.
#pragma once

#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace glint::app {

struct TraceSample {
  uint16_t adc;
  bool driven;
};

// Bad input. what() is "<path>:<line>: <message>" (or "<path>: <message>"
// when no line applies, e.g. the file cannot be opened).
class CsvError : public std::runtime_error {
 public:
  CsvError(const std::string& path, std::size_t line, const std::string& message);
  std::size_t line() const { return line_; }      // 1-based physical line; 0 = none
  const std::string& message() const { return message_; }

 private:
  std::size_t line_;
  std::string message_;
};

class CsvTraceReader {
 public:
  static constexpr std::size_t kDefaultBufferSize = std::size_t{1} << 20;

  // Opens the file and reads up to and including the header row.
  // Throws CsvError on a missing/unreadable file, an empty file, a file with
  // no header, or a header without an `adc` column.
  CsvTraceReader(const std::string& path, unsigned adc_bits,
                 std::size_t buffer_size = kDefaultBufferSize);
  ~CsvTraceReader();
  CsvTraceReader(const CsvTraceReader&) = delete;
  CsvTraceReader& operator=(const CsvTraceReader&) = delete;

  // Reads the next data sample. Returns false at end of file. Throws
  // CsvError on a malformed line.
  bool next(TraceSample& out);

  // Reads up to `max` samples into `out`; returns how many (0 = end of file).
  std::size_t next_batch(TraceSample* out, std::size_t max);

  const std::vector<std::string>& columns() const { return columns_; }
  bool has_driven_column() const { return driven_col_ >= 0; }
  std::size_t samples_read() const { return samples_; }
  std::size_t line() const { return line_; }  // physical line of the last line read
  const std::string& path() const { return path_; }

 private:
  // Sets [b, e) to the next physical line without its terminator.
  // Returns false at end of file.
  bool next_line(const char*& b, const char*& e);
  bool refill();
  // Bytes of buf_ beyond the data: the '\n' sentinel and 8 bytes that the
  // word-at-a-time field scan may read past it.
  static constexpr std::size_t kSlack = 1 + 8;
  enum class Fast { Ok, NeedMore, Slow };
  Fast parse_fast(TraceSample& out);
  bool parse_slow(TraceSample& out);  // false at end of file; throws on bad input
  void parse_header(const char* b, const char* e);
  [[noreturn]] void fail(const std::string& message) const;
  [[noreturn]] void fail_field(const char* b, const char* e, const char* column,
                               const std::string& what) const;

  std::string path_;
  int fd_ = -1;
  unsigned adc_max_;
  unsigned adc_bits_;
  std::vector<char> buf_;  // data, then one sentinel '\n' at buf_[end_]
  std::size_t pos_ = 0;    // start of unconsumed data in buf_
  std::size_t end_ = 0;    // end of valid data in buf_
  bool eof_ = false;
  std::size_t line_ = 0;
  std::size_t samples_ = 0;
  std::vector<std::string> columns_;
  std::size_t header_line_ = 0;
  int adc_col_ = -1;
  int driven_col_ = -1;
  int ncols_ = 0;
};

// A CsvTraceReader that parses on a background thread while the caller
// consumes, through a fixed ring of chunks (memory stays bounded). Samples
// arrive in file order. When the parser meets a bad line, next_chunk() hands
// out the chunks completed before it (the partial chunk is dropped) and then
// rethrows the CsvError.
class ThreadedTraceReader {
 public:
  static constexpr std::size_t kChunk = 16384;  // samples per chunk
  static constexpr std::size_t kChunks = 4;     // chunks in the ring

  // Opens the file and reads the header on the calling thread (so open and
  // header errors throw here), then starts the parser thread.
  ThreadedTraceReader(const std::string& path, unsigned adc_bits);
  ~ThreadedTraceReader();  // stops and joins the parser thread
  ThreadedTraceReader(const ThreadedTraceReader&) = delete;
  ThreadedTraceReader& operator=(const ThreadedTraceReader&) = delete;

  // Points `data` at the next chunk of samples and returns its size; 0 at
  // end of file. The chunk stays valid until the next call. Throws the
  // reader's CsvError when parsing reaches a bad line.
  std::size_t next_chunk(const TraceSample*& data);

  // Physical line of the last line read (valid once next_chunk() returned 0).
  std::size_t line() const;

 private:
  struct Chunk {
    std::vector<TraceSample> samples;
    std::size_t n = 0;
  };
  void produce();

  CsvTraceReader reader_;
  Chunk ring_[kChunks];
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::size_t produced_ = 0;  // chunks filled (monotone); guarded by mu_
  std::size_t consumed_ = 0;  // chunks handed back; guarded by mu_
  bool done_ = false;         // producer finished (eof or error); guarded by mu_
  bool stop_ = false;         // consumer gave up; guarded by mu_
  std::exception_ptr error_;  // guarded by mu_
  std::size_t end_line_ = 0;  // guarded by mu_
  bool holding_ = false;      // consumer holds chunk consumed_ % kChunks
  std::thread thread_;
};

}  // namespace glint::app
