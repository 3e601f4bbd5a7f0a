// The SIMD parent step of windows_from_coarse against its scalar twin, on
// random coarse rows of awkward widths: invalid parents and neighbourhoods,
// bounds on whole and half pixels and below zero (where floor and
// truncation differ), spans past the cap and past the whole range, for
// every target this CPU can run.
#include <gtest/gtest.h>

#include <limits>
#include <random>
#include <vector>

#include "../../firmware/core/src/stereo/windows_rows.hpp"
#include "each_target.hpp"

namespace sw::core::windows_rows {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

struct Rng {
  std::mt19937 g{77};
  int pick(int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(g); }
  // a coarse disparity: quarter pixels from -2 to 150, some on exact halves
  float disparity() { return static_cast<float>(pick(-8, 600)) * 0.25f + (pick(0, 3) == 0 ? 0.01f : 0.0f); }
};

TEST(WindowsRows, ParentWindowsMatchScalar) {
  Rng r;
  int cases[4] = {0, 0, 0, 0};  // near, wide, neither, whole range
  for (int trial = 0; trial < 400; ++trial) {
    const int n = r.pick(1, 90);
    Rule rule{};
    rule.margin = r.pick(0, 4);
    rule.lo_min = r.pick(0, 20);
    rule.hi_max = rule.lo_min + r.pick(1, 300);
    rule.full = rule.hi_max - rule.lo_min + 1;
    rule.widest = 8 * r.pick(1, 6);
    rule.narrowest = 8 * r.pick(1, rule.widest / 8);
    const auto un = static_cast<std::size_t>(n);
    std::vector<float> mn(un), mx(un), own(un), wmn(un), wmx(un);
    for (std::size_t i = 0; i < un; ++i) {
      if (r.pick(0, 4) == 0) {
        mn[i] = kInf;
        mx[i] = -kInf;
      } else {
        mn[i] = r.disparity();
        mx[i] = mn[i] + static_cast<float>(r.pick(0, 4) == 0 ? r.pick(0, 160) : r.pick(0, 8)) * 0.5f;
      }
      own[i] = r.pick(0, 3) == 0 ? kInf : r.disparity();
      if (r.pick(0, 2) == 0) {
        wmn[i] = kInf;
        wmx[i] = -kInf;
      } else {
        wmn[i] = r.disparity();
        wmx[i] = wmn[i] + static_cast<float>(r.pick(0, 80)) * 0.5f;
      }
      cases[mn[i] != kInf ? 0 : wmn[i] != kInf ? 1 : 2]++;
    }
    std::vector<std::int16_t> lo_want(un);
    std::vector<std::uint8_t> ch_want(un);
    parent_windows_scalar(mn.data(), mx.data(), own.data(), wmn.data(), wmx.data(), 0, n, rule, lo_want.data(),
                          ch_want.data());
    for (std::size_t i = 0; i < un; ++i) {
      // what any window must satisfy, whatever computed it
      ASSERT_GE(lo_want[i], rule.lo_min);
      ASSERT_GE(ch_want[i], 1);
      ASSERT_LE(8 * ch_want[i], std::max(rule.widest, 8 * ((rule.full + 7) / 8)));
      if (8 * ch_want[i] >= rule.full) cases[3]++;
    }
    test::for_each_target([&] {
      std::vector<std::int16_t> lo(un, -7);
      std::vector<std::uint8_t> ch(un, 99);
      parent_windows(mn.data(), mx.data(), own.data(), wmn.data(), wmx.data(), n, rule, lo.data(), ch.data());
      for (std::size_t i = 0; i < un; ++i) {
        ASSERT_EQ(lo[i], lo_want[i]) << "parent " << i << " of " << n << ", mn " << mn[i] << " mx " << mx[i];
        ASSERT_EQ(ch[i], ch_want[i]) << "parent " << i << " of " << n << ", mn " << mn[i] << " mx " << mx[i];
      }
    });
  }
  // every branch of the rule was exercised
  for (int c : cases) EXPECT_GT(c, 100);
}

}  // namespace
}  // namespace sw::core::windows_rows
