#include "atomic_file.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>

namespace glint::app {

namespace {

std::string errno_text() { return std::strerror(errno); }

mode_t default_file_mode() {
  const mode_t mask = ::umask(0);
  ::umask(mask);
  return static_cast<mode_t>(0666 & ~mask);
}

}  // namespace

AtomicFile::AtomicFile(std::string path, std::size_t buffer_size)
    : path_(std::move(path)), buf_(buffer_size ? buffer_size : 1) {
  const auto slash = path_.find_last_of('/');
  const std::string dir = slash == std::string::npos ? std::string() : path_.substr(0, slash + 1);
  const std::string name = slash == std::string::npos ? path_ : path_.substr(slash + 1);
  if (name.empty()) throw FileError(path_ + ": not a file name");
  std::string templ = dir + "." + name + ".tmp-XXXXXX";
  fd_ = ::mkstemp(templ.data());
  if (fd_ < 0) throw FileError(path_ + ": cannot create output file: " + errno_text());
  tmp_ = templ;
  // mkstemp creates 0600; give the result the permissions a plain open() would.
  (void)::fchmod(fd_, default_file_mode());
}

AtomicFile::~AtomicFile() { discard(); }

void AtomicFile::write_fd(const char* data, std::size_t n) {
  while (n > 0) {
    const ssize_t w = ::write(fd_, data, n);
    if (w < 0) {
      if (errno == EINTR) continue;
      throw FileError(path_ + ": write error: " + errno_text());
    }
    data += w;
    n -= static_cast<std::size_t>(w);
  }
}

void AtomicFile::flush() {
  if (fd_ < 0) throw FileError(path_ + ": write after commit");
  write_fd(buf_.data(), used_);
  used_ = 0;
}

void AtomicFile::commit() {
  if (committed_) return;
  try {
    flush();
    const int fd = fd_;
    fd_ = -1;
    if (::close(fd) != 0) throw FileError(path_ + ": write error: " + errno_text());
    if (std::rename(tmp_.c_str(), path_.c_str()) != 0)
      throw FileError(path_ + ": cannot write output file: " + errno_text());
  } catch (...) {
    discard();
    throw;
  }
  committed_ = true;
  tmp_.clear();
}

void AtomicFile::discard() noexcept {
  if (fd_ >= 0) {
    ::close(fd_);
    fd_ = -1;
  }
  if (!committed_ && !tmp_.empty()) {
    ::unlink(tmp_.c_str());
    tmp_.clear();
  }
}

}  // namespace glint::app
