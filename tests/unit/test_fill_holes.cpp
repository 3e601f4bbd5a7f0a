// fill_small_holes labels invalid regions by row runs and union-find; this
// holds it against the plain per-pixel definition (a 4-connected flood fill,
// written here independently) on random maps.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "../../firmware/core/src/stereo/row_scan.hpp"
#include "each_target.hpp"
#include "sw/core/stereo/postprocess.hpp"

namespace sw::core {
namespace {
constexpr float kInf = std::numeric_limits<float>::infinity();

Disparity copy_of(const Disparity& a) {
  Disparity c(a.width(), a.height());
  for (int y = 0; y < a.height(); ++y) std::memcpy(c.row(y), a.row(y), sizeof(float) * static_cast<std::size_t>(a.width()));
  return c;
}

bool same_bits(const Disparity& a, const Disparity& b) {
  if (a.width() != b.width() || a.height() != b.height()) return false;
  for (int y = 0; y < a.height(); ++y)
    if (std::memcmp(a.row(y), b.row(y), sizeof(float) * static_cast<std::size_t>(a.width())) != 0) return false;
  return true;
}

// The definition: each 4-connected invalid region that is enclosed (no pixel
// on the border) and has at most max_area pixels gets, on each row run, the
// smaller of the valid values left and right of the run.
int reference_fill(Disparity& d, int max_area, Gray8& filled) {
  const int W = d.width(), H = d.height();
  filled.reset(W, H);
  filled.fill(0);
  std::vector<int> label(static_cast<std::size_t>(W) * H, -1);
  std::vector<char> fillable;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      if (std::isfinite(d.at(x, y)) || label[static_cast<std::size_t>(y) * W + x] >= 0) continue;
      const int id = static_cast<int>(fillable.size());
      std::vector<std::pair<int, int>> stack{{x, y}};
      label[static_cast<std::size_t>(y) * W + x] = id;
      int area = 0;
      bool border = false;
      while (!stack.empty()) {
        const auto [px, py] = stack.back();
        stack.pop_back();
        ++area;
        border = border || px == 0 || py == 0 || px == W - 1 || py == H - 1;
        const int nx[4] = {px - 1, px + 1, px, px}, ny[4] = {py, py, py - 1, py + 1};
        for (int k = 0; k < 4; ++k) {
          if (nx[k] < 0 || nx[k] >= W || ny[k] < 0 || ny[k] >= H) continue;
          int& l = label[static_cast<std::size_t>(ny[k]) * W + nx[k]];
          if (l < 0 && !std::isfinite(d.at(nx[k], ny[k]))) {
            l = id;
            stack.emplace_back(nx[k], ny[k]);
          }
        }
      }
      fillable.push_back(!border && area <= max_area);
    }
  const Disparity before = copy_of(d);
  int count = 0;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const int id = label[static_cast<std::size_t>(y) * W + x];
      if (id < 0 || !fillable[static_cast<std::size_t>(id)]) continue;
      int l = x, r = x;
      while (!std::isfinite(before.at(l, y))) --l;
      while (!std::isfinite(before.at(r, y))) ++r;
      d.at(x, y) = std::fmin(before.at(l, y), before.at(r, y));
      filled.at(x, y) = 1;
      ++count;
    }
  return count;
}

TEST(FillHoles, MatchesTheFloodFillDefinitionOnRandomMaps) {
  std::mt19937 rng(7);
  int filled_somewhere = 0, left_somewhere = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const int W = 3 + static_cast<int>(rng() % 60), H = 3 + static_cast<int>(rng() % 40);
    Disparity d(W, H);
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) d.at(x, y) = static_cast<float>(rng() % 4000) / 16.0f;
    // invalid blobs of random sizes, some touching the border, some merging
    const int blobs = static_cast<int>(rng() % 12);
    for (int b = 0; b < blobs; ++b) {
      const int bx = static_cast<int>(rng() % W), by = static_cast<int>(rng() % H);
      const int bw = 1 + static_cast<int>(rng() % 8), bh = 1 + static_cast<int>(rng() % 6);
      for (int y = by; y < std::min(H, by + bh); ++y)
        for (int x = bx; x < std::min(W, bx + bw); ++x)
          if (rng() % 5 != 0) d.at(x, y) = kInf;
    }
    if (trial % 3 == 0)  // a blind strip down the left side, as the matcher leaves
      for (int y = 0; y < H; ++y) d.at(0, y) = d.at(1, y) = kInf;
    const int max_area = trial % 4 == 0 ? 1 : static_cast<int>(rng() % 40);
    Disparity want = copy_of(d), got = copy_of(d);
    Gray8 want_mask, got_mask;
    const int n_want = reference_fill(want, max_area, want_mask);
    const int n_got = fill_small_holes(got, max_area, &got_mask);
    ASSERT_EQ(n_got, n_want) << "trial " << trial;
    ASSERT_TRUE(same_bits(got, want)) << "trial " << trial;
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) ASSERT_EQ(got_mask.at(x, y), want_mask.at(x, y)) << trial << " " << x << "," << y;
    filled_somewhere += n_want > 0;
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) left_somewhere += !std::isfinite(want.at(x, y)) ? 1 : 0;
  }
  // the random maps exercise both outcomes
  EXPECT_GT(filled_somewhere, 50);
  EXPECT_GT(left_somewhere, 1000);
}

// The row scans behind the run labelling, every target against the scalar
// twins: rows of awkward lengths with +inf, -inf, NaN, the largest finite
// values and zeros of both signs, from every start.
TEST(FillHoles, RowScansMatchScalar) {
  std::mt19937 g(5);
  const float specials[] = {kInf, -kInf, std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::max(),
                            -std::numeric_limits<float>::max(), 0.0f, -0.0f, std::numeric_limits<float>::denorm_min()};
  for (int trial = 0; trial < 300; ++trial) {
    const int w = std::uniform_int_distribution<int>(0, 70)(g);
    const int density = std::uniform_int_distribution<int>(1, 30)(g);  // 1 in density is special
    std::vector<float> row(static_cast<std::size_t>(w));
    for (auto& v : row)
      v = std::uniform_int_distribution<int>(0, density)(g) == 0 ? specials[g() % 8]
                                                                 : std::uniform_real_distribution<float>(0.0f, 300.0f)(g);
    test::for_each_target([&] {
      for (int from = 0; from <= w; ++from) {
        ASSERT_EQ(row_scan::next_invalid(row.data(), from, w), row_scan::next_invalid_scalar(row.data(), from, w))
            << "w " << w << " from " << from;
        ASSERT_EQ(row_scan::next_valid(row.data(), from, w), row_scan::next_valid_scalar(row.data(), from, w))
            << "w " << w << " from " << from;
      }
    });
  }
}

}  // namespace
}  // namespace sw::core
