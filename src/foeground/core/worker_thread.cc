#include "foeground/core/worker_thread.h"

#include <utility>

namespace foeground {

WorkerThread::~WorkerThread() {
  {
    std::unique_lock<std::mutex> lock(mutex_);
    changed_.wait(lock, [this] { return !task_ && !running_; });
    stop_ = true;
  }
  changed_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void WorkerThread::Post(std::function<void()> task) {
  {
    std::unique_lock<std::mutex> lock(mutex_);
    changed_.wait(lock, [this] { return !task_ && !running_; });
    task_ = std::move(task);
    pending_ = true;
    error_ = nullptr;
    if (!thread_.joinable()) thread_ = std::thread([this] { Loop(); });
  }
  changed_.notify_all();
}

void WorkerThread::Wait() {
  std::exception_ptr error;
  {
    std::unique_lock<std::mutex> lock(mutex_);
    changed_.wait(lock, [this] { return !task_ && !running_; });
    if (!pending_) return;
    pending_ = false;
    error = std::exchange(error_, nullptr);
  }
  if (error) std::rethrow_exception(error);
}

bool WorkerThread::pending() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return pending_;
}

void WorkerThread::Loop() {
  std::unique_lock<std::mutex> lock(mutex_);
  while (true) {
    changed_.wait(lock, [this] { return stop_ || static_cast<bool>(task_); });
    if (!task_) return;  // stop_, nothing left to run
    std::function<void()> task = std::move(task_);
    task_ = nullptr;
    running_ = true;
    lock.unlock();
    std::exception_ptr error;
    try {
      task();
    } catch (...) {
      error = std::current_exception();
    }
    lock.lock();
    running_ = false;
    error_ = error;
    changed_.notify_all();
  }
}

}  // namespace foeground
