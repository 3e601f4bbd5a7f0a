// The pyramid's 2x2 reduction: the scalar twin on hand-worked values
// (rounding half up, no overflow at 255), and every SIMD target against it
// on random rows of awkward widths.
#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <vector>

#include "../../firmware/core/src/stereo/pyramid_rows.hpp"
#include "each_target.hpp"

namespace sw::core::pyramid_rows {
namespace {

TEST(PyramidRows, ScalarRoundsHalfUpAndKeeps255) {
  const std::uint8_t a[] = {1, 2, 0, 0, 255, 255, 0, 0};
  const std::uint8_t b[] = {3, 4, 0, 2, 255, 255, 0, 1};
  std::uint8_t out[4] = {9, 9, 9, 9};
  halve_row_scalar(a, b, 0, 4, out);
  EXPECT_EQ(out[0], 3);    // (1 + 2 + 3 + 4 + 2) / 4 = 3
  EXPECT_EQ(out[1], 1);    // 2 / 4 = 0.5 rounds up
  EXPECT_EQ(out[2], 255);  // 1022 / 4 without overflow
  EXPECT_EQ(out[3], 0);    // 1 / 4 = 0.25 rounds down
}

TEST(PyramidRows, EveryTargetMatchesScalar) {
  std::mt19937 g(11);
  for (int trial = 0; trial < 200; ++trial) {
    const int w = std::uniform_int_distribution<int>(0, 100)(g);
    std::vector<std::uint8_t> a(2 * static_cast<std::size_t>(w)), b(a.size());
    const int levels = trial % 3 == 0 ? 2 : 256;  // few levels: many exact halves
    for (auto* row : {&a, &b})
      for (auto& v : *row) v = static_cast<std::uint8_t>(std::uniform_int_distribution<int>(0, levels - 1)(g) * (levels == 2 ? 255 : 1));
    std::vector<std::uint8_t> want(static_cast<std::size_t>(w));
    halve_row_scalar(a.data(), b.data(), 0, w, want.data());
    test::for_each_target([&] {
      std::vector<std::uint8_t> got(static_cast<std::size_t>(w), 7);
      halve_row(a.data(), b.data(), w, got.data());
      ASSERT_EQ(got, want) << "width " << w;
    });
  }
}

}  // namespace
}  // namespace sw::core::pyramid_rows
