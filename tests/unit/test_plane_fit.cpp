#include <gtest/gtest.h>

#include "draws.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include <Eigen/Geometry>

#include "sw/core/measure/plane_fit.hpp"

namespace sw::core {
namespace {

// The points of a floor seen by a 1456x1088 camera (f 1450 px) at `dist`,
// tilted by `tilt_deg` about x and `roll_deg` about y, every second pixel
// as the volume's reference stage samples them: an undulation of a few
// millimetres (sinusoids half a metre long, as a cast slab's) and the depth
// noise of 0.05 px of disparity at a 0.14 m baseline.
struct Floor {
  std::vector<Eigen::Vector3d> pts;
  std::vector<Eigen::Vector2i> pix;
  Eigen::Vector3d n;
  double dist = 0;
};

Floor undulating_floor(double dist, double tilt_deg, double roll_deg, double undulation_m, std::uint32_t seed) {
  constexpr int kW = 1456, kH = 1088;
  constexpr double kF = 1450, kB = 0.14, kSigmaPx = 0.05;
  const double a = tilt_deg * M_PI / 180, b = roll_deg * M_PI / 180;
  Floor fl;
  fl.n = Eigen::Vector3d(std::sin(b), std::sin(a) * std::cos(b), -std::cos(a) * std::cos(b)).normalized();
  fl.dist = dist;
  const Eigen::Vector3d e1 = Eigen::Vector3d::UnitX().cross(fl.n).cross(fl.n).normalized();
  const Eigen::Vector3d e2 = fl.n.cross(e1);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> phase(0, 2 * M_PI);
  const double p1 = phase(rng), p2 = phase(rng), p3 = phase(rng);
  std::normal_distribution<double> noise(0, 1);
  for (int y = 0; y < kH; y += 2)
    for (int x = 0; x < kW; x += 2) {
      const Eigen::Vector3d ray((x - kW / 2.0) / kF, (y - kH / 2.0) / kF, 1);
      double t = dist / -fl.n.dot(ray);  // on the mean plane, then the undulation along the normal
      const Eigen::Vector3d P0 = t * ray;
      const double u = e1.dot(P0), v = e2.dot(P0);
      const double h = undulation_m * (std::sin(2 * M_PI * u / 0.55 + p1) + std::sin(2 * M_PI * v / 0.45 + p2) +
                                       0.5 * std::sin(2 * M_PI * (u + v) / 0.3 + p3)) / 1.5;
      t = (dist - h) / -fl.n.dot(ray);
      const double z = t * ray.z(), d = kF * kB / z + kSigmaPx * noise(rng);
      fl.pts.push_back((kF * kB / d) * ray);
      fl.pix.emplace_back(x, y);
    }
  return fl;
}

// RANSAC's candidates come from triples within 24 px: at 1.6 m their normals
// scatter by a degree or two, and a single least-squares pass on the best
// one's inliers stays near it (a 1.6 m floor read 8 mm high, 1.1 degrees
// off). The narrowing band takes it onto the whole floor.
TEST(PlaneFit, AFarUndulatingFloorIsFoundWhole) {
  for (const std::uint32_t seed : test::draws({1u, 2u, 3u})) {
    const Floor fl = undulating_floor(1.6, 9.7, 3.5, 0.002, seed);
    PlaneFitParams p;
    Plane3 plane;
    ASSERT_TRUE(fit_plane(fl.pts, fl.pix, p, plane));
    EXPECT_NEAR(plane.distance_to_camera(), fl.dist, 0.0016) << "seed " << seed;  // 0.1 %
    EXPECT_GT(plane.n.dot(fl.n), std::cos(0.2 * M_PI / 180)) << "seed " << seed;
  }
}

TEST(PlaneFit, LeastSquaresInABandIgnoresWhatIsOutsideIt) {
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < 50; ++i)
    for (int j = 0; j < 50; ++j) {
      pts.emplace_back(0.02 * i, 0.02 * j, 2.0);           // the plane z = 2
      if (i < 10) pts.emplace_back(0.02 * i, 0.02 * j, 1.9);  // a shelf 10 cm nearer
    }
  Plane3 plane;
  plane.n = Eigen::Vector3d(0.01, 0, -1).normalized();
  plane.c = -2.0;
  ASSERT_TRUE(least_squares_in_band(pts, 0.02, plane));
  EXPECT_NEAR(plane.distance_to_camera(), 2.0, 1e-9);
  EXPECT_NEAR(plane.n.z(), -1.0, 1e-9);
  Plane3 far;
  far.c = -5.0;
  EXPECT_FALSE(least_squares_in_band(pts, 0.02, far));
  EXPECT_EQ(far.c, -5.0);
}

// A hopper close under the box, every second pixel of a 1456x1088 camera
// (f 1450 px, baseline 0.107 m): its bottom `bottom` m away (normal tilted by
// tilt_deg about x), half `half` m wide, walls at wall_deg up to a rim
// platform `depth` above the bottom. The disparity's error is sigma_px,
// correlated over kGrain px as a matcher's aggregation makes it (bilinear
// between independent values kGrain apart).
std::vector<Eigen::Vector3d> hopper_points(double bottom, double half, double depth, double wall_deg, double tilt_deg,
                                           double sigma_px, std::uint32_t seed, std::vector<Eigen::Vector2i>& pix) {
  constexpr int kW = 1456, kH = 1088;
  constexpr double kF = 1450, kB = 0.107;
  constexpr int kBisections = 30;  // 10 m / 2^30: far below the noise
  constexpr int kGrain = 8;
  const double a = tilt_deg * M_PI / 180, tan_w = std::tan(wall_deg * M_PI / 180);
  const Eigen::Vector3d n(0, std::sin(a), -std::cos(a)), e2(0, std::cos(a), std::sin(a));
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0, sigma_px);
  const int gw = kW / kGrain + 2, gh = kH / kGrain + 2;
  std::vector<double> g(static_cast<std::size_t>(gw) * gh);
  for (auto& e : g) e = noise(rng);
  auto err = [&](int x, int y) {
    const int i = x / kGrain, j = y / kGrain;
    const double fx = (x % kGrain) / double(kGrain), fy = (y % kGrain) / double(kGrain);
    auto at = [&](int u, int v) { return g[static_cast<std::size_t>(v) * gw + u]; };
    return (1 - fy) * ((1 - fx) * at(i, j) + fx * at(i + 1, j)) + fy * ((1 - fx) * at(i, j + 1) + fx * at(i + 1, j + 1));
  };
  std::vector<Eigen::Vector3d> pts;
  for (int y = 0; y < kH; y += 2)
    for (int x = 0; x < kW; x += 2) {
      const Eigen::Vector3d ray((x - kW / 2.0) / kF, (y - kH / 2.0) / kF, 1);
      double lo = 0.1, hi = 10.0;  // the ray's depth: above the surface at lo, under it at hi
      for (int it = 0; it < kBisections; ++it) {
        const double t = 0.5 * (lo + hi), u = t * ray.x(), v = t * e2.dot(ray);
        const double above = std::clamp(tan_w * (std::max(std::fabs(u), std::fabs(v)) - half), 0.0, depth);
        (t * n.dot(ray) + bottom > above ? lo : hi) = t;
      }
      const double d = kF * kB / lo + err(x, y);
      pts.push_back((kF * kB / d) * ray);
      pix.emplace_back(x, y);
    }
  return pts;
}

// The best plane of a near hopper's tare is its rim platform (a fifth of the
// view; the bottom a seventh). Candidates from three points 24 px apart
// scatter by degrees at 0.85 m: the best of them held 6 % of the view and
// lay 16 degrees off the rim.
TEST(PlaneFit, TheRimOfANearHopperIsFoundWhole) {
  std::vector<Eigen::Vector2i> pix;
  const double bottom = 0.94, depth = 0.134, tilt = 6.0;
  const auto pts = hopper_points(bottom, 0.15, depth, 43.0, tilt, 0.5, 7, pix);
  for (const std::uint32_t seed : test::draws({1u, 2u, 3u, 4u, 5u, 6u, 7u, 8u, 9u, 10u, 11u, 12u})) {  // the candidates' draw
    PlaneFitParams p;
    p.seed = seed;
    Plane3 plane;
    ASSERT_TRUE(fit_plane(pts, pix, p, plane));
    EXPECT_NEAR(plane.distance_to_camera(), bottom - depth, 0.002) << "seed " << seed;
    EXPECT_NEAR(std::acos(-plane.n.z()) * 180 / M_PI, tilt, 0.3) << "seed " << seed;
  }
}

}  // namespace
}  // namespace sw::core
