// The zero change between two tares, against volumes worked out another
// way: the frustum of a pyramid, V = h / 3 (A1 + A2 + sqrt(A1 A2)), for a
// layer over the whole view, and for the working volume.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "sw/core/error.hpp"
#include "sw/core/measure/zero_change.hpp"

namespace {
using sw::core::Disparity;
using sw::core::Rectification;

struct View {
  Rectification rect;
  int w, h;
};

View draw_view(std::mt19937& rng) {
  std::uniform_int_distribution<int> size(40, 160);
  std::uniform_real_distribution<double> f(80, 400), b(0.05, 0.2);
  View v{{}, size(rng), size(rng)};
  v.rect.width = v.w;
  v.rect.height = v.h;
  v.rect.f = f(rng);
  v.rect.baseline = b(rng);
  v.rect.cx = v.w / 2.0;
  v.rect.cy = v.h / 2.0;
  return v;
}

Disparity plane_at(const View& v, double z) {
  Disparity d(v.w, v.h);
  for (int y = 0; y < v.h; ++y)
    for (int x = 0; x < v.w; ++x) d.at(x, y) = static_cast<float>(v.rect.f * v.rect.baseline / z);
  return d;
}

// The view's pyramid between depths z0 < z1, by the frustum formula.
double frustum(const View& v, double z0, double z1) {
  const double a0 = v.w * z0 / v.rect.f * v.h * z0 / v.rect.f, a1 = v.w * z1 / v.rect.f * v.h * z1 / v.rect.f;
  return (z1 - z0) / 3.0 * (a0 + a1 + std::sqrt(a0 * a1));
}

TEST(ZeroChange, ALayerOverTheViewIsItsFrustumAddedOrRemoved) {
  const unsigned seed = std::random_device{}();
  SCOPED_TRACE("seed " + std::to_string(seed));
  std::mt19937 rng(seed);
  for (int i = 0; i < 20; ++i) {
    const View v = draw_view(rng);
    const double z0 = std::uniform_real_distribution<double>(0.8, 6.0)(rng);
    const double dz = std::uniform_real_distribution<double>(0.001, 0.3)(rng) * z0;
    const double truth = frustum(v, z0 - dz, z0);
    // Float disparities (6e-8 relative) make the difference of two cubes
    // of depth uncertain by about 6e-8 z0 / dz of it: a thin layer, more.
    const double tol = truth * (1e-5 + 1e-6 * z0 / dz);
    const auto up = sw::core::zero_change(v.rect, plane_at(v, z0), plane_at(v, z0 - dz), 0.4);
    EXPECT_NEAR(up.net_m3, truth, tol);
    EXPECT_NEAR(up.added_m3, truth, tol);
    EXPECT_EQ(up.removed_m3, 0.0);
    const auto down = sw::core::zero_change(v.rect, plane_at(v, z0 - dz), plane_at(v, z0), 0.4);
    EXPECT_NEAR(down.net_m3, -truth, tol);
    EXPECT_EQ(down.added_m3, 0.0);
    EXPECT_EQ(down.compared_fraction, 1.0);
  }
}

TEST(ZeroChange, TheWorkingVolumeIsTheFrustumUpToTheWorkingHeight) {
  const unsigned seed = std::random_device{}();
  SCOPED_TRACE("seed " + std::to_string(seed));
  std::mt19937 rng(seed);
  for (int i = 0; i < 20; ++i) {
    const View v = draw_view(rng);
    const double z0 = std::uniform_real_distribution<double>(0.8, 6.0)(rng);
    const double w = std::uniform_real_distribution<double>(0.05, 0.9)(rng);
    const auto z = sw::core::zero_change(v.rect, plane_at(v, z0), plane_at(v, z0), w);
    const double truth = frustum(v, z0 * (1 - w), z0);
    EXPECT_NEAR(z.working_m3, truth, 1e-5 * truth);
    EXPECT_NEAR(z.net_m3, 0.0, 1e-9 * truth);
  }
}

// Two captures of the same empty view differ by matching noise: it cancels
// in the net change, far inside any zero-setting range, though each pixel
// moves.
TEST(ZeroChange, MatchingNoiseCancelsInTheNetChange) {
  const unsigned seed = std::random_device{}();
  SCOPED_TRACE("seed " + std::to_string(seed));
  std::mt19937 rng(seed);
  View v = draw_view(rng);
  v.w = v.rect.width = 160;  // many pixels: the random part of the net change falls as 1 / sqrt(pixels)
  v.h = v.rect.height = 120;
  v.rect.f = std::uniform_real_distribution<double>(600, 1500)(rng);  // the box's disparities, 30..150 px at 2 m
  v.rect.baseline = std::uniform_real_distribution<double>(0.1, 0.2)(rng);
  const Disparity a = plane_at(v, 2.0);
  Disparity b = plane_at(v, 2.0);
  std::normal_distribution<float> noise(0.0f, 0.25f);  // px: a poor sub-pixel refinement
  for (int y = 0; y < v.h; ++y)
    for (int x = 0; x < v.w; ++x) b.at(x, y) += noise(rng);
  const auto z = sw::core::zero_change(v.rect, a, b, 0.4);
  EXPECT_GT(z.added_m3, 1e-3 * z.working_m3);
  EXPECT_GT(z.removed_m3, 1e-3 * z.working_m3);
  EXPECT_LT(std::abs(z.net_m3), 2e-3 * z.working_m3);  // 0.1 of the +-2 % range
}

TEST(ZeroChange, OnlyPixelsKnownInBothMapsAreCompared) {
  const unsigned seed = std::random_device{}();
  SCOPED_TRACE("seed " + std::to_string(seed));
  std::mt19937 rng(seed);
  const View v = draw_view(rng);
  const Disparity a = plane_at(v, 3.0);
  Disparity b = plane_at(v, 2.7);
  std::bernoulli_distribution lost(0.3);
  long kept = 0;
  for (int y = 0; y < v.h; ++y)
    for (int x = 0; x < v.w; ++x)
      if (lost(rng)) b.at(x, y) = INFINITY;
      else ++kept;
  const auto z = sw::core::zero_change(v.rect, a, b, 0.4);
  const double share = static_cast<double>(kept) / (v.w * v.h);
  EXPECT_DOUBLE_EQ(z.compared_fraction, share);
  EXPECT_NEAR(z.net_m3, share * frustum(v, 2.7, 3.0), 1e-5 * frustum(v, 2.7, 3.0));
}

TEST(ZeroChange, MapsOfDifferentSizesAreRefused) {
  std::mt19937 rng(1);
  const View v = draw_view(rng);
  View u = v;
  u.w += 1;
  EXPECT_THROW((void)sw::core::zero_change(v.rect, plane_at(v, 2), plane_at(u, 2), 0.4), sw::core::Error);
}

}  // namespace
