#include "sw/core/measure/volume.hpp"

#include <opencv2/imgproc.hpp>

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <unordered_map>
#include <vector>

#include "sw/core/error.hpp"

namespace sw::core {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr double kMaxHeightSigmaPx = 3.25;
constexpr double kPlaneInlierPx = 0.3;    // the plane fit's inlier band in disparity (see reference_stage)
// The prism cross-check's points: its Delaunay triangulation of 12000 took
// 40 ms at 1.6 MP, beside an integral of 15; 6000 keep it a check of the
// integral within its prism_rel_u (see prism_volume).
constexpr double kMaxPrismPoints = 6000;

std::chrono::steady_clock::time_point stamp(MeasureResult& r, const char* name, std::chrono::steady_clock::time_point t0) {
  const auto now = std::chrono::steady_clock::now();
  r.times.emplace_back(name, std::chrono::duration<double, std::milli>(now - t0).count());
  return now;
}

}  // namespace

double otsu_threshold(const std::vector<float>& values, double lo, double hi, int bins) {
  if (values.empty() || hi <= lo) return lo;
  std::vector<double> hist(static_cast<std::size_t>(bins), 0.0);
  for (float v : values) {
    const int b = std::clamp(static_cast<int>((v - lo) / (hi - lo) * bins), 0, bins - 1);
    hist[static_cast<std::size_t>(b)] += 1;
  }
  double total = 0, sum = 0;
  for (int b = 0; b < bins; ++b) {
    total += hist[static_cast<std::size_t>(b)];
    sum += b * hist[static_cast<std::size_t>(b)];
  }
  double w0 = 0, s0 = 0, best = -1;
  int best_b = 0;
  for (int b = 0; b < bins - 1; ++b) {
    w0 += hist[static_cast<std::size_t>(b)];
    s0 += b * hist[static_cast<std::size_t>(b)];
    const double w1 = total - w0;
    if (w0 <= 0 || w1 <= 0) continue;
    const double m0 = s0 / w0, m1 = (sum - s0) / w1;
    const double between = w0 * w1 * (m0 - m1) * (m0 - m1);
    if (between > best) {
      best = between;
      best_b = b;
    }
  }
  return lo + (best_b + 1.0) * (hi - lo) / bins;
}

void mask_unseen(Disparity& disp, const Gray8& outside_left, const Gray8& outside_right, int border, int min_disp) {
  const int W = disp.width(), H = disp.height();
  for (int y = 0; y < H; ++y) {
    float* d = disp.row(y);
    if (y < border || y >= H - border) {
      std::fill_n(d, W, kInf);
      continue;
    }
    const std::uint8_t* ol = outside_left.row(y);
    const std::uint8_t* orr = outside_right.row(y);
    for (int x = 0; x < W; ++x) {
      if (x < border || x >= W - border || x - min_disp < border || ol[x]) {
        d[x] = kInf;
        continue;
      }
      if (!std::isfinite(d[x])) continue;
      // floor(x - d) without the library call: truncation, one down for
      // negatives that were not whole
      const float u = static_cast<float>(x) - d[x];
      int xr = static_cast<int>(u);
      if (static_cast<float>(xr) > u) --xr;
      if (xr < border || xr + 1 >= W || orr[xr] || orr[xr + 1]) d[x] = kInf;
    }
  }
}

void fill_invalid(Plane<float>& map) {
  const int W = map.width(), H = map.height();
  if (W <= 1 && H <= 1) return;
  // pull: valid-weighted 2x2 averages
  Plane<float> coarse((W + 1) / 2, (H + 1) / 2);
  bool any_invalid = false;
  for (int y = 0; y < coarse.height(); ++y)
    for (int x = 0; x < coarse.width(); ++x) {
      double s = 0;
      int n = 0;
      for (int dy = 0; dy < 2; ++dy)
        for (int dx = 0; dx < 2; ++dx) {
          const int xx = 2 * x + dx, yy = 2 * y + dy;
          if (xx < W && yy < H && std::isfinite(map.at(xx, yy))) {
            s += map.at(xx, yy);
            ++n;
          }
        }
      coarse.at(x, y) = n ? static_cast<float>(s / n) : kInf;
      any_invalid |= n == 0;
    }
  if (any_invalid) {
    bool any_valid = false;
    for (int y = 0; y < coarse.height() && !any_valid; ++y)
      for (int x = 0; x < coarse.width(); ++x)
        if (std::isfinite(coarse.at(x, y))) {
          any_valid = true;
          break;
        }
    if (!any_valid) return;
    fill_invalid(coarse);
  }
  // push: invalid pixels take the bilinear value of the coarser level
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      if (std::isfinite(map.at(x, y))) continue;
      const double cx = std::clamp((x - 0.5) / 2.0, 0.0, coarse.width() - 1.0);
      const double cy = std::clamp((y - 0.5) / 2.0, 0.0, coarse.height() - 1.0);
      const int x0 = static_cast<int>(cx), y0 = static_cast<int>(cy);
      const int x1 = std::min(x0 + 1, coarse.width() - 1), y1 = std::min(y0 + 1, coarse.height() - 1);
      const double ax = cx - x0, ay = cy - y0;
      map.at(x, y) = static_cast<float>((1 - ay) * ((1 - ax) * coarse.at(x0, y0) + ax * coarse.at(x1, y0)) +
                                        ay * ((1 - ax) * coarse.at(x0, y1) + ax * coarse.at(x1, y1)));
    }
}


namespace {

double root_sum_sq(double a, double b) { return std::sqrt(a * a + b * b); }

Eigen::Vector3d ray_of(const Rectification& rect, int x, int y) {
  return {(x - rect.cx) / rect.f, (y - rect.cy) / rect.f, 1.0};
}

// The declared reference is the lowest extensive plane facing the camera:
// the floor, or a hopper's bottom, not its rim. The points more than three
// inlier bands under the best plane are binned by their height along its
// normal (bins one band wide); the lowest three adjacent bins that hold
// kLowerPlaneShare of the view (the share the best plane itself needs),
// moved up to the fullest such triple nearby, locate a plane parallel to
// the best one. That plane is then fitted to the points within one band of
// it (least squares for the normal, the median for the offset: the foot of
// the walls lies all above a small bottom), kRefits times on every
// kRefitStride-th point (each refit takes the plane further off the walls;
// three left a bottom 2.12 m away 0.5 % high, eight 0.13 %), and kept when it
// stays within 5 degrees of parallel (a hopper's bottom is built
// parallel to its rim). Repeated while one is found. A free RANSAC fit of
// the lower plane was rejected: its candidates come from local triples
// whose normals scatter by degrees at a far bottom's noise, and the one that
// collected most points leaned into the foot of a wall (a hopper's bottom
// 2.07 m away read 1.3 cm high, 3 degrees off).
constexpr double kLowerPlaneShare = 0.02;
constexpr double kLowerPlaneCos = 0.99619469809174553;  // cos 5 degrees (a literal: libm's last bit differs by platform)
constexpr int kRefits = 8;
constexpr std::size_t kRefitStride = 4;  // the refits on every 4th point: ~100k at 1.6 MP

// Median of the heights within `band` of `centre`; `centre` when none is.
double median_near(std::vector<double> h, double centre, double band) {
  h.erase(std::remove_if(h.begin(), h.end(), [&](double v) { return std::fabs(v - centre) >= band; }), h.end());
  if (h.empty()) return centre;
  std::nth_element(h.begin(), h.begin() + static_cast<std::ptrdiff_t>(h.size() / 2), h.end());
  return h[h.size() / 2];
}

// `plane` fitted to the points within `band` of it: least squares for the
// normal, the median for the offset. False when fewer than 3 points are.
bool refit_in_band(const std::vector<Eigen::Vector3d>& pts, double band, Plane3& plane) {
  const Plane3 before = plane;
  if (!least_squares_in_band(pts, band, plane)) return false;
  std::vector<double> off;
  for (const auto& q : pts)
    if (std::fabs(before.height_of(q)) < band) off.push_back(plane.n.dot(q));
  plane.c = median_near(std::move(off), 0.0, std::numeric_limits<double>::infinity());
  return true;
}

void lowest_plane(const std::vector<Eigen::Vector3d>& pts, const PlaneFitParams& pp, Plane3& plane) {
  std::vector<Eigen::Vector3d> sub;
  for (std::size_t i = 0; i < pts.size(); i += kRefitStride) sub.push_back(pts[i]);
  const double need = kLowerPlaneShare * static_cast<double>(pts.size()), band = pp.inlier_m;
  const Eigen::Vector3d best_n = plane.n;  // every lower plane within 5 degrees of the best one, not of the last
  for (int level = 0; level < 3; ++level) {
    // points under the plane, but not further under it than the camera is above it
    std::vector<double> h;
    for (const auto& q : pts) {
      const double v = plane.height_of(q);
      if (v < -3 * band && v > plane.c) h.push_back(v);
    }
    if (static_cast<double>(h.size()) < need) return;
    const double lo = *std::min_element(h.begin(), h.end());
    const int nb = static_cast<int>((-3 * band - lo) / band) + 1;
    std::vector<double> count(static_cast<std::size_t>(nb) + 2, 0.0);  // one empty bin each side
    for (const double v : h) count[static_cast<std::size_t>(std::min(nb - 1, static_cast<int>((v - lo) / band))) + 1] += 1;
    auto slab = [&](int i) { return count[i - 1] + count[i] + count[i + 1]; };
    int i = 1;
    while (i <= nb && slab(i) < need) ++i;
    if (i > nb) return;
    while (i < nb && slab(i + 1) >= slab(i)) ++i;
    if (i >= nb - 1) return;  // no peak: the tail of the plane above, not a plane of its own
    Plane3 lower = plane;
    lower.c = plane.c + median_near(std::move(h), lo + (i - 0.5) * band, band);
    for (int k = 0; k < kRefits; ++k)
      if (!refit_in_band(sub, band, lower)) return;
    if (lower.n.dot(best_n) < kLowerPlaneCos) return;
    plane = lower;
  }
}

// Reference plane: fitted to the tare, or to the floor around the material;
// the tare's holes filled meanwhile. Throws when it cannot be found.
void reference_stage(const Rectification& rect, const Plane<float>& src, bool has_tare, const MeasureParams& p,
                     Executor& ex, Plane<float>& z_ref, MeasureResult& r) {
  const int W = src.width(), H = src.height();
  std::vector<Eigen::Vector3d> pts;
  std::vector<Eigen::Vector2i> pix;
  long valid = 0;
  for (int y = 0; y < H; y += 2)
    for (int x = 0; x < W; x += 2) {
      const float z = src.at(x, y);
      if (!std::isfinite(z)) continue;
      ++valid;
      pts.push_back(static_cast<double>(z) * ray_of(rect, x, y));
      pix.emplace_back(x, y);
    }
  const double seen = p.view_fraction * 0.25 * W * H;
  if (static_cast<double>(valid) < p.min_valid_fraction * seen)
    throw Error(ErrorCode::kNoTexture, std::string("too little of the ") + (has_tare ? "tare" : "load") +
                                           " view has a disparity (" + std::to_string(100.0 * static_cast<double>(valid) / seen) +
                                           " %): textureless, dark or out of range");
  // The inlier band: at least the schema's, and 0.3 px of disparity at the
  // reference's median depth (a fixed 4 mm is less than the noise at 2.5 m).
  PlaneFitParams pp = p.plane;
  {
    std::vector<double> zs;
    for (std::size_t i = 0; i < pts.size(); i += 1 + pts.size() / 4096) zs.push_back(pts[i].z());
    if (!zs.empty()) {
      std::nth_element(zs.begin(), zs.begin() + static_cast<std::ptrdiff_t>(zs.size() / 2), zs.end());
      const double z = zs[zs.size() / 2];
      pp.inlier_m = std::max(pp.inlier_m, kPlaneInlierPx * z * z / (rect.f * rect.baseline));
    }
  }
  bool found = false;
  ex.run(2, [&](int k) {
    if (k == 0)
      found = fit_plane(pts, pix, pp, r.floor);
    else if (has_tare)
      fill_invalid(z_ref);
  });
  if (!found) throw Error(ErrorCode::kNoTexture, "no floor plane found in the reference view");
  lowest_plane(pts, pp, r.floor);
  r.camera_height_m = r.floor.distance_to_camera();
  r.tilt_deg = std::acos(std::clamp(-r.floor.n.z(), -1.0, 1.0)) * 180.0 / M_PI;
  r.reference = has_tare ? "the lowest extensive plane of the tare (the floor, or a hopper's bottom)"
                         : "the plane of the floor around the material";
  if (!has_tare)
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) z_ref.at(x, y) = static_cast<float>(r.floor.c / r.floor.n.dot(ray_of(rect, x, y)));
}

// The load's height over the reference along the plane's normal, pixel for
// pixel (+inf where the load has no depth); the load's depth is cleared
// outside the measurable area. Two halves of the rows side by side.
struct HeightCounts {
  long measurable_px = 0, valid_px = 0;
};

HeightCounts heights_over_reference(const Rectification& rect, const Plane3& floor, const Gray8& measurable,
                                    const Plane<float>& z_ref, Executor& ex, Plane<float>& z_load, Plane<float>& height) {
  const int W = z_load.width(), H = z_load.height();
  HeightCounts half[2];
  ex.run(2, [&](int k) {
    HeightCounts& c = half[k];
    for (int y = k * H / 2; y < (k + 1) * H / 2; ++y) {
      const double row = floor.n.y() * (y - rect.cy) / rect.f + floor.n.z(), step = floor.n.x() / rect.f;  // n . ray
      for (int x = 0; x < W; ++x) {
        c.measurable_px += measurable.at(x, y);
        if (!measurable.at(x, y)) z_load.at(x, y) = kInf;
        const float zl = z_load.at(x, y);
        if (!std::isfinite(zl)) {
          height.at(x, y) = kInf;
          continue;
        }
        ++c.valid_px;
        height.at(x, y) = static_cast<float>((row + step * (x - rect.cx)) * (zl - z_ref.at(x, y)));
      }
    }
  });
  return {half[0].measurable_px + half[1].measurable_px, half[0].valid_px + half[1].valid_px};
}

// The load's depth with its holes filled over the region's bounding box and
// kFillMarginPx around it, which is all that the integral, the tare grid
// and the maximum read (+inf elsewhere): push-pull over the whole frame
// took 18 ms at 1.6 MP for the few holes of a pile.
constexpr int kFillMarginPx = 16;

Plane<float> filled_around(const Plane<float>& z_load, const Gray8& region) {
  const int W = z_load.width(), H = z_load.height();
  int x0 = W, y0 = H, x1 = -1, y1 = -1;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x)
      if (region.at(x, y)) {
        x0 = std::min(x0, x);
        x1 = std::max(x1, x);
        y0 = std::min(y0, y);
        y1 = std::max(y1, y);
      }
  Plane<float> out(W, H);
  out.fill(kInf);
  if (x1 < 0) return out;
  x0 = std::max(0, x0 - kFillMarginPx);
  y0 = std::max(0, y0 - kFillMarginPx);
  x1 = std::min(W - 1, x1 + kFillMarginPx);
  y1 = std::min(H - 1, y1 + kFillMarginPx);
  Plane<float> crop(x1 - x0 + 1, y1 - y0 + 1);
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x) crop.at(x - x0, y - y0) = z_load.at(x, y);
  fill_invalid(crop);
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x) out.at(x, y) = crop.at(x - x0, y - y0);
  return out;
}

// The unmeasured part of the reference plane in view, m^2 (n . ray linear along a row).
double unmeasured_area(const Rectification& rect, const Gray8& measurable, const Plane3& floor) {
  double a = 0;
  for (int y = 0; y < measurable.height(); ++y) {
    const double row = floor.n.y() * (y - rect.cy) / rect.f + floor.n.z(), step = floor.n.x() / rect.f;
    for (int x = 0; x < measurable.width(); ++x) {
      if (measurable.at(x, y)) continue;
      const double nr = row + step * (x - rect.cx);
      const double z = floor.c / nr;
      if (z > 0) a += z * z / std::fabs(nr);
    }
  }
  return a / (rect.f * rect.f);
}

// The tare's height above the plane on a grid in plane coordinates, under
// the material only (so that each load point's height is taken vertically
// above the tare under it; along the ray it would differ on sloped walls).
struct TareGrid {
  Eigen::Vector3d e1, e2;
  double x0 = 0, y0 = 0, cell = 1;
  Plane<float> h;
  [[nodiscard]] double at(double px, double py) const {
    const int gw = h.width(), gh = h.height();
    const double u = std::clamp((px - x0) / cell - 0.5, 0.0, gw - 1.001), v = std::clamp((py - y0) / cell - 0.5, 0.0, gh - 1.001);
    const int i = static_cast<int>(u), j = static_cast<int>(v);
    const double a = u - i, b = v - j;
    return (1 - b) * ((1 - a) * h.at(i, j) + a * h.at(i + 1, j)) + b * ((1 - a) * h.at(i, j + 1) + a * h.at(i + 1, j + 1));
  }
};

TareGrid tare_grid(const Rectification& rect, const Plane3& floor, const Gray8& region, const Plane<float>& z_filled,
                   const Plane<float>& z_ref, double camera_height) {
  const int W = region.width(), H = region.height();
  TareGrid g;
  g.e1 = (Eigen::Vector3d::UnitX() - floor.n * floor.n.x()).normalized();
  g.e2 = floor.n.cross(g.e1);
  g.cell = 2.0 * camera_height / rect.f;
  // bounded by the load points of the region plus 4 cells (a few far-off
  // tare depths would stretch a grid over the whole view over hectares)
  double gx0 = 1e9, gy0 = 1e9, gx1 = -1e9, gy1 = -1e9;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      if (!region.at(x, y)) continue;
      const Eigen::Vector3d P = static_cast<double>(z_filled.at(x, y)) * ray_of(rect, x, y);
      gx0 = std::min(gx0, g.e1.dot(P));
      gx1 = std::max(gx1, g.e1.dot(P));
      gy0 = std::min(gy0, g.e2.dot(P));
      gy1 = std::max(gy1, g.e2.dot(P));
    }
  g.x0 = gx0 - 4 * g.cell;
  g.y0 = gy0 - 4 * g.cell;
  const int gw = std::max(2, static_cast<int>((gx1 + 4 * g.cell - g.x0) / g.cell) + 2);
  const int gh = std::max(2, static_cast<int>((gy1 + 4 * g.cell - g.y0) / g.cell) + 2);
  Plane<float> n(gw, gh);
  g.h.reset(gw, gh);
  g.h.fill(0.0f);
  n.fill(0.0f);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const Eigen::Vector3d Pr = static_cast<double>(z_ref.at(x, y)) * ray_of(rect, x, y);
      const int gi = static_cast<int>((g.e1.dot(Pr) - g.x0) / g.cell), gj = static_cast<int>((g.e2.dot(Pr) - g.y0) / g.cell);
      if (gi < 0 || gj < 0 || gi >= gw || gj >= gh) continue;
      g.h.at(gi, gj) += static_cast<float>(floor.height_of(Pr));
      n.at(gi, gj) += 1.0f;
    }
  for (int j = 0; j < gh; ++j)
    for (int i = 0; i < gw; ++i) g.h.at(i, j) = n.at(i, j) > 0 ? g.h.at(i, j) / n.at(i, j) : kInf;
  fill_invalid(g.h);
  return g;
}

// The frustum integral over the region and what the uncertainty needs of it.
struct Integral {
  double volume = 0, area = 0, filled_volume = 0;
  double sum_zl4 = 0, sum_zr4 = 0, sum_zl4_sq = 0;  // sensitivities to disparity errors
};

Integral integrate(const Rectification& rect, const Plane3& floor, const Region& reg, const Plane<float>& z_load,
                   const Plane<float>& z_filled, const Plane<float>& z_ref) {
  Integral s;
  const double f = rect.f;
  for (int y = 0; y < reg.region.height(); ++y)
    for (int x = 0; x < reg.region.width(); ++x) {
      if (!reg.region.at(x, y)) continue;
      const double zr = z_ref.at(x, y), zl = z_filled.at(x, y);
      const double v = zr * zr * zr - zl * zl * zl;
      s.volume += v;
      if (!std::isfinite(z_load.at(x, y))) s.filled_volume += v;
      const double zl4 = zl * zl * zl * zl, zr4 = zr * zr * zr * zr;
      s.sum_zl4 += zl4;
      s.sum_zr4 += zr4;
      s.sum_zl4_sq += zl4 * zl4;
      if (reg.core.at(x, y)) s.area += zr * zr / std::fabs(floor.n.dot(ray_of(rect, x, y)));
    }
  s.volume /= 3.0 * f * f;
  s.filled_volume /= 3.0 * f * f;
  s.area /= f * f;
  return s;
}

// Robust maximum of the vertical thickness above the tare, after a
// normalised Gaussian of kMaxHeightSigmaPx over the region: the maximum of
// raw values is biased upwards by the apex's disparity noise (+1..6 % on
// the catalogue), more smoothing rounds the apex down; 3.25 px balances
// the two on the catalogue (all 12 within 0.95 %; 3 px: the fine stones
// +1.04 %; 4.5 px, which balanced the noisier matches of a globally
// normalised refinement, left the small piles 1.39 % low).
double max_height(const Rectification& rect, const Plane3& floor, const Region& reg, const Plane<float>& z_filled,
                  const TareGrid& g) {
  const int W = reg.region.width(), H = reg.region.height();
  cv::Mat core(H, W, CV_8U);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) core.at<std::uint8_t>(y, x) = reg.core.at(x, y) ? 255 : 0;
  const cv::Rect box = cv::boundingRect(core) & cv::Rect(0, 0, W, H);
  const cv::Rect roi = cv::Rect(box.x - 14, box.y - 14, box.width + 28, box.height + 28) & cv::Rect(0, 0, W, H);
  cv::Mat hm(roi.height, roi.width, CV_32F, cv::Scalar(0)), w(roi.height, roi.width, CV_32F, cv::Scalar(0));
  for (int y = roi.y; y < roi.y + roi.height; ++y)
    for (int x = roi.x; x < roi.x + roi.width; ++x) {
      if (!reg.region.at(x, y)) continue;
      const Eigen::Vector3d P = static_cast<double>(z_filled.at(x, y)) * ray_of(rect, x, y);
      hm.at<float>(y - roi.y, x - roi.x) = static_cast<float>(floor.height_of(P) - g.at(g.e1.dot(P), g.e2.dot(P)));
      w.at<float>(y - roi.y, x - roi.x) = 1.0f;
    }
  if (roi.width >= 5 && roi.height >= 5) {
    cv::GaussianBlur(hm, hm, {0, 0}, kMaxHeightSigmaPx);
    cv::GaussianBlur(w, w, {0, 0}, kMaxHeightSigmaPx);
    cv::divide(hm, cv::max(w, 1e-6), hm);
  }
  double hmax = 0;
  for (int y = roi.y; y < roi.y + roi.height; ++y)
    for (int x = roi.x; x < roi.x + roi.width; ++x)
      if (reg.core.at(x, y)) hmax = std::max(hmax, static_cast<double>(hm.at<float>(y - roi.y, x - roi.x)));
  return hmax;
}

// Cross-check: prisms over a Delaunay triangulation of the measured points
// projected on the reference plane (the weighing paper's method); triangles
// longer than prism_max_edge point spacings at their own depth bridge a gap
// and are dropped.
double prism_volume(const Rectification& rect, const Plane3& floor, const Region& reg, const Plane<float>& z_load,
                    const TareGrid& g, const MeasureParams& p) {
  struct Pt {
    double x, y, h, z;  // plane coordinates, height, depth (for the local GSD)
  };
  std::vector<Pt> pts;
  double minx = 1e9, miny = 1e9, maxx = -1e9, maxy = -1e9;
  // at least prism_stride, wider on large regions: at most ~kMaxPrismPoints
  // points (the triangulation's cost grows faster than its accuracy)
  const int s = std::max({1, p.prism_stride, static_cast<int>(std::ceil(std::sqrt(static_cast<double>(reg.region_px) / kMaxPrismPoints)))});
  for (int y = 0; y < reg.region.height(); y += s)
    for (int x = 0; x < reg.region.width(); x += s) {
      if (!reg.region.at(x, y) || !std::isfinite(z_load.at(x, y))) continue;
      const Eigen::Vector3d P = static_cast<double>(z_load.at(x, y)) * ray_of(rect, x, y);
      const double px = g.e1.dot(P), py = g.e2.dot(P);
      pts.push_back({px, py, floor.height_of(P) - g.at(px, py), P.z()});
      minx = std::min(minx, px);
      maxx = std::max(maxx, px);
      miny = std::min(miny, py);
      maxy = std::max(maxy, py);
    }
  if (pts.size() < 3) return 0;
  const double edge_per_m = p.prism_max_edge * s / rect.f;
  // Subdiv2D wants float coordinates in a rectangle: millimetres from the box
  const double scale = 1000.0;
  cv::Subdiv2D sub(cv::Rect(-2, -2, static_cast<int>((maxx - minx) * scale) + 5, static_cast<int>((maxy - miny) * scale) + 5));
  // corners are mapped back to their points by the exact coordinates they
  // were inserted with (a point landing on an earlier one is that one)
  auto key = [](float x, float y) {
    std::uint32_t a, b;
    std::memcpy(&a, &x, 4);
    std::memcpy(&b, &y, 4);
    return std::uint64_t{a} << 32 | b;
  };
  std::unordered_map<std::uint64_t, int> index;
  index.reserve(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const cv::Point2f q(static_cast<float>((pts[i].x - minx) * scale), static_cast<float>((pts[i].y - miny) * scale));
    sub.insert(q);
    index.emplace(key(q.x, q.y), static_cast<int>(i));
  }
  std::vector<cv::Vec6f> tris;
  sub.getTriangleList(tris);  // only triangles inside the rectangle: none touches the virtual frame
  double pv = 0;
  for (const auto& t : tris) {
    int id[3];
    bool ok = true;
    for (int k = 0; k < 3 && ok; ++k) {
      const auto it = index.find(key(t[2 * k], t[2 * k + 1]));
      ok = it != index.end();
      id[k] = ok ? it->second : 0;
    }
    if (!ok) continue;
    const Pt &a = pts[static_cast<std::size_t>(id[0])], &b = pts[static_cast<std::size_t>(id[1])], &c = pts[static_cast<std::size_t>(id[2])];
    const double l1 = std::hypot(a.x - b.x, a.y - b.y), l2 = std::hypot(b.x - c.x, b.y - c.y), l3 = std::hypot(c.x - a.x, c.y - a.y);
    if (std::max({l1, l2, l3}) > edge_per_m * std::max({a.z, b.z, c.z})) continue;
    const double ar = 0.5 * std::fabs((b.x - a.x) * (c.y - a.y) - (c.x - a.x) * (b.y - a.y));
    pv += ar * (a.h + b.h + c.h) / 3.0;  // the exact prism under a planar top
  }
  return pv;
}

// Height (m, along the normal) at which pixel (x, y) crosses the region's
// low threshold: fB/z_l - fB/z_r = low_px.
double threshold_height(const Rectification& rect, const Plane3& floor, double zr, double low_px, int x, int y) {
  const double fb = rect.f * rect.baseline;
  const double zl = fb / (fb / zr + low_px);
  return std::fabs(floor.n.dot(ray_of(rect, x, y))) * (zr - zl);
}

// What lies past an unmeasured edge of the region: the material beyond it,
// bounded by a slope at the shallowest angle of repose from the edge's
// height h, h^2 / (2 tan a) per metre of edge.
double unmeasured_edge_bound(const Rectification& rect, const Contact& c, const Plane<float>& height,
                             const Plane<float>& z_ref, const MeasureParams& p) {
  const double tan_a = p.shallowest_repose_slope;
  double v = 0;
  for (const auto& [x, y] : c.contact) {
    const float h = height.at(x, y);  // measured heights only: the contact's own pixel
    if (!std::isfinite(h) || h <= 0) continue;
    v += static_cast<double>(h) * h / (2 * tan_a) * (z_ref.at(x, y) / rect.f);
  }
  return v;
}

Uncertainty volume_uncertainty(const Rectification& rect, const Integral& s, double skirt_m3, double skirt_edge_m3,
                               double unmeasured_m3, const NoiseFloor& nf, const MeasureParams& p) {
  const double k = 1.0 / (rect.f * rect.f * rect.f * rect.baseline);  // dV/dd = z^4 / (f^2 f B)
  const double sqrt3 = std::sqrt(3.0);
  Uncertainty u;
  add_component(u, "disparity_noise", nf.sigma_raw_px * std::sqrt(p.noise_corr_px * p.noise_corr_px * s.sum_zl4_sq) * k);
  // sqrt(a^2 + b^2), not std::hypot: glibc's hypot takes another path where
  // FMA is fast (aarch64) and the last bit differs from x86-64's
  add_component(u, "subpixel_bias", p.subpixel_bias_px / sqrt3 * root_sum_sq(s.sum_zl4, s.sum_zr4) * k);
  add_component(u, "calibration", std::fabs(s.volume) * root_sum_sq(3 * p.calib_b_rel_u, p.calib_f_rel_u));
  add_component(u, "filled", p.fill_rel_u * std::fabs(s.filled_volume));
  add_component(u, "skirt_below_noise_floor", skirt_m3);
  add_component(u, "skirt_past_unmeasured", skirt_edge_m3);
  add_component(u, "unmeasured_edge", unmeasured_m3 / sqrt3);
  return u;
}

// The floor's offset read again beyond the skirt and the skirt grown again
// from it, until the offset holds to kFloorRefitTolPx (a tenth of the
// refinement's bias bound), at most kFloorRefits times: each skirt reaches
// further, so the floor beyond it holds less of the skirt. Read beyond the
// rings that ended the skirt (patience blocks), on at least
// min_empty_fraction of the view.
constexpr int kFloorRefits = 3;
constexpr double kFloorRefitTolPx = 0.001;
void refit_floor_beyond(const Excess& e, const Gray8& measurable, const SkirtParams& sp, const MeasureParams& p,
                        NoiseFloor& nf, Region& reg, Skirt& sk) {
  for (int i = 0; i < kFloorRefits; ++i) {
    const NoiseFloor beyond = noise_floor_beyond(e, reg.region, sp.block_rings * sp.patience, p.min_empty_fraction, p.noise);
    if (!beyond.found || std::fabs(beyond.offset_px - nf.offset_px) < kFloorRefitTolPx) return;
    nf.offset_px = beyond.offset_px;
    sk = grow_skirt(e, nf, measurable, sp, reg);
  }
}

std::uint32_t reference_gates(const NoiseFloor& nf, const MeasureResult& r, const MeasureParams& p) {
  std::uint32_t bits = 0;
  if (!nf.found || nf.empty_fraction < p.min_empty_fraction) bits |= kNoEmptyFloor;
  else if (std::fabs(nf.offset_px) > p.max_floor_offset_px) bits |= kFloorOffset;
  if (nf.sigma_raw_px > p.max_noise_px) bits |= kNoisy;
  if (nf.below_fraction > p.max_below_fraction) bits |= kBelowReference;
  if (p.expected_camera_height_m > 0 &&
      std::fabs(r.camera_height_m / p.expected_camera_height_m - 1.0) > p.camera_height_tolerance)
    bits |= kCameraHeight;
  return bits;
}

}  // namespace

MeasureResult measure_volume(const Rectification& rect, const Disparity& tare, const Disparity& load,
                             const MeasureParams& p, Executor* executor, const ViewCoverage& cov) {
  SerialExecutor serial;
  Executor& ex = executor ? *executor : serial;
  const int W = load.width(), H = load.height();
  const bool has_tare = !tare.empty();
  if (has_tare && (tare.width() != W || tare.height() != H))
    throw Error(ErrorCode::kSizeMismatch, "tare and load disparity maps differ in size");
  const double f = rect.f, fb = rect.f * rect.baseline;

  MeasureResult r;
  Plane<float> z_load, z_ref;
  ex.run(2, [&](int k) {
    if (k == 0)
      z_load = depth_from(load, fb);
    else
      z_ref = has_tare ? depth_from(tare, fb) : Plane<float>(W, H);
  });
  auto t0 = std::chrono::steady_clock::now();
  reference_stage(rect, has_tare ? z_ref : z_load, has_tare, p, ex, z_ref, r);
  t0 = stamp(r, "reference", t0);

  // Where the box can measure; the load is never trusted elsewhere.
  const double h_cam = r.camera_height_m;
  r.measurable = measurable_area(rect, cov, r.floor, {p.work_height_fraction * h_cam, p.work_below_fraction * h_cam}, W, H);
  r.measurable_fraction = set_fraction(r.measurable);
  t0 = stamp(r, "measurable_area", t0);
  r.height.reset(W, H);
  const HeightCounts hc = heights_over_reference(rect, r.floor, r.measurable, z_ref, ex, z_load, r.height);
  const long measurable_px = hc.measurable_px, valid_all = hc.valid_px;
  const double seen = p.view_fraction * static_cast<double>(measurable_px);
  if (static_cast<double>(valid_all) < p.min_valid_fraction * seen)
    throw Error(ErrorCode::kNoTexture, "too little of the load view has a disparity (" +
                                           std::to_string(100.0 * static_cast<double>(valid_all) / std::max(1.0, seen)) + " %)");
  t0 = stamp(r, "heights", t0);

  // The excess; its noise floor beside what the unmeasured area says and
  // its area (independent inputs, different outputs). Never an ex.run
  // inside another: the daemon's pool runs one at a time.
  const Excess e = excess_over_reference(z_load, z_ref, r.measurable, fb, p.smooth_px, &ex);  // (two workers inside)
  t0 = stamp(r, "excess", t0);
  ex.run(2, [&](int k) {
    if (k == 0) {
      r.noise = noise_floor(e, p.noise);
    } else {
      if (has_tare) r.unmeasured_changed = unmeasured_change(tare, load, r.measurable, cov.outside_left, p.unmeasured_change_px);
      r.unmeasured_area_m2 = unmeasured_area(rect, r.measurable, r.floor);
    }
  });
  if (r.unmeasured_changed > p.max_unmeasured_change) r.inconsistent |= kUnmeasuredChanged;
  t0 = stamp(r, "noise_floor", t0);
  Region reg = find_region(e, r.noise, p.region);
  t0 = stamp(r, "region", t0);
  SkirtParams sp = p.skirt;
  sp.corr_px = p.noise_corr_px;
  sp.boundary_rings = p.smooth_px;
  r.skirt = grow_skirt(e, r.noise, r.measurable, sp, reg);
  refit_floor_beyond(e, r.measurable, sp, p, r.noise, reg, r.skirt);
  t0 = stamp(r, "skirt", t0);
  const Contact contact = region_contact(reg.core, r.measurable);
  r.region_px = reg.region_px;
  r.false_match_px = reg.false_px;
  r.region_touches_border = contact.contact_px > 0;
  r.validity = reg.core_px ? 1.0 - contact.contact_fraction() : 0.0;
  r.threshold_low_m = threshold_height(rect, r.floor, h_cam, reg.low_px, static_cast<int>(rect.cx), static_cast<int>(rect.cy));
  r.threshold_high_m = threshold_height(rect, r.floor, h_cam, reg.seed_px, static_cast<int>(rect.cx), static_cast<int>(rect.cy));
  r.inconsistent |= reference_gates(r.noise, r, p);
  t0 = stamp(r, "contact", t0);
  if (reg.region_px == 0) {
    r.valid_fraction = static_cast<double>(valid_all) / std::max(1.0, static_cast<double>(measurable_px));
    r.region = std::move(reg.region);
    return r;  // an empty hopper: volume 0, stated with the view's valid fraction
  }
  long measured = 0;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x)
      if (reg.region.at(x, y)) measured += std::isfinite(z_load.at(x, y)) ? 1 : 0;
  r.valid_fraction = static_cast<double>(measured) / static_cast<double>(reg.region_px);
  r.filled_fraction = 1.0 - r.valid_fraction;
  if (r.valid_fraction < p.min_valid_fraction)
    throw Error(ErrorCode::kNoTexture, "only " + std::to_string(100 * r.valid_fraction) +
                                           " % of the material region has a disparity (minimum " +
                                           std::to_string(100 * p.min_valid_fraction) + " %)");
  const Plane<float> z_filled = filled_around(z_load, reg.region);
  t0 = stamp(r, "fill", t0);
  const TareGrid grid = tare_grid(rect, r.floor, reg.region, z_filled, z_ref, h_cam);
  t0 = stamp(r, "tare_grid", t0);

  // The integral and the prism cross-check read the same inputs: side by side.
  Integral s;
  double ms_integrate = 0, ms_prism = 0;
  ex.run(2, [&](int k) {
    const auto t_start = std::chrono::steady_clock::now();
    if (k == 0) {
      s = integrate(rect, r.floor, reg, z_load, z_filled, z_ref);
      r.max_height_m = max_height(rect, r.floor, reg, z_filled, grid);
    } else {
      r.volume_prism_m3 = prism_volume(rect, r.floor, reg, z_load, grid, p);
    }
    (k == 0 ? ms_integrate : ms_prism) = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t_start).count();
  });
  r.volume_m3 = s.volume;
  r.footprint_area_m2 = s.area;
  r.mean_height_m = r.footprint_area_m2 > 0 ? r.volume_m3 / r.footprint_area_m2 : 0;
  r.times.emplace_back("integrate", ms_integrate);
  r.times.emplace_back("prism", ms_prism);
  t0 = stamp(r, "integrate+prism", t0);

  const double unseen = unmeasured_edge_bound(rect, contact, r.height, z_ref, p);
  const SkirtTail tail = skirt_tail(rect, r.skirt, sp, h_cam);
  const SkirtTail past = skirt_past_unmeasured(rect, reg, r.measurable, e, r.noise, r.skirt, sp, h_cam);
  r.uncertainty = volume_uncertainty(rect, s, tail.standard_m3, past.standard_m3, unseen, r.noise, p);
  r.volume_u_m3 = r.uncertainty.expanded_m3;
  r.skirt_tail_m3 = tail.correction_m3;
  r.skirt_past_unmeasured_m3 = past.correction_m3;
  if (unseen > p.max_unmeasured_share * std::fabs(r.volume_m3) ||
      std::max(past.correction_m3, past.standard_m3) > p.max_skirt_past_share * std::fabs(r.volume_m3))
    r.inconsistent |= kUnmeasuredContact;
  const double prism_u = 2.0 * p.prism_rel_u * std::fabs(r.volume_m3);
  if (std::fabs(r.volume_prism_m3 - r.volume_m3) > root_sum_sq(r.volume_u_m3, prism_u)) r.inconsistent |= kPrismDisagrees;
  r.volume_m3 += r.skirt_tail_m3 + r.skirt_past_unmeasured_m3;  // both integrals stop at the last ring and the unmeasured edge
  r.mean_height_m = r.footprint_area_m2 > 0 ? r.volume_m3 / r.footprint_area_m2 : 0;
  (void)f;
  (void)stamp(r, "uncertainty", t0);
  r.region = std::move(reg.region);
  return r;
}

}  // namespace sw::core
