// The exposure shares: clipped and dark pixels counted at their levels and
// not beside them, over the whole frame, the worse camera of a pair.
#include <gtest/gtest.h>

#include <random>

#include "sw/core/measure/exposure.hpp"

namespace {
using sw::core::Gray8;

TEST(Exposure, CountsClippedAndDarkPixelsAtTheirLevelsOnly) {
  std::mt19937 rng(std::random_device{}());
  const int w = 64 + static_cast<int>(rng() % 64), h = 48 + static_cast<int>(rng() % 48);
  Gray8 im(w, h);
  long clipped = 0, dark = 0;
  std::uniform_int_distribution<int> level(0, 255);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const int v = level(rng);
      im.at(x, y) = static_cast<std::uint8_t>(v);
      clipped += v == sw::core::kSaturatedLevel;
      dark += v <= sw::core::kDarkLevel;
    }
  const sw::core::Exposure e = sw::core::exposure(im);
  EXPECT_DOUBLE_EQ(e.saturated, static_cast<double>(clipped) / (w * h));
  EXPECT_DOUBLE_EQ(e.dark, static_cast<double>(dark) / (w * h));

  Gray8 mid(w, h);  // one level inside each bound: neither
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) mid.at(x, y) = static_cast<std::uint8_t>(x % 2 ? sw::core::kDarkLevel + 1 : 254);
  EXPECT_EQ(sw::core::exposure(mid).saturated, 0.0);
  EXPECT_EQ(sw::core::exposure(mid).dark, 0.0);
  EXPECT_EQ(sw::core::exposure(Gray8()).saturated, 0.0);
}

TEST(Exposure, APairIsAsBadAsItsWorseFrame) {
  const sw::core::Exposure w = sw::core::worse({0.1, 0.0}, {0.02, 0.3});
  EXPECT_EQ(w.saturated, 0.1);
  EXPECT_EQ(w.dark, 0.3);
}

}  // namespace
