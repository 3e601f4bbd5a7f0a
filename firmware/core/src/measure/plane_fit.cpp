#include "sw/core/measure/plane_fit.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <cmath>
#include <random>

namespace sw::core {

bool least_squares_in_band(const std::vector<Eigen::Vector3d>& pts, double band, Plane3& plane) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  std::size_t m = 0;
  for (const auto& q : pts)
    if (std::fabs(plane.height_of(q)) < band) {
      mean += q;
      ++m;
    }
  if (m < 3) return false;
  mean /= static_cast<double>(m);
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& q : pts)
    if (std::fabs(plane.height_of(q)) < band) cov += (q - mean) * (q - mean).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
  Eigen::Vector3d nn = es.eigenvectors().col(0).normalized();
  if (nn.dot(plane.n) < 0) nn = -nn;
  plane.n = nn;
  plane.c = nn.dot(mean);
  return true;
}

bool fit_plane(const std::vector<Eigen::Vector3d>& pts, const std::vector<Eigen::Vector2i>& pixel,
               const PlaneFitParams& p, Plane3& out, std::vector<std::uint8_t>* inlier) {
  const std::size_t n = pts.size();
  if (n < 3 || pixel.size() != n) return false;
  const double min_cos = std::cos(p.max_tilt_deg * M_PI / 180.0);
  // grid of point indices, cells of neighbourhood_px
  const int cell = std::max(4, p.neighbourhood_px);
  int gw = 1, gh = 1;
  for (const auto& q : pixel) {
    gw = std::max(gw, q.x() / cell + 1);
    gh = std::max(gh, q.y() / cell + 1);
  }
  // Point indices by cell (ascending within a cell), in one flat array.
  const std::size_t cells = static_cast<std::size_t>(gw) * gh;
  auto cell_of = [&](std::size_t q) { return static_cast<std::size_t>(pixel[q].y() / cell) * gw + pixel[q].x() / cell; };
  std::vector<std::uint32_t> first(cells + 1, 0), members(n);
  for (std::size_t q = 0; q < n; ++q) ++first[cell_of(q) + 1];
  for (std::size_t c = 0; c < cells; ++c) first[c + 1] += first[c];
  {
    std::vector<std::uint32_t> fill(first.begin(), first.end() - 1);
    for (std::size_t q = 0; q < n; ++q) members[fill[cell_of(q)]++] = static_cast<std::uint32_t>(q);
  }
  std::mt19937 rng(p.seed);  // std::mt19937 is specified bit for bit: same planes on every platform
  const std::size_t stride = 1 + n / 20000;  // score on at most ~20k points
  // The scored points as separate coordinate arrays, so the count vectorises.
  std::vector<double> sx, sy, sz;
  std::vector<Eigen::Vector3d> sub;
  for (std::size_t q = 0; q < n; q += stride) {
    sx.push_back(pts[q].x());
    sy.push_back(pts[q].y());
    sz.push_back(pts[q].z());
    sub.push_back(pts[q]);
  }
  const std::size_t scored = sx.size();
  std::size_t best = 0;
  Plane3 cand, best_plane;
  for (int it = 0; it < p.iterations; ++it) {
    const std::size_t i = rng() % n;
    const std::size_t c = cell_of(i), g0 = first[c], gn = first[c + 1] - g0;
    if (gn < 3) continue;
    const std::size_t j = members[g0 + rng() % gn], k = members[g0 + rng() % gn];
    Eigen::Vector3d nn = (pts[j] - pts[i]).cross(pts[k] - pts[i]);
    if (nn.norm() < 1e-12) continue;
    nn.normalize();
    if (nn.z() > 0) nn = -nn;
    if (nn.dot(p.axis) < min_cos) continue;  // a wall, not a floor
    cand.n = nn;
    cand.c = nn.dot(pts[i]);
    std::size_t count = 0;
    const double nx = nn.x(), ny = nn.y(), nz = nn.z(), c0 = cand.c;
    for (std::size_t q = 0; q < scored; ++q) count += std::fabs(nx * sx[q] + ny * sy[q] + nz * sz[q] - c0) < p.inlier_m ? 1 : 0;
    if (count > best) {
      best = count;
      best_plane = cand;
    }
  }
  if (best < 3 || static_cast<double>(best) < p.min_inlier_fraction * static_cast<double>(scored)) return false;
  // Local optimisation (LO-RANSAC: Chum, Matas and Kittler, "Locally
  // optimized RANSAC", DAGM 2003): the best candidate comes from a local
  // triple whose normal scatters by about a degree at a far floor's noise
  // (24 px of a floor 1.6 m away are 3 cm). Least squares in a band that
  // narrows from kLocalBands[0] bands to one pulls it onto the whole floor
  // (on the scored points, then once on all);
  // one pass on the candidate's own inliers left a floor 1.6 m away 1.1
  // degrees off and 8 mm high (27 % of the floor in its band, 95 % in the
  // true plane's).
  static constexpr double kLocalBands[] = {3.0, 2.0, 1.5, 1.0, 1.0, 1.0};
  Plane3 plane = best_plane;
  for (const double w : kLocalBands)
    if (!least_squares_in_band(sub, w * p.inlier_m, plane)) break;
  least_squares_in_band(pts, p.inlier_m, plane);
  out = plane;
  if (inlier) {
    inlier->assign(n, 0);
    for (std::size_t q = 0; q < n; ++q) (*inlier)[q] = std::fabs(out.height_of(pts[q])) < p.inlier_m ? 1 : 0;
  }
  return true;
}

}  // namespace sw::core
