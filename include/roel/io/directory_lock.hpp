#pragma once
/// One writer per run directory.
///
/// Two processes writing one run (a second `roel train --resume` while the first still runs)
/// would interleave metrics lines and race on checkpoints. A `DirectoryLock` holds an exclusive
/// advisory lock, flock(2), on `<dir>/.lock` for as long as it lives; a second writer is refused
/// at once with an Error naming the holder's pid, before it changes anything. The kernel drops
/// the lock when its process ends, however it ends, so a kill -9 never leaves a stale lock.
#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>
#include <utility>

#include "roel/core/error.hpp"

namespace roel::io {

class DirectoryLock {
 public:
  /// Locks `dir` (created if missing) or throws: another process holds it, or the directory
  /// cannot be written.
  explicit DirectoryLock(const std::filesystem::path& dir) {
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) throw Error(dir.string() + ": cannot create the run directory: " + ec.message());
    dir_ = std::filesystem::weakly_canonical(dir, ec);
    if (ec) dir_ = dir;
    const auto path = (dir / ".lock").string();
    fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0)
      throw Error(dir.string() + ": cannot write here (" + path + ": " + std::strerror(errno) +
                  "); choose a writable run directory");
    if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      const int error = errno;
      const std::string holder = read_holder();
      ::close(fd_);
      fd_ = -1;
      if (error == EWOULDBLOCK)
        throw Error(dir.string() + ": another process" + (holder.empty() ? "" : " (pid " + holder + ")") +
                    " is writing this run; wait for it to end, or choose another run directory");
      throw Error(path + ": cannot lock: " + std::strerror(error));
    }
    // Ours now: say who holds it, for the message a second writer prints.
    const std::string pid = std::to_string(::getpid()) + "\n";
    if (::ftruncate(fd_, 0) != 0 || ::pwrite(fd_, pid.data(), pid.size(), 0) != static_cast<ssize_t>(pid.size())) {
      // The lock holds without the pid; only the message gets poorer.
    }
  }
  DirectoryLock(const DirectoryLock&) = delete;
  DirectoryLock& operator=(const DirectoryLock&) = delete;
  DirectoryLock(DirectoryLock&& other) noexcept : dir_(std::move(other.dir_)), fd_(std::exchange(other.fd_, -1)) {}
  DirectoryLock& operator=(DirectoryLock&& other) noexcept {
    if (this != &other) {
      release();
      dir_ = std::move(other.dir_);
      fd_ = std::exchange(other.fd_, -1);
    }
    return *this;
  }
  ~DirectoryLock() { release(); }

  /// The locked directory, canonical.
  const std::filesystem::path& directory() const noexcept { return dir_; }
  /// Whether this lock is on `dir` (however it is spelled).
  bool holds(const std::filesystem::path& dir) const {
    std::error_code ec;
    const auto canonical = std::filesystem::weakly_canonical(dir, ec);
    return !ec && canonical == dir_;
  }

 private:
  std::string read_holder() const {
    char buffer[32] = {};
    const ssize_t n = ::pread(fd_, buffer, sizeof buffer - 1, 0);
    std::string s = n > 0 ? std::string(buffer, static_cast<std::size_t>(n)) : std::string();
    while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
    return s;
  }
  void release() noexcept {
    if (fd_ >= 0) ::close(fd_);  // closing the descriptor drops the flock
    fd_ = -1;
  }

  std::filesystem::path dir_;
  int fd_ = -1;
};

/// Holds `lock` on `dir` for one writing call (a run's `run()`) and drops it when the call
/// returns or throws, so the same process can open the run again afterwards (resume it, read
/// it). A lock already held on `dir` (taken when the run was opened) is kept for the call.
class WritingScope {
 public:
  WritingScope(std::shared_ptr<DirectoryLock>& lock, const std::filesystem::path& dir) : lock_(lock) {
    if (!lock_ || !lock_->holds(dir)) lock_ = std::make_shared<DirectoryLock>(dir);
  }
  WritingScope(const WritingScope&) = delete;
  WritingScope& operator=(const WritingScope&) = delete;
  ~WritingScope() { lock_.reset(); }

 private:
  std::shared_ptr<DirectoryLock>& lock_;
};

}  // namespace roel::io
