#pragma once

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <optional>

namespace foeground::tools {

// A one-line progress bar on stderr, only when stderr is a terminal (never in logs or CI).
class Progress {
 public:
  explicit Progress(std::optional<int> total)
      : total_(total),
        enabled_(isatty(STDERR_FILENO) != 0),
        start_(std::chrono::steady_clock::now()) {}

  void Update(int done) {
    if (!enabled_) return;
    const auto now = std::chrono::steady_clock::now();
    if (now - last_ < std::chrono::milliseconds(100)) return;
    last_ = now;
    const double s = std::chrono::duration<double>(now - start_).count();
    const double rate = s > 0 ? done / s : 0.0;
    if (total_ && *total_ > 0) {
      const int width = 30;
      const int filled = std::min(width, done * width / *total_);
      std::fprintf(stderr, "\r[%.*s%*s] %d/%d frames  %.1f frames/s", filled,
                   "##############################", width - filled, "", done, *total_, rate);
    } else {
      std::fprintf(stderr, "\r%d frames  %.1f frames/s", done, rate);
    }
    std::fflush(stderr);
    shown_ = true;
  }

  void Done() {
    if (enabled_ && shown_) std::fprintf(stderr, "\n");
  }

 private:
  std::optional<int> total_;
  bool enabled_;
  bool shown_ = false;
  std::chrono::steady_clock::time_point start_, last_;
};

}  // namespace foeground::tools
