#pragma once

#include <chrono>

namespace foeground {

// Wall time on the monotonic clock, for per-stage timings (steady_clock: never jumps with NTP).
// Reading it costs tens of nanoseconds, cheap enough to time every stage of every frame.
class Stopwatch {
 public:
  Stopwatch() : start_(std::chrono::steady_clock::now()) {}

  // Milliseconds since construction or the previous Lap(); restarts the count, so consecutive
  // stages are timed back to back without gaps.
  double LapMs() {
    const std::chrono::steady_clock::time_point now = std::chrono::steady_clock::now();
    const double ms = std::chrono::duration<double, std::milli>(now - start_).count();
    start_ = now;
    return ms;
  }

  // Milliseconds since construction or the previous Lap(), without restarting.
  double ElapsedMs() const {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start_)
        .count();
  }

 private:
  std::chrono::steady_clock::time_point start_;
};

}  // namespace foeground
