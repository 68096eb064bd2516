#pragma once

// For tests of write failures (header-only, not in the library). A full disk cannot be made
// without root (no tmpfs mount, no loop device), but a file-size limit can: with RLIMIT_FSIZE
// lowered, a write(2) past the limit fails with EFBIG ("File too large") exactly where a full
// disk fails with ENOSPC, through the same error paths. Unlike a full disk it is per file: a
// file that stays under the limit is still written. SIGXFSZ, which would kill the process at
// the first such write, is ignored meanwhile. Child processes (std::system, fork) inherit both.

#include <signal.h>
#include <sys/resource.h>

namespace foeground::test_limits {

class FileSizeLimit {
 public:
  explicit FileSizeLimit(rlim_t bytes) {
    old_handler_ = signal(SIGXFSZ, SIG_IGN);
    if (getrlimit(RLIMIT_FSIZE, &saved_) != 0) return;
    rlimit lowered = saved_;
    lowered.rlim_cur = bytes < saved_.rlim_max ? bytes : saved_.rlim_max;
    ok_ = setrlimit(RLIMIT_FSIZE, &lowered) == 0;
  }
  ~FileSizeLimit() {
    if (ok_) setrlimit(RLIMIT_FSIZE, &saved_);  // raising back to the saved soft limit is allowed
    signal(SIGXFSZ, old_handler_);
  }
  FileSizeLimit(const FileSizeLimit&) = delete;
  FileSizeLimit& operator=(const FileSizeLimit&) = delete;

  // False when the limit could not be set (then a test should skip, not pass).
  bool ok() const { return ok_; }

 private:
  rlimit saved_{};
  void (*old_handler_)(int) = SIG_DFL;
  bool ok_ = false;
};

}  // namespace foeground::test_limits
