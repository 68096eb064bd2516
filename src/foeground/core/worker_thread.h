#pragma once

#include <condition_variable>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>

namespace foeground {

// One long-lived thread that runs one task at a time, for overlapping a piece of work with the
// caller's (Pipeline's lookahead). Long-lived because a thread per task costs its creation and,
// with OpenCV's TBB pool, the new thread's registration with the pool at every task (measured:
// a thread per frame made paper mode slower than no overlap at all). The thread starts with the
// first task, so an object that never gets one costs nothing.
class WorkerThread {
 public:
  WorkerThread() = default;
  ~WorkerThread();  // waits for the running task (its exception is dropped), then joins
  WorkerThread(const WorkerThread&) = delete;
  WorkerThread& operator=(const WorkerThread&) = delete;

  // Runs `task` on the thread. Waits first for the task before it, whose exception is then
  // dropped: call Wait() to see it.
  void Post(std::function<void()> task);
  // Waits until the posted task, if any, has finished; rethrows its exception. Returns at once
  // when nothing was posted since the last Wait().
  void Wait();
  // Whether a task was posted and not yet waited for.
  bool pending() const;

 private:
  void Loop();

  mutable std::mutex mutex_;
  std::condition_variable changed_;
  std::function<void()> task_;  // the task to run; empty once the thread has taken it
  bool running_ = false;        // the thread is running a task
  bool pending_ = false;        // posted, not yet waited for
  bool stop_ = false;
  std::exception_ptr error_;
  std::thread thread_;
};

}  // namespace foeground
