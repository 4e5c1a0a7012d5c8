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

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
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
  void parse_header(const char* b, const char* e);
  [[noreturn]] void fail(const std::string& message) const;
  [[noreturn]] void fail_field(const char* b, const char* e, const char* column,
                               const std::string& what) const;

  std::string path_;
  int fd_ = -1;
  unsigned adc_max_;
  unsigned adc_bits_;
  std::vector<char> buf_;
  std::size_t pos_ = 0;   // start of unconsumed data in buf_
  std::size_t end_ = 0;   // end of valid data in buf_
  bool eof_ = false;
  std::size_t line_ = 0;
  std::size_t samples_ = 0;
  std::vector<std::string> columns_;
  std::size_t header_line_ = 0;
  int adc_col_ = -1;
  int driven_col_ = -1;
  int ncols_ = 0;
};

}  // namespace glint::app
