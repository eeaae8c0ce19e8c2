#pragma once
/// Whole-file reads and crash-safe writes.
///
/// `write_file_atomically` never leaves a half-written file under the final name: it writes a
/// temporary file in the same directory, fsyncs it, renames it over the target and fsyncs the
/// directory, so after a crash the path holds either the old or the new contents.
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <string>
#include <string_view>

#include "roel/core/error.hpp"

namespace roel::io {

/// The whole file. POSIX reads rather than a stream: libstdc++'s filebuf reports a failed read
/// (EIO from a damaged disk, EISDIR) as std::ios_base::failure without the path, from inside the
/// iterator, while every reader of roel promises a roel::Error naming the file.
inline std::string read_file(const std::filesystem::path& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw Error(path.string() + ": cannot open for reading: " + std::strerror(errno));
  auto fail = [&](const std::string& what) {
    const int saved = errno;
    ::close(fd);
    return Error(path.string() + ": " + what + ": " + std::strerror(saved));
  };
  struct stat info {};
  if (::fstat(fd, &info) != 0) throw fail("cannot stat");
  if (S_ISDIR(info.st_mode)) {
    errno = EISDIR;
    throw fail("cannot read");
  }
  std::string bytes;
  // st_size is a hint only (0 for /proc files, stale if the file grows): read until EOF.
  bytes.resize(S_ISREG(info.st_mode) && info.st_size > 0 ? static_cast<std::size_t>(info.st_size) + 1 : 4096);
  std::size_t filled = 0;
  for (;;) {
    if (filled == bytes.size()) bytes.resize(2 * bytes.size());
    const ssize_t n = ::read(fd, bytes.data() + filled, bytes.size() - filled);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw fail("read failed");
    }
    if (n == 0) break;
    filled += static_cast<std::size_t>(n);
  }
  ::close(fd);
  bytes.resize(filled);
  return bytes;
}

inline void write_file_atomically(const std::filesystem::path& path, std::string_view bytes) {
  const std::filesystem::path directory = path.has_parent_path() ? path.parent_path() : std::filesystem::path(".");
  // Built by appends: GCC 12 warns falsely (-Wrestrict) on chained string operator+.
  std::string name(".");
  name.append(path.filename().string()).append(".tmp.XXXXXX");
  std::string temporary = (directory / name).string();
  const int fd = ::mkstemp(temporary.data());
  if (fd < 0) throw Error(path.string() + ": cannot create a temporary file: " + std::strerror(errno));
  auto fail = [&](const char* what) {
    const std::string reason = std::strerror(errno);
    ::close(fd);
    ::unlink(temporary.c_str());
    throw Error(path.string() + ": " + what + ": " + reason);
  };
  std::size_t written = 0;
  while (written < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + written, bytes.size() - written);
    if (n < 0) {
      if (errno == EINTR) continue;
      fail("write failed");
    }
    written += static_cast<std::size_t>(n);
  }
  if (::fchmod(fd, 0644) != 0) fail("chmod failed");
  if (::fsync(fd) != 0) fail("fsync failed");
  if (::close(fd) != 0) {
    ::unlink(temporary.c_str());
    throw Error(path.string() + ": close failed: " + std::strerror(errno));
  }
  if (::rename(temporary.c_str(), path.c_str()) != 0) {
    const std::string reason = std::strerror(errno);
    ::unlink(temporary.c_str());
    throw Error(path.string() + ": rename failed: " + reason);
  }
  const int dir_fd = ::open(directory.c_str(), O_RDONLY | O_DIRECTORY);
  if (dir_fd >= 0) {
    ::fsync(dir_fd);
    ::close(dir_fd);
  }
}

}  // namespace roel::io
