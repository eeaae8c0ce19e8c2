#pragma once
// A disk that fills up on demand, for the tests of what a full disk does to a run: this file
// replaces the program's write(2) (defined here, it takes precedence over libc's, which it
// calls as glibc's __write). While a DiskSpace is alive, writes to regular files share its
// byte budget the way a filling disk does: a write larger than what is left writes what fits
// and returns the short count, and every write after that fails with ENOSPC. Pipes, terminals
// and sockets (doctest's output) are never limited. Include it in one source file of a
// program only.
#include <sys/stat.h>
#include <sys/types.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstddef>

namespace roel::testing {

inline long long disk_space_left = -1;  ///< bytes; negative: no limit
inline long refused_writes = 0;         ///< writes that failed with ENOSPC

/// While alive, regular-file writes of this program have `bytes` left between them.
class DiskSpace {
 public:
  explicit DiskSpace(long long bytes) {
    disk_space_left = bytes;
    refused_writes = 0;
  }
  ~DiskSpace() { disk_space_left = -1; }
  DiskSpace(const DiskSpace&) = delete;
  DiskSpace& operator=(const DiskSpace&) = delete;
  long refused() const noexcept { return refused_writes; }
};

}  // namespace roel::testing

extern "C" ssize_t __write(int fd, const void* data, std::size_t size);

extern "C" ssize_t write(int fd, const void* data, std::size_t size) {
  long long& left = roel::testing::disk_space_left;
  struct stat st;
  if (left < 0 || size == 0 || ::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) return __write(fd, data, size);
  if (left == 0) {
    ++roel::testing::refused_writes;
    errno = ENOSPC;
    return -1;
  }
  const ssize_t written = __write(fd, data, std::min<std::size_t>(size, static_cast<std::size_t>(left)));
  if (written > 0) left -= written;
  return written;
}
