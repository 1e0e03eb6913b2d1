#include "app/spsc_queue.hpp"

#include <gtest/gtest.h>

#include <thread>

namespace {

using tjc::app::SpscQueue;

TEST(SpscQueue, FifoOrderAndCapacity) {
  SpscQueue<int, 4> q;
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(q.push(i));
  EXPECT_FALSE(q.push(99)) << "a full queue must refuse, not overwrite";
  int v = -1;
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(q.pop(v));
    EXPECT_EQ(v, i);
  }
  EXPECT_FALSE(q.pop(v));
}

TEST(SpscQueue, IndicesWrapPastManyCycles) {
  SpscQueue<int, 2> q;
  int v = 0;
  for (int i = 0; i < 100000; ++i) {
    ASSERT_TRUE(q.push(i));
    ASSERT_TRUE(q.pop(v));
    ASSERT_EQ(v, i);
  }
}

// A producer thread and a consumer thread: every item arrives once, in order.
TEST(SpscQueue, ConcurrentProducerConsumerLoseNothing) {
  SpscQueue<uint32_t, 64> q;
  constexpr uint32_t kItems = 200000;
  std::thread producer([&] {
    for (uint32_t i = 0; i < kItems;) {
      if (q.push(i)) ++i;
    }
  });
  uint32_t expected = 0, v = 0;
  while (expected < kItems) {
    if (q.pop(v)) {
      ASSERT_EQ(v, expected);
      ++expected;
    }
  }
  producer.join();
  EXPECT_EQ(q.size(), 0u);
}

}  // namespace
