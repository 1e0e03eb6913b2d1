#include "app/spsc_queue.hpp"

#include <gtest/gtest.h>

#include <thread>
#include <vector>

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

// consume_all takes what was queued when it started, in order, and frees the slots after it.
TEST(SpscQueue, ConsumeAllTakesTheQueuedItemsInOrderThenFreesTheirSlots) {
  SpscQueue<int, 4> q;
  int calls = 0;
  q.consume_all([&](const int&) { ++calls; });
  EXPECT_EQ(calls, 0) << "an empty queue calls nothing";
  for (int round = 0; round < 5; ++round) {  // the indices wrap across rounds
    for (int i = 0; i < 3; ++i) ASSERT_TRUE(q.push(10 * round + i));
    std::vector<int> got;
    q.consume_all([&](const int& v) {
      got.push_back(v);
      if (got.size() == 1) {
        EXPECT_TRUE(q.push(99)) << "the fourth slot is free";
        EXPECT_FALSE(q.push(98)) << "slots being consumed must not be reused";
      }
    });
    EXPECT_EQ(got, (std::vector<int>{10 * round, 10 * round + 1, 10 * round + 2}))
        << "items pushed meanwhile wait for the next call";
    ASSERT_EQ(q.size(), 1u);
    int v = 0;
    ASSERT_TRUE(q.pop(v));
    EXPECT_EQ(v, 99);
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
