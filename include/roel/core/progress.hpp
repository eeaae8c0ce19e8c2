#pragma once
/// Progress of a long command: on a terminal one line redrawn in place (iteration, a status,
/// ETA); otherwise plain lines, one per update, so logs stay readable.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <string>

namespace roel {

class Progress {
 public:
  /// `total` units of work (iterations), `already_done` of them complete before this process
  /// started (a resumed run); `stream` defaults to stderr.
  explicit Progress(int total, int already_done = 0, std::FILE* stream = stderr)
      : total_(total),
        start_done_(already_done),
        stream_(stream),
        terminal_(::isatty(::fileno(stream)) != 0),
        start_(std::chrono::steady_clock::now()) {}

  /// Reports that `done` units are complete, with a short status text.
  void update(int done, const std::string& status) {
    const double elapsed = seconds_since_start();
    std::string eta = "?";
    if (done >= total_) {
      eta = "done";
    } else if (done > start_done_) {
      const double per_unit = elapsed / (done - start_done_);
      eta = format_duration(per_unit * (total_ - done));
    }
    if (terminal_) {
      std::fprintf(stream_, "\r\033[K[%d/%d] %s | %s elapsed, ETA %s", done, total_, status.c_str(),
                   format_duration(elapsed).c_str(), eta.c_str());
      if (done >= total_) std::fputc('\n', stream_);
    } else {
      std::fprintf(stream_, "[%d/%d] %s | %s elapsed, ETA %s\n", done, total_, status.c_str(),
                   format_duration(elapsed).c_str(), eta.c_str());
    }
    std::fflush(stream_);
  }

  double seconds_since_start() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

  static std::string format_duration(double seconds) {
    char buffer[32];
    const long s = static_cast<long>(seconds + 0.5);
    if (s >= 3600)
      std::snprintf(buffer, sizeof buffer, "%ldh%02ldm", s / 3600, (s % 3600) / 60);
    else if (s >= 60)
      std::snprintf(buffer, sizeof buffer, "%ldm%02lds", s / 60, s % 60);
    else
      std::snprintf(buffer, sizeof buffer, "%.1fs", seconds);
    return buffer;
  }

 private:
  int total_;
  int start_done_;
  std::FILE* stream_;
  bool terminal_;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace roel
