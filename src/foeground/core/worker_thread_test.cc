#include "foeground/core/worker_thread.h"

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <thread>

#include <gtest/gtest.h>

namespace foeground {
namespace {

TEST(WorkerThread, RunsTasksInOrderOffTheCallersThread) {
  WorkerThread worker;
  EXPECT_FALSE(worker.pending());
  worker.Wait();  // nothing posted: returns at once
  const std::thread::id caller = std::this_thread::get_id();
  std::thread::id ran_on;
  int value = 0;
  for (int k = 1; k <= 50; ++k) {
    worker.Post([&, k] {
      // Each task sees the previous one's write: one at a time, in order.
      EXPECT_EQ(value, k - 1);
      value = k;
      ran_on = std::this_thread::get_id();
    });
    if (k % 7 == 0) {
      EXPECT_TRUE(worker.pending());
      worker.Wait();
      EXPECT_FALSE(worker.pending());
      EXPECT_EQ(value, k);
    }
  }
  worker.Wait();
  EXPECT_EQ(value, 50);
  EXPECT_NE(ran_on, caller);
}

TEST(WorkerThread, WaitBlocksUntilTheTaskIsDoneAndRethrowsItsError) {
  WorkerThread worker;
  std::atomic<bool> done{false};
  worker.Post([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    done = true;
  });
  worker.Wait();
  EXPECT_TRUE(done.load());
  worker.Post([] { throw std::runtime_error("bad frame"); });
  EXPECT_THROW(worker.Wait(), std::runtime_error);
  worker.Wait();  // the error was delivered once
  // An error not waited for is dropped by the next Post; the worker keeps working.
  worker.Post([] { throw std::runtime_error("dropped"); });
  int value = 0;
  worker.Post([&] { value = 1; });
  EXPECT_NO_THROW(worker.Wait());
  EXPECT_EQ(value, 1);
}

TEST(WorkerThread, DestructorWaitsForTheRunningTask) {
  std::atomic<bool> done{false};
  {
    WorkerThread worker;
    worker.Post([&] {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      done = true;
    });
  }
  EXPECT_TRUE(done.load());
  WorkerThread never_used;  // no thread is started, destruction is immediate
}

}  // namespace
}  // namespace foeground
