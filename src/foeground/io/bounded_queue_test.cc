#include "foeground/io/bounded_queue.h"

#include <atomic>
#include <chrono>
#include <memory>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

namespace foeground {
namespace {

TEST(BoundedQueue, DeliversInOrderAcrossThreads) {
  BoundedQueue<std::unique_ptr<int>> queue(2);
  std::thread producer([&] {
    for (int i = 0; i < 1000; ++i) ASSERT_TRUE(queue.Push(std::make_unique<int>(i)));
    queue.Close();
  });
  std::unique_ptr<int> item;
  int expected = 0;
  while (queue.Pop(&item)) EXPECT_EQ(*item, expected++);
  producer.join();
  EXPECT_EQ(expected, 1000);
}

// Back-pressure: a producer ahead of its consumer waits at `capacity` items.
TEST(BoundedQueue, ProducerWaitsWhenFull) {
  BoundedQueue<int> queue(3);
  std::atomic<int> pushed{0};
  std::thread producer([&] {
    for (int i = 0; i < 10; ++i) {
      if (!queue.Push(i)) return;
      ++pushed;
    }
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_EQ(pushed.load(), 3);
  int item = -1;
  ASSERT_TRUE(queue.Pop(&item));
  EXPECT_EQ(item, 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_EQ(pushed.load(), 4);
  queue.Cancel();  // wakes the waiting producer, whose Push fails
  producer.join();
  EXPECT_EQ(pushed.load(), 4);
  EXPECT_FALSE(queue.Pop(&item));  // cancelled: what was queued is dropped
}

TEST(BoundedQueue, CloseDrainsThenEnds) {
  BoundedQueue<int> queue(4);
  ASSERT_TRUE(queue.Push(1));
  ASSERT_TRUE(queue.Push(2));
  queue.Close();
  EXPECT_FALSE(queue.Push(3));
  int item = 0;
  ASSERT_TRUE(queue.Pop(&item));
  EXPECT_EQ(item, 1);
  ASSERT_TRUE(queue.Pop(&item));
  EXPECT_EQ(item, 2);
  EXPECT_FALSE(queue.Pop(&item));
}

TEST(BoundedQueue, CancelWakesAWaitingConsumer) {
  BoundedQueue<int> queue(1);
  std::thread consumer([&] {
    int item = 0;
    EXPECT_FALSE(queue.Pop(&item));
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  queue.Cancel();
  consumer.join();
}

TEST(BoundedQueue, RefusesZeroCapacity) {
  EXPECT_THROW(BoundedQueue<int>(0), std::invalid_argument);
}

}  // namespace
}  // namespace foeground
