#include <gtest/gtest.h>

#include "sw/hal/clock.hpp"

namespace sw::hal {
namespace {

TEST(Clock, MonotonicNeverGoesBackAndSleeps) {
  auto c = make_clock("monotonic");
  ASSERT_NE(c, nullptr);
  const auto t0 = c->now_ns();
  c->sleep_ns(2'000'000);
  EXPECT_GE(c->now_ns() - t0, 2'000'000);
}

TEST(Clock, SimAdvancesOnlyWhenToldAndUnknownSpecIsRefused) {
  auto c = make_clock("sim");
  ASSERT_NE(c, nullptr);
  EXPECT_EQ(c->now_ns(), 0);
  c->sleep_ns(5);
  c->sleep_ns(-3);
  EXPECT_EQ(c->now_ns(), 5);
  EXPECT_EQ(make_clock("sundial"), nullptr);
}

}  // namespace
}  // namespace sw::hal
