#pragma once

#include <condition_variable>
#include <cstddef>
#include <mutex>
#include <stdexcept>
#include <vector>

namespace foeground {

// A blocking first-in first-out queue of at most `capacity` items between one producer thread
// and one consumer thread: the pipelined stages of `foeground run` (decode -> process -> write).
// The bound is the back-pressure: a producer that runs ahead waits instead of buffering the
// whole input in memory.
template <typename T>
class BoundedQueue {
 public:
  // capacity >= 1.
  explicit BoundedQueue(size_t capacity) : capacity_(capacity) {
    if (capacity_ < 1) throw std::invalid_argument("BoundedQueue capacity must be >= 1");
    slots_.resize(capacity_);
  }
  BoundedQueue(const BoundedQueue&) = delete;
  BoundedQueue& operator=(const BoundedQueue&) = delete;

  // Waits while the queue is full. Returns false, dropping `item`, once the queue is closed
  // (the consumer is gone or the producer said it is done).
  bool Push(T item) {
    std::unique_lock<std::mutex> lock(mutex_);
    not_full_.wait(lock, [&] { return closed_ || size_ < capacity_; });
    if (closed_) return false;
    slots_[(head_ + size_) % capacity_] = std::move(item);
    ++size_;
    not_empty_.notify_one();
    return true;
  }

  // Waits while the queue is empty and open. Returns false when it is closed and nothing is
  // left to take (after Close() the queued items are still delivered; after Cancel() not).
  bool Pop(T* item) {
    std::unique_lock<std::mutex> lock(mutex_);
    not_empty_.wait(lock, [&] { return closed_ || size_ > 0; });
    if (size_ == 0) return false;
    *item = std::move(slots_[head_]);
    head_ = (head_ + 1) % capacity_;
    --size_;
    not_full_.notify_one();
    return true;
  }

  // No more items: Push fails from now on, Pop drains what is queued and then fails.
  void Close() {
    std::lock_guard<std::mutex> lock(mutex_);
    closed_ = true;
    not_empty_.notify_all();
    not_full_.notify_all();
  }

  // Close() and drop what is queued: for stopping early (error, Ctrl-C).
  void Cancel() {
    std::lock_guard<std::mutex> lock(mutex_);
    closed_ = true;
    for (; size_ > 0; --size_, head_ = (head_ + 1) % capacity_) slots_[head_] = T();
    not_empty_.notify_all();
    not_full_.notify_all();
  }

  size_t capacity() const { return capacity_; }

 private:
  const size_t capacity_;
  std::mutex mutex_;
  std::condition_variable not_empty_, not_full_;
  // A ring of `capacity` slots, allocated once: items move through it without allocation.
  std::vector<T> slots_;
  size_t head_ = 0, size_ = 0;
  bool closed_ = false;
};

}  // namespace foeground
