// The stages of measure_volume on constructed inputs whose answers are known.
#include <gtest/gtest.h>

#include "draws.hpp"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "sw/core/measure/measurable.hpp"
#include "sw/core/measure/volume.hpp"
#include "sw/core/measure/volume_stages.hpp"

namespace sw::core {
namespace {

Rectification rig(int W, int H, double f, double B) {
  Rectification r;
  r.width = W;
  r.height = H;
  r.f = f;
  r.cx = (W - 1) / 2.0;
  r.cy = (H - 1) / 2.0;
  r.baseline = B;
  return r;
}

Plane3 floor_at(double h) {
  Plane3 p;
  p.n = {0, 0, -1};
  p.c = -h;
  return p;
}

TEST(Measurable, TheBandAtTheLeftEdgeFollowsTheNearEndOfTheWorkingRange) {
  const Rectification r = rig(200, 40, 100.0, 0.1);  // floor at 1 m: d = 10 px
  ViewCoverage cov;
  cov.border_px = 2;
  // working range up to 0.5 m above the floor: d = 10 / 0.5 = 20 px at the near end
  const Gray8 m = measurable_area(r, cov, floor_at(1.0), {0.5, 0.0}, 200, 40);
  const int k = kMeasurableErodePx;  // and k more pixels off every unmeasurable one
  for (int x = 0; x < 200; ++x) {
    const bool want = x - 20 >= 2 + k && x < 198 - k;
    EXPECT_EQ(m.at(x, 20) != 0, want) << x;
  }
  EXPECT_EQ(m.at(100, 1 + k), 0);  // the border rows
  EXPECT_NE(m.at(100, 2 + k), 0);
  // a wider range widens the band: 0.8 m above -> d = 50 px
  const Gray8 wide = measurable_area(r, cov, floor_at(1.0), {0.8, 0.0}, 200, 40);
  EXPECT_EQ(wide.at(51 + k, 20), 0);
  EXPECT_NE(wide.at(53 + k, 20), 0);  // (52 sits on the edge, where 1 - 0.8 rounds)
}

TEST(Measurable, PixelsOutsideEitherRawFrameAreNotMeasurable) {
  const Rectification r = rig(100, 20, 100.0, 0.1);
  ViewCoverage cov;
  cov.border_px = 0;
  cov.outside_left.reset(100, 20);
  cov.outside_right.reset(100, 20);
  cov.outside_left.at(60, 10) = 1;
  cov.outside_right.at(40, 10) = 1;  // the match of x = 50 at the floor (d = 10)
  const Gray8 m = measurable_area(r, cov, floor_at(1.0), {0.0, 0.0}, 100, 20);
  EXPECT_EQ(m.at(60, 10), 0);
  EXPECT_EQ(m.at(50, 10), 0);
  EXPECT_EQ(m.at(49, 10), 0);  // its match's pair (39, 40) holds 40 too
  const int k = kMeasurableErodePx;
  EXPECT_EQ(m.at(49 - k, 10), 0);  // within k of an unmeasurable pixel
  EXPECT_NE(m.at(48 - k, 10), 0);
  EXPECT_NE(m.at(55, 10), 0);      // 5 from both
  EXPECT_EQ(m.at(9 + k, 10), 0);   // the band x - d < 0 (x < 10), eroded
  EXPECT_NE(m.at(10 + k, 10), 0);
  EXPECT_GT(set_fraction(m), 0.5);
  EXPECT_LT(set_fraction(m), 0.9);
}

TEST(Measurable, TheErosionIsASquareWindowWithTheFrameEdgeUnmeasurable) {
  // a baseline of nothing: every match is a hair left of its own pixel, so
  // before the erosion the area is what the left coverage says, but for
  // column 0 (its match at x - d < 0)
  const int W = 61, H = 37;
  const Rectification r = rig(W, H, 100.0, 1e-9);
  ViewCoverage cov;
  cov.border_px = 0;
  cov.outside_left.reset(W, H);
  cov.outside_right.reset(W, H);
  std::mt19937 rng(3);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) cov.outside_left.at(x, y) = rng() % 23 == 0;
  const Gray8 m = measurable_area(r, cov, floor_at(1.0), {0.0, 0.0}, W, H);
  const int k = kMeasurableErodePx;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      bool want = true;
      for (int dy = -k; dy <= k; ++dy)
        for (int dx = -k; dx <= k; ++dx) {
          const int xx = x + dx, yy = y + dy;
          want = want && xx >= 1 && yy >= 0 && xx < W && yy < H && !cov.outside_left.at(xx, yy);
        }
      ASSERT_EQ(m.at(x, y) != 0, want) << x << "," << y;
    }
}

// A floor of excess noise sigma with a block of material: the noise floor
// comes out at sigma whatever the material's share of the view.
Excess noisy_floor(int W, int H, double sigma, double offset, double material_share, double material_px,
                   std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, sigma);
  Excess e;
  e.raw.reset(W, H);
  const int mx = static_cast<int>(material_share * W);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) e.raw.at(x, y) = static_cast<float>(offset + n(rng) + (x < mx ? material_px : 0.0));
  Plane<float> s(W, H);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) s.at(x, y) = e.raw.at(x, y);
  e.smooth = std::move(s);
  return e;
}

TEST(NoiseFloor, SigmaComesFromTheEmptyFloorNotTheMaterial) {
  for (double share : {0.1, 0.5, 0.9}) {
    const Excess e = noisy_floor(300, 200, 0.05, 0.0, share, 3.0, 7);
    const NoiseFloor nf = noise_floor(e, {});
    ASSERT_TRUE(nf.found) << share;
    EXPECT_NEAR(nf.sigma_px, 0.05, 0.005) << share;
    EXPECT_NEAR(nf.offset_px, 0.0, 0.01) << share;
    EXPECT_NEAR(nf.empty_fraction, 1.0 - share, 0.02) << share;
    EXPECT_LT(nf.below_fraction, 1e-3);
  }
}

TEST(NoiseFloor, AnOffsetFloorIsFoundWhereItIs) {
  const NoiseFloor nf = noise_floor(noisy_floor(300, 200, 0.03, 0.4, 0.3, 5.0, 3), {});
  ASSERT_TRUE(nf.found);
  EXPECT_NEAR(nf.offset_px, 0.4, 0.01);
  // beyond the search window there is no floor to find
  const NoiseFloor none = noise_floor(noisy_floor(300, 200, 0.03, 1.6, 0.3, 5.0, 3), {});
  EXPECT_FALSE(none.found);
}

TEST(NoiseFloor, FalseMatchesUnderTheReferenceAreCounted) {
  Excess e = noisy_floor(200, 100, 0.03, 0.0, 0.0, 0.0, 5);
  for (int y = 0; y < 100; ++y)
    for (int x = 0; x < 10; ++x) e.smooth.at(x, y) = -0.9f;  // a strip 5 % of the view far under the floor
  const NoiseFloor nf = noise_floor(e, {});
  EXPECT_NEAR(nf.below_fraction, 0.05, 0.002);
}

TEST(Region, GrowsDownToTheNoiseFloorWithoutAThresholdTiedToThePeak) {
  // a cone 4 px high over a floor of noise 0.01 px: the region reaches
  // where the cone is 5 sigma (0.05 px) high, not a fraction of 4 px
  const int W = 200, H = 200;
  Excess e;
  e.raw.reset(W, H);
  e.smooth.reset(W, H);
  const double R = 60;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const double r = std::hypot(x - 100.0, y - 100.0);
      e.smooth.at(x, y) = static_cast<float>(std::max(0.0, 4.0 * (1 - r / R)));
    }
  NoiseFloor nf;
  nf.found = true;
  nf.sigma_px = 0.01;
  const Region reg = find_region(e, nf, {});
  // the cone is above 0.05 px out to r = R (1 - 0.05 / 4) = 59.25
  EXPECT_NEAR(static_cast<double>(reg.core_px), M_PI * 59.25 * 59.25, 0.01 * M_PI * 60 * 60);
  EXPECT_DOUBLE_EQ(reg.low_px, 0.05);
}

TEST(Region, BlobsWithoutASeedOrTooSmallAreDropped) {
  Excess e;
  e.raw.reset(100, 100);
  e.smooth.reset(100, 100);
  for (int y = 10; y < 20; ++y)
    for (int x = 10; x < 20; ++x) e.smooth.at(x, y) = 0.07f;  // above low (0.05) but no seed (0.10)
  for (int y = 50; y < 54; ++y)
    for (int x = 50; x < 54; ++x) e.smooth.at(x, y) = 1.0f;   // a seed, 16 px < 64
  NoiseFloor nf;
  nf.found = true;
  nf.sigma_px = 0.01;
  EXPECT_EQ(find_region(e, nf, {}).core_px, 0);
}

namespace {

// A disc of radius 60 px (the core) with a skirt 0.2 px e^(-k / 10) at k
// pixels past it, in noise of 0.05 px; rings past the core in (dip_from,
// dip_to] hold noise only (the low rings a core's threshold leaves).
struct SkirtScene {
  Excess e;
  Region reg;
  Gray8 meas;
  NoiseFloor nf;
};

SkirtScene skirt_scene(double skirt_px, double dip_from, double dip_to, unsigned seed, int size = 240,
                       double core_px = 60, double decay_px = 10) {
  const int W = size, H = size;
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, 0.05);
  SkirtScene s;
  s.e.raw.reset(W, H);
  s.e.smooth.reset(W, H);
  s.reg.core.reset(W, H);
  s.reg.region.reset(W, H);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const double r = std::hypot(x - 0.5 * size, y - 0.5 * size), k = r - core_px;
      s.reg.core.at(x, y) = r <= core_px;
      const bool dip = k > dip_from && k <= dip_to;
      s.e.raw.at(x, y) = static_cast<float>((r <= core_px ? 3.0 : dip ? 0.0 : skirt_px * std::exp(-k / decay_px)) + n(rng));
    }
  s.meas.reset(W, H);
  s.meas.fill(1);
  s.nf.found = true;
  s.nf.sigma_raw_px = 0.05;
  return s;
}

}  // namespace

TEST(Skirt, BlocksOfRingsFollowALowSkirtDownToTheNoiseFloor) {
  // blocks of 7 rings of ~400 pixels resolve 2 x 0.05 sqrt(49 / 2800) =
  // 0.013 px, reached at k = 10 ln(0.2 / 0.013) = 27; block to block the
  // means fall by e^(-7 / 10) = 0.50
  SkirtScene s = skirt_scene(0.2, 0, 0, 5);
  const Skirt sk = grow_skirt(s.e, s.nf, s.meas, {}, s.reg);
  EXPECT_GE(sk.rings, 17);
  EXPECT_LE(sk.rings, 31);
  EXPECT_GE(sk.blocks, 2);
  EXPECT_NEAR(sk.decay_ratio, 0.50, 0.12);
  EXPECT_GT(s.reg.region_px, s.reg.core_px);
}

TEST(Skirt, WithoutASkirtOnlyTheBoundaryRingsAreAdded) {
  SkirtScene s = skirt_scene(0.0, 0, 0, 6);
  const Skirt sk = grow_skirt(s.e, s.nf, s.meas, {}, s.reg);
  EXPECT_EQ(sk.rings, SkirtParams{}.boundary_rings);
  EXPECT_EQ(sk.blocks, 0);
  EXPECT_GT(sk.detect_px, 0.0);
}

TEST(Skirt, LowRingsNextToTheCoreDoNotEndIt) {
  // rings 4-6 hold nothing (as the rings next to a thresholded edge can):
  // a ring-by-ring test stopped there; the block of rings 4-10 does not
  SkirtScene s = skirt_scene(0.2, 3, 6, 7);
  const Skirt sk = grow_skirt(s.e, s.nf, s.meas, {}, s.reg);
  EXPECT_GE(sk.rings, 17);
}

// A pile whose skirt covers most of the view (0.15 px e^(-k / 30) past a
// core of 40 px, over a floor of noise 0.05 px at offset 0): the peak over
// the whole view sits on the skirt's low rings; read beyond the skirt, the
// offset is the floor's, and the skirt grown from it reaches further.
TEST(NoiseFloor, BeyondAWideSkirtTheOffsetIsTheFloors) {
  const unsigned seed = std::random_device{}();
  SCOPED_TRACE("seed " + std::to_string(seed));
  const int W = 400, H = 400;
  SkirtScene s = skirt_scene(0.15, 0, 0, seed, W, 40, 30);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) s.e.smooth.at(x, y) = s.e.raw.at(x, y);
  NoiseFloor nf = noise_floor(s.e, {});
  ASSERT_TRUE(nf.found);
  EXPECT_GT(nf.offset_px, 0.008);  // the skirt's low rings, not the floor (0.0095-0.011 over 40 draws)
  const SkirtParams sp;
  const Skirt first = grow_skirt(s.e, nf, s.meas, sp, s.reg);
  for (int i = 0; i < 3; ++i) {
    const NoiseFloor beyond = noise_floor_beyond(s.e, s.reg.region, sp.block_rings * sp.patience, 0.02, {});
    ASSERT_TRUE(beyond.found) << i;
    nf.offset_px = beyond.offset_px;
    (void)grow_skirt(s.e, nf, s.meas, sp, s.reg);
  }
  EXPECT_NEAR(nf.offset_px, 0.0, 0.004);  // 0.0013-0.0034 over 40 draws
  EXPECT_GE(grow_skirt(s.e, nf, s.meas, sp, s.reg).rings, first.rings + sp.block_rings);
  // nothing beyond: no floor to read
  Gray8 all(W, H);
  all.fill(1);
  EXPECT_FALSE(noise_floor_beyond(s.e, all, 14, 0.02, {}).found);
}

// A skirt cut by the edge of the measurable area, 40 px past the core:
// what lies past the cut, read from the rings' decay, is the skirt's own
// continuation there; a skirt that ends inside adds nothing; without a
// measured decay it is a bound only.
TEST(Skirt, PastTheUnmeasuredEdgeItGoesOnAtItsDecay) {
  const unsigned seed = std::random_device{}();
  SCOPED_TRACE("seed " + std::to_string(seed));
  const int size = 400;
  const double core = 40, decay = 30, amp = 0.3, cut = 200 + core + 40;
  SkirtScene s = skirt_scene(amp, 0, 0, seed, size, core, decay);
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      s.e.smooth.at(x, y) = s.e.raw.at(x, y);
      s.meas.at(x, y) = x < cut;
    }
  const Rectification rect = rig(size, size, 1.0, 1.0);  // dV/dd = 1 at a camera height of 1: pixel units
  const SkirtParams sp;
  const Skirt sk = grow_skirt(s.e, s.nf, s.meas, sp, s.reg);
  ASSERT_GE(sk.blocks, 2);
  const SkirtTail past = skirt_past_unmeasured(rect, s.reg, s.meas, s.e, s.nf, sk, sp, 1.0);
  // the truth: the skirt's excess summed over the pixels past the cut
  double truth = 0;
  for (int y = 0; y < size; ++y)
    for (int x = static_cast<int>(cut); x < size; ++x) {
      const double k = std::hypot(x - 200.0, y - 200.0) - core;
      truth += amp * std::exp(-k / decay);
    }
  // low by the chord: off the axis the skirt falls more slowly across the
  // cut than along its rings (here -20 to -27 %); the correction's own
  // uncertainty, half of it, covers that at k = 2
  EXPECT_GT(past.correction_m3, 0.6 * truth) << truth;
  EXPECT_LT(past.correction_m3, 1.05 * truth) << truth;
  EXPECT_DOUBLE_EQ(past.standard_m3, 0.5 * past.correction_m3);
  // no decay measured: a bound at the slowest accepted ratio, not a correction
  Skirt flat = sk;
  flat.blocks = 0;
  const SkirtTail bound = skirt_past_unmeasured(rect, s.reg, s.meas, s.e, s.nf, flat, sp, 1.0);
  EXPECT_EQ(bound.correction_m3, 0.0);
  EXPECT_GT(bound.standard_m3, 0.0);
  // all in view: nothing past
  SkirtScene inside = skirt_scene(amp, 0, 0, seed, size, core, decay);
  inside.meas.fill(1);
  const Skirt sk_in = grow_skirt(inside.e, inside.nf, inside.meas, sp, inside.reg);
  EXPECT_EQ(skirt_past_unmeasured(rect, inside.reg, inside.meas, inside.e, inside.nf, sk_in, sp, 1.0).standard_m3, 0.0);
}

TEST(Region, FalseMatchesAreDroppedAndAStepIsNot) {
  const int W = 200, H = 100;
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> wild(-8.0, 12.0);
  Excess e;
  e.raw.reset(W, H);
  e.smooth.reset(W, H);
  for (int y = 20; y < 60; ++y)
    for (int x = 10; x < 50; ++x) e.raw.at(x, y) = static_cast<float>(wild(rng));  // nonsense
  for (int y = 20; y < 60; ++y)
    for (int x = 120; x < 180; ++x) e.raw.at(x, y) = 2.0f;  // a plate with sharp edges
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) e.smooth.at(x, y) = std::max(0.0f, e.raw.at(x, y));
  NoiseFloor nf;
  nf.found = true;
  nf.sigma_px = nf.sigma_raw_px = 0.02;
  const Region reg = find_region(e, nf, {});
  EXPECT_GT(reg.false_px, 0);
  EXPECT_EQ(reg.core.at(30, 40), 0);
  EXPECT_EQ(reg.core.at(150, 40), 1);
  EXPECT_EQ(reg.core.at(120, 20), 1);  // the plate's corner
}

TEST(Contact, OutlinePixelsNextToTheUnmeasuredAreaAreContact) {
  Gray8 core(50, 30), meas(50, 30);
  for (int y = 0; y < 30; ++y)
    for (int x = 0; x < 50; ++x) meas.at(x, y) = x >= 10;
  for (int y = 10; y < 20; ++y)
    for (int x = 10; x < 20; ++x) core.at(x, y) = 1;  // its left column touches x = 9
  const Contact c = region_contact(core, meas);
  EXPECT_EQ(c.outline_px, 36);
  EXPECT_EQ(c.contact_px, 10);
  Gray8 inside(50, 30);
  for (int y = 10; y < 20; ++y)
    for (int x = 20; x < 30; ++x) inside.at(x, y) = 1;
  EXPECT_EQ(region_contact(inside, meas).contact_px, 0);
}

TEST(Uncertainty, ExpandedIsTwiceTheRootSumOfSquares) {
  Uncertainty u;
  add_component(u, "a", 3.0);
  add_component(u, "b", 4.0);
  EXPECT_DOUBLE_EQ(u.expanded_m3, 10.0);
  EXPECT_EQ(u.components.size(), 2u);
}

TEST(Inconsistency, EveryBitHasANameInBitOrder) {
  const auto& t = inconsistency_table();
  for (std::size_t i = 0; i < t.size(); ++i) EXPECT_EQ(t[i].bit, 1u << i);
  EXPECT_EQ(reason_names(kFloorOffset | kBelowReference), (std::vector<std::string>{"floor_offset", "below_reference"}));
}

// A flat floor seen by an ideal rig with a box of material; the whole
// pipeline with exact disparities gives the box's volume, no gate fires,
// and a tare 2 % nearer (from another scene) is flagged.
Disparity plane_disparity(const Rectification& r, double h) {
  Disparity d(r.width, r.height);
  for (int y = 0; y < r.height; ++y)
    for (int x = 0; x < r.width; ++x) d.at(x, y) = static_cast<float>(r.f * r.baseline / h);
  return d;
}

TEST(MeasureVolume, ABoxOnAFloorAndATareFromAnotherScene) {
  const Rectification r = rig(320, 240, 300.0, 0.1);
  const double h = 1.0, top = 0.1;
  Disparity tare = plane_disparity(r, h), load = plane_disparity(r, h);
  std::mt19937 rng(11);
  std::normal_distribution<float> n(0.0f, 0.02f);
  for (int y = 0; y < r.height; ++y)
    for (int x = 0; x < r.width; ++x) {
      if (x >= 140 && x < 200 && y >= 90 && y < 150) load.at(x, y) = static_cast<float>(r.f * r.baseline / (h - top));
      load.at(x, y) += n(rng);
      tare.at(x, y) += n(rng);
    }
  MeasureParams p;
  const MeasureResult m = measure_volume(r, tare, load, p);
  // 60 x 60 pixels of 1/300 m at 0.9 m, as frustum columns from 0.9 to 1 m
  const double want = (h * h * h - (h - top) * (h - top) * (h - top)) / (3 * r.f * r.f) * 3600;
  EXPECT_NEAR(m.volume_m3 / want - 1, 0.0, 0.02);
  EXPECT_TRUE(m.valid()) << m.inconsistent;
  EXPECT_GT(m.volume_u_m3, 0.0);
  EXPECT_NEAR(m.camera_height_m, 1.0, 1e-3);
  Disparity other = plane_disparity(r, 0.98);
  const MeasureResult bad = measure_volume(r, other, load, p);
  EXPECT_FALSE(bad.valid());
  EXPECT_TRUE(bad.inconsistent & (kFloorOffset | kNoEmptyFloor | kBelowReference)) << bad.inconsistent;
}


// The empty hopper of a tilted rig: a rim platform, four walls at wall_deg
// and a flat bottom `depth` under the rim (its half width 0.3 of the view's
// half height, so that the rim is in view as a designer would mount it), all in the rectified camera's
// frame, the bottom's plane at distance `bottom` (its normal tilted by
// tilt_deg about x); disparity noise of sigma_px.
Disparity hopper_disparity(const Rectification& r, double bottom, double depth, double wall_deg, double tilt_deg,
                           float sigma_px, std::uint32_t seed) {
  const double a = tilt_deg * M_PI / 180.0;
  const Eigen::Vector3d n(0, std::sin(a), -std::cos(a)), e2(0, std::cos(a), std::sin(a));
  const double c = -bottom, tan_w = std::tan(wall_deg * M_PI / 180.0), half = 0.3 * bottom * r.height / (2 * r.f);
  auto surface = [&](double u, double v) {  // height above the bottom
    const double d = std::max(std::fabs(u), std::fabs(v)) - half;
    return std::clamp(tan_w * d, 0.0, depth);
  };
  Disparity disp(r.width, r.height);
  std::mt19937 rng(seed);
  std::normal_distribution<float> noise(0.0f, sigma_px);
  constexpr int kBisections = 40;  // 10 m / 2^40: far below the noise, and cheap under the sanitizers
  for (int y = 0; y < r.height; ++y)
    for (int x = 0; x < r.width; ++x) {
      const double rx = (x - r.cx) / r.f, ry = (y - r.cy) / r.f;  // the ray (rx, ry, 1)
      const double rn = n.y() * ry + n.z(), r1 = rx, r2 = e2.y() * ry + e2.z();
      double lo = 0.1, hi = 10.0;  // the ray's depth: above the surface at lo, under it at hi
      for (int it = 0; it < kBisections; ++it) {
        const double t = 0.5 * (lo + hi);
        (t * rn - c > surface(t * r1, t * r2) ? lo : hi) = t;
      }
      disp.at(x, y) = static_cast<float>(r.f * r.baseline / lo) + noise(rng);
    }
  return disp;
}

// The reference of a hopper is its bottom, not its rim, whether the walls
// are shallow (their foot spreads along the bottom's edge) or steep.
TEST(MeasureVolume, AHopperIsReferencedToItsBottomAtEveryWallAngle) {
  const Rectification r = rig(480, 360, 300.0, 0.12);
  for (const double wall_deg : test::draws({45.0, 30.0, 65.0}))
    for (const std::uint32_t seed : test::draws({1u, 2u})) {
      const Disparity tare = hopper_disparity(r, 2.0, 0.3, wall_deg, 6.0, 0.04f, seed);
      const Disparity load = hopper_disparity(r, 2.0, 0.3, wall_deg, 6.0, 0.04f, seed + 100);
      const MeasureResult m = measure_volume(r, tare, load, MeasureParams{});
      EXPECT_NEAR(m.camera_height_m, 2.0, 0.002) << wall_deg << " deg, seed " << seed;  // 0.1 %
      EXPECT_NEAR(m.tilt_deg, 6.0, 0.5) << wall_deg << " deg, seed " << seed;
    }
}

}  // namespace
}  // namespace sw::core
