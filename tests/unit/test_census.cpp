#include <gtest/gtest.h>

#include <random>

#include "sw/core/simd/targets.hpp"
#include "sw/core/stereo/census.hpp"

namespace sw::core {
namespace {

Gray8 random_image(int w, int h, unsigned seed, int levels = 256) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> v(0, levels - 1);
  Gray8 img(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) img.at(x, y) = static_cast<std::uint8_t>(v(rng));
  return img;
}

void expect_identical(const CensusImage& a, const CensusImage& b, const std::string& what) {
  ASSERT_EQ(a.words, b.words) << what;
  for (int k = 0; k < a.words; ++k) {
    ASSERT_EQ(a.w[k].width(), b.w[k].width());
    for (int y = 0; y < a.w[k].height(); ++y)
      for (int x = 0; x < a.w[k].width(); ++x)
        ASSERT_EQ(a.w[k].at(x, y), b.w[k].at(x, y)) << what << " word " << k << " at " << x << "," << y;
  }
}

// Every compiled SIMD target against the scalar twin, on odd sizes (partial
// vectors at row ends), on full-range noise and on few grey levels (many
// ties: "darker than" must be strict in both).
TEST(Census, EveryTargetMatchesScalarBitForBit) {
  const auto targets = simd::runnable_targets();
  ASSERT_FALSE(targets.empty());
  for (auto window : {CensusWindow::k5x5, CensusWindow::k9x7}) {
    for (auto [w, h, levels] : {std::tuple{37, 23, 256}, std::tuple{64, 16, 3}, std::tuple{1, 1, 256}, std::tuple{20, 5, 256}, std::tuple{129, 9, 2}}) {
      const Gray8 img = random_image(w, h, static_cast<unsigned>(w * 131 + h + levels), levels);
      const CensusImage ref = census_scalar(img, window);
      for (auto t : targets) {
        simd::ScopedTarget force(t);
        expect_identical(census(img, window), ref, simd::target_name(t) + " " + std::to_string(w) + "x" + std::to_string(h));
      }
    }
  }
}

// The scalar twin itself, against codes worked out by hand.
TEST(Census, ScalarMatchesHandWorkedCodes) {
  Gray8 img(5, 5);
  img.fill(10);
  img.at(2, 2) = 20;  // a bright centre: every neighbour is darker
  CensusImage c = census_scalar(img, CensusWindow::k5x5);
  EXPECT_EQ(c.words, 1);
  EXPECT_EQ(c.w[0].at(2, 2), (1u << 24) - 1u);
  img.at(2, 2) = 5;  // a dark centre: none is
  c = census_scalar(img, CensusWindow::k5x5);
  EXPECT_EQ(c.w[0].at(2, 2), 0u);
  // Only the top-left neighbour (first in row-major order) darker: top bit.
  img.fill(10);
  img.at(0, 0) = 0;
  c = census_scalar(img, CensusWindow::k5x5);
  EXPECT_EQ(c.w[0].at(2, 2), 1u << 23);
  // Border replication: at (0,0) the window sees the dark pixel 9 times,
  // minus the centre itself, and the centre is not darker than itself.
  EXPECT_EQ(c.w[0].at(0, 0), 0u);
  EXPECT_EQ(c.w[0].at(1, 1), 1u << 23 | 1u << 22 | 1u << 18 | 1u << 17);
}

TEST(Census, NineBySevenUsesTwoWordsOf62Bits) {
  Gray8 img(9, 7);
  img.fill(0);
  img.at(4, 3) = 200;
  const CensusImage c = census_scalar(img, CensusWindow::k9x7);
  ASSERT_EQ(c.words, 2);
  EXPECT_EQ(__builtin_popcount(c.w[0].at(4, 3)) + __builtin_popcount(c.w[1].at(4, 3)), 62);
}

}  // namespace
}  // namespace sw::core
