#include "sw/core/measure/plane_fit.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <cmath>
#include <random>

namespace sw::core {

namespace {

// Candidates are the least-squares planes of the points of one cell of
// neighbourhood_px: a triple of points 24 px apart on a floor 0.85 m away
// has a normal off by degrees at 0.1 px of disparity noise, and its band of
// 4 mm then holds only the few centimetres around it (the best of 400 such
// triples on a hopper's rim held 6 % of the view, a rim 16 degrees off; the
// rim is 22 %). A cell's hundred or so points make the normal a few times
// steadier; a cell across an edge gives a plane that scores low.
constexpr std::size_t kMinCellPoints = 8;

// Least-squares plane of pts[idx[0..m)], its normal towards the camera. False when degenerate.
bool cell_plane(const std::vector<Eigen::Vector3d>& pts, const std::uint32_t* idx, std::size_t m, Plane3& out) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < m; ++i) mean += pts[idx[i]];
  mean /= static_cast<double>(m);
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < m; ++i) cov += (pts[idx[i]] - mean) * (pts[idx[i]] - mean).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
  if (!(es.eigenvalues()(1) > 0)) return false;  // the points on a line
  Eigen::Vector3d nn = es.eigenvectors().col(0).normalized();
  if (nn.z() > 0) nn = -nn;
  out.n = nn;
  out.c = nn.dot(mean);
  return true;
}

// The scored subsample, also as separate coordinate arrays so the count vectorises.
struct ScoredPoints {
  std::vector<Eigen::Vector3d> pts;
  std::vector<double> x, y, z;
  void add(const Eigen::Vector3d& q) {
    pts.push_back(q);
    x.push_back(q.x());
    y.push_back(q.y());
    z.push_back(q.z());
  }
  [[nodiscard]] std::size_t count(const Plane3& pl, double band) const {
    std::size_t k = 0;
    const double nx = pl.n.x(), ny = pl.n.y(), nz = pl.n.z(), c0 = pl.c;
    for (std::size_t q = 0; q < x.size(); ++q) k += std::fabs(nx * x[q] + ny * y[q] + nz * z[q] - c0) < band ? 1 : 0;
    return k;
  }
};

// The local optimisation's bands, in inlier bands: one least-squares pass on
// a candidate's own inliers left a floor 1.6 m away 1.1 degrees off and 8 mm
// high (27 % of the floor in its band, 95 % in the true plane's).
constexpr double kLocalBands[] = {3.0, 2.0, 1.5, 1.0, 1.0, 1.0};

}  // namespace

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
  ScoredPoints sc;
  for (std::size_t q = 0; q < n; q += stride) sc.add(pts[q]);
  std::size_t best = 0;
  Plane3 best_plane;
  for (int it = 0; it < p.iterations; ++it) {
    const std::size_t c = cell_of(rng() % n), g0 = first[c], gn = first[c + 1] - g0;
    Plane3 cand;
    if (gn < kMinCellPoints || !cell_plane(pts, &members[g0], gn, cand)) continue;
    if (cand.n.dot(p.axis) < min_cos) continue;  // a wall, not a floor
    if (sc.count(cand, p.inlier_m) <= best) continue;
    // Local optimisation of every new best (LO-RANSAC: Chum, Matas and
    // Kittler, "Locally optimized RANSAC", DAGM 2003): least squares in a
    // band that narrows from kLocalBands[0] bands to one pulls a candidate
    // onto the whole of its plane; it is scored after that.
    for (const double w : kLocalBands)
      if (!least_squares_in_band(sc.pts, w * p.inlier_m, cand)) break;
    const std::size_t count = sc.count(cand, p.inlier_m);
    if (count > best && cand.n.dot(p.axis) >= min_cos) {
      best = count;
      best_plane = cand;
    }
  }
  if (best < 3 || static_cast<double>(best) < p.min_inlier_fraction * static_cast<double>(sc.pts.size())) return false;
  Plane3 plane = best_plane;
  least_squares_in_band(pts, p.inlier_m, plane);
  out = plane;
  if (inlier) {
    inlier->assign(n, 0);
    for (std::size_t q = 0; q < n; ++q) (*inlier)[q] = std::fabs(out.height_of(pts[q])) < p.inlier_m ? 1 : 0;
  }
  return true;
}

}  // namespace sw::core
