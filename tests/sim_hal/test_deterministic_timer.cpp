// The SIL's control interrupt: the handler registered through the ControlTimer seam is what
// fire() calls, and only while the timer runs.
#include "sim_hal/deterministic_timer.hpp"

#include <gtest/gtest.h>

namespace {

void count(void* context) {
  ++*static_cast<int*>(context);
}

TEST(DeterministicTimer, FiresTheRegisteredHandlerOnlyWhileStarted) {
  tjc::sim::DeterministicTimer timer;
  int ticks = 0;
  EXPECT_FALSE(timer.fire()) << "not started";
  EXPECT_FALSE(timer.start(0, count, &ticks)) << "a zero period is refused";
  EXPECT_FALSE(timer.start(1000, nullptr, &ticks)) << "so is a missing handler";
  ASSERT_TRUE(timer.start(1000, count, &ticks));
  EXPECT_EQ(timer.period_us(), 1000u);
  for (int i = 0; i < 5; ++i) EXPECT_TRUE(timer.fire());
  EXPECT_EQ(ticks, 5);
  EXPECT_EQ(timer.fired(), 5u);
  timer.stop();
  EXPECT_FALSE(timer.fire());
  EXPECT_EQ(ticks, 5);
}

}  // namespace
