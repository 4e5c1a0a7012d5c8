// An output file that appears under its final name only when complete.
//
// The data goes to a temporary file created next to the target (same
// directory, so rename(2) is atomic): "<dir>/.<name>.tmp-XXXXXX". commit()
// flushes, closes and renames it over the target; if the object is
// destroyed without commit() (an error, an exception), the temporary file is
// removed and the target is left untouched.
#pragma once

#include <cstddef>
#include <cstring>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace glint::app {

class FileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class AtomicFile {
 public:
  // Creates the temporary file. Throws FileError if the directory is not
  // writable.
  explicit AtomicFile(std::string path, std::size_t buffer_size = std::size_t{1} << 16);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  void write(const char* data, std::size_t n) {
    if (n > buf_.size() - used_) {
      flush();
      if (n > buf_.size()) {
        write_fd(data, n);
        return;
      }
    }
    std::memcpy(buf_.data() + used_, data, n);
    used_ += n;
  }
  void write(std::string_view s) { write(s.data(), s.size()); }
  void put(char c) {
    if (used_ == buf_.size()) flush();
    buf_[used_++] = c;
  }

  // Writes the temporary file out, closes it and renames it to path().
  // Throws FileError on failure (the temporary file is then removed).
  void commit();
  // Removes the temporary file (idempotent; also done by the destructor).
  void discard() noexcept;

  const std::string& path() const { return path_; }
  const std::string& temp_path() const { return tmp_; }
  bool committed() const { return committed_; }

 private:
  void flush();
  void write_fd(const char* data, std::size_t n);

  std::string path_;
  std::string tmp_;
  int fd_ = -1;
  bool committed_ = false;
  std::vector<char> buf_;
  std::size_t used_ = 0;
};

}  // namespace glint::app
