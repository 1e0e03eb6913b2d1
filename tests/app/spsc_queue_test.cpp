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

// consume_while takes items in order until the predicate refuses one; that one and the rest stay
// queued, in order, and only the slots taken are freed.
TEST(SpscQueue, ConsumeWhileStopsAtTheFirstRefusedItemAndKeepsIt) {
  SpscQueue<int, 4> q;
  EXPECT_FALSE(q.consume_while([](const int&) { return true; })) << "empty: nothing stopped it";
  for (int round = 0; round < 5; ++round) {  // the indices wrap across rounds
    for (int v : {1, 2, -3, 4}) ASSERT_TRUE(q.push(v));
    std::vector<int> got;
    EXPECT_TRUE(q.consume_while([&](const int& v) {
      if (v < 0) return false;
      got.push_back(v);
      return true;
    }));
    EXPECT_EQ(got, (std::vector<int>{1, 2}));
    ASSERT_EQ(q.size(), 2u) << "the refused item and the one behind it";
    EXPECT_TRUE(q.push(5));
    EXPECT_TRUE(q.push(6));
    EXPECT_FALSE(q.push(7)) << "the two slots taken are free, the others not";
    std::vector<int> rest;
    q.consume_all([&](const int& v) { rest.push_back(v); });
    EXPECT_EQ(rest, (std::vector<int>{-3, 4, 5, 6}));
  }
  ASSERT_TRUE(q.push(8));
  EXPECT_FALSE(q.consume_while([](const int&) { return true; })) << "all taken";
  EXPECT_EQ(q.size(), 0u);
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
