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

#include "sw/core/image/error.hpp"

namespace sw::core {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr double kMaxHeightSigmaPx = 4.5;

Plane<float> depth_from(const Disparity& d, double fb) {
  Plane<float> z(d.width(), d.height());
  for (int y = 0; y < d.height(); ++y)
    for (int x = 0; x < d.width(); ++x) {
      const float v = d.at(x, y);
      z.at(x, y) = std::isfinite(v) && v > 0.5f ? static_cast<float>(fb / v) : kInf;
    }
  return z;
}

double median_of(std::vector<float> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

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

void mask_unseen(Disparity& disp, const Gray8& outside_left, const Gray8& outside_right, int border) {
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
      if (x < border || x >= W - border || ol[x]) {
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

MeasureResult measure_volume(const Rectification& rect, const Disparity& tare, const Disparity& load,
                             const MeasureParams& p, Executor* executor) {
  SerialExecutor serial;
  Executor& ex = executor ? *executor : serial;
  const int W = load.width(), H = load.height();
  const bool has_tare = !tare.empty();
  if (has_tare && (tare.width() != W || tare.height() != H))
    throw Error(ErrorCode::kSizeMismatch, "tare and load disparity maps differ in size");
  const double f = rect.f, fb = rect.f * rect.baseline;
  auto ray = [&](int x, int y) { return Eigen::Vector3d((x - rect.cx) / f, (y - rect.cy) / f, 1.0); };

  MeasureResult r;
  Plane<float> z_load, z_ref;
  ex.run(2, [&](int k) {
    if (k == 0)
      z_load = depth_from(load, fb);
    else
      z_ref = has_tare ? depth_from(tare, fb) : Plane<float>(W, H);
  });

  auto t0 = std::chrono::steady_clock::now();
  // Reference plane: from the tare, or from the floor around the material.
  {
    const Plane<float>& src = has_tare ? z_ref : z_load;
    std::vector<Eigen::Vector3d> pts;
    std::vector<Eigen::Vector2i> pix;
    long valid = 0;
    for (int y = 0; y < H; y += 2)
      for (int x = 0; x < W; x += 2) {
        const float z = src.at(x, y);
        if (!std::isfinite(z)) continue;
        ++valid;
        pts.push_back(static_cast<double>(z) * ray(x, y));
        pix.emplace_back(x, y);
      }
    const double seen = p.view_fraction * 0.25 * W * H;
    if (static_cast<double>(valid) < p.min_valid_fraction * seen)
      throw Error(ErrorCode::kNoTexture, std::string("too little of the ") + (has_tare ? "tare" : "load") +
                                             " view has a disparity (" + std::to_string(100.0 * valid / seen) +
                                             " %): textureless, dark or out of range");
    // the tare's holes are filled while the plane is fitted (independent)
    bool found = false;
    ex.run(2, [&](int k) {
      if (k == 0)
        found = fit_plane(pts, pix, p.plane, r.floor);
      else if (has_tare)
        fill_invalid(z_ref);
    });
    if (!found) throw Error(ErrorCode::kNoTexture, "no floor plane found in the reference view");
  }
  r.camera_height_m = r.floor.distance_to_camera();
  r.tilt_deg = std::acos(std::clamp(-r.floor.n.z(), -1.0, 1.0)) * 180.0 / M_PI;
  if (!has_tare) {
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) z_ref.at(x, y) = static_cast<float>(r.floor.c / r.floor.n.dot(ray(x, y)));
  }

  t0 = stamp(r, "reference", t0);
  // Height above the reference along each ray: n.(P_load - P_ref).
  r.height.reset(W, H);
  std::vector<float> hs;
  hs.reserve(static_cast<std::size_t>(W) * H / 4);
  long valid_all = 0;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const float zl = z_load.at(x, y);
      if (!std::isfinite(zl)) {
        r.height.at(x, y) = kInf;
        continue;
      }
      ++valid_all;
      const float h = static_cast<float>(r.floor.n.dot(ray(x, y)) * (zl - z_ref.at(x, y)));
      r.height.at(x, y) = h;
      if ((x & 1) == 0 && (y & 1) == 0) hs.push_back(h);
    }
  if (static_cast<double>(valid_all) < p.min_valid_fraction * p.view_fraction * W * H)
    throw Error(ErrorCode::kNoTexture, "too little of the load view has a disparity (" +
                                           std::to_string(100.0 * static_cast<double>(valid_all) / (p.view_fraction * W * H)) + " %)");

  t0 = stamp(r, "heights", t0);
  // Thresholds. Otsu (as the weighing paper, but on heights above the
  // reference rather than disparities) separates floor from material; the
  // floor's own noise, measured below that threshold, sets how far the
  // region may grow, so thin material at the edges is kept (hysteresis).
  std::vector<float> sorted = hs;  // only the two percentiles are needed: partial orders
  const std::size_t k_lo = sorted.size() / 200, k_hi = sorted.size() - 1 - sorted.size() / 200;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(k_lo), sorted.end());
  const double lo = sorted[k_lo];
  std::nth_element(sorted.begin() + static_cast<std::ptrdiff_t>(k_lo), sorted.begin() + static_cast<std::ptrdiff_t>(k_hi), sorted.end());
  const double hi = sorted[k_hi];
  const double t_otsu = otsu_threshold(hs, lo, hi);
  std::vector<float> floor_h;
  for (float h : hs)
    if (h < t_otsu) floor_h.push_back(h);
  const double med = median_of(floor_h);
  std::vector<float> dev;
  for (float h : floor_h) dev.push_back(std::fabs(h - static_cast<float>(med)));
  const double sigma = 1.4826 * median_of(dev);
  r.threshold_low_m = std::max(p.min_threshold_m, p.noise_k * sigma);
  r.threshold_high_m = std::max(t_otsu, 2.0 * r.threshold_low_m);

  // Region: seeds above the high threshold, grown over pixels above the low
  // one, enclosed holes closed, small blobs dropped, then widened.
  cv::Mat low(H, W, CV_8U), seed(H, W, CV_8U);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const float h = r.height.at(x, y);
      low.at<std::uint8_t>(y, x) = std::isfinite(h) && h > r.threshold_low_m ? 255 : 0;
      seed.at<std::uint8_t>(y, x) = std::isfinite(h) && h > r.threshold_high_m ? 255 : 0;
    }
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(low, labels, stats, centroids, 4, CV_32S);
  std::vector<char> keep(static_cast<std::size_t>(n), 0);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x)
      if (seed.at<std::uint8_t>(y, x)) keep[static_cast<std::size_t>(labels.at<int>(y, x))] = 1;
  cv::Mat region(H, W, CV_8U, cv::Scalar(0));
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const int l = labels.at<int>(y, x);
      if (l > 0 && keep[static_cast<std::size_t>(l)] && stats.at<int>(l, cv::CC_STAT_AREA) >= p.min_region_px)
        region.at<std::uint8_t>(y, x) = 255;
    }
  {  // close enclosed holes (invalid pixels and dips inside the material):
     // what a flood from a frame around the image cannot reach (4-connected)
    cv::Mat outside(H + 2, W + 2, CV_8U, cv::Scalar(255));
    cv::Mat inner = outside(cv::Rect(1, 1, W, H));
    cv::bitwise_not(region, inner);
    cv::floodFill(outside, cv::Point(0, 0), cv::Scalar(0), nullptr, cv::Scalar(0), cv::Scalar(0), 4);
    region.setTo(255, inner);  // 255 left in `inner`: enclosed, not reached
  }
  cv::Mat core_region = region.clone();
  if (p.margin_px > 0)
    cv::dilate(region, region, cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * p.margin_px + 1, 2 * p.margin_px + 1}));

  t0 = stamp(r, "region", t0);
  // Fill what the load view could not measure inside the region.
  long region_px = 0, measured = 0;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x)
      if (region.at<std::uint8_t>(y, x)) {
        ++region_px;
        measured += std::isfinite(z_load.at(x, y)) ? 1 : 0;
      }
  r.region_px = region_px;
  for (int x = 0; x < W && !r.region_touches_border; ++x)
    r.region_touches_border = core_region.at<std::uint8_t>(0, x) || core_region.at<std::uint8_t>(H - 1, x);
  for (int y = 0; y < H && !r.region_touches_border; ++y)
    r.region_touches_border = core_region.at<std::uint8_t>(y, 0) || core_region.at<std::uint8_t>(y, W - 1);
  r.region.reset(W, H);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) r.region.at(x, y) = region.at<std::uint8_t>(y, x) ? 1 : 0;
  if (region_px == 0) {
    r.valid_fraction = static_cast<double>(valid_all) / (1.0 * W * H);
    return r;  // an empty hopper: volume 0, stated with the view's valid fraction
  }
  r.valid_fraction = static_cast<double>(measured) / static_cast<double>(region_px);
  r.filled_fraction = 1.0 - r.valid_fraction;
  if (r.valid_fraction < p.min_valid_fraction)
    throw Error(ErrorCode::kNoTexture, "only " + std::to_string(100 * r.valid_fraction) +
                                           " % of the material region has a disparity (minimum " +
                                           std::to_string(100 * p.min_valid_fraction) + " %)");
  Plane<float> z_filled(W, H);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) z_filled.at(x, y) = z_load.at(x, y);
  fill_invalid(z_filled);

  t0 = stamp(r, "fill", t0);
  // Plane coordinates (e1, e2 span the reference plane).
  const Eigen::Vector3d e1 = (Eigen::Vector3d::UnitX() - r.floor.n * r.floor.n.x()).normalized();
  const Eigen::Vector3d e2 = r.floor.n.cross(e1);
  // The tare's height above the plane on a grid in plane coordinates, so
  // that each load point's height is taken vertically above the tare under
  // it (along the ray it would differ on sloped hopper walls).
  const double cell = 2.0 * r.camera_height_m / f;
  // Only where it is looked up: under the material (the load points of the
  // region, plus a margin of 4 cells). Bounding it by the whole tare view
  // let a few far-off depths stretch it over hectares.
  double gx0 = 1e9, gy0 = 1e9, gx1 = -1e9, gy1 = -1e9;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      if (!region.at<std::uint8_t>(y, x)) continue;
      const Eigen::Vector3d P = static_cast<double>(z_filled.at(x, y)) * ray(x, y);
      gx0 = std::min(gx0, e1.dot(P));
      gx1 = std::max(gx1, e1.dot(P));
      gy0 = std::min(gy0, e2.dot(P));
      gy1 = std::max(gy1, e2.dot(P));
    }
  gx0 -= 4 * cell;
  gy0 -= 4 * cell;
  gx1 += 4 * cell;
  gy1 += 4 * cell;
  const int gw = std::max(2, static_cast<int>((gx1 - gx0) / cell) + 2), gh = std::max(2, static_cast<int>((gy1 - gy0) / cell) + 2);
  Plane<float> tare_h(gw, gh), tare_n(gw, gh);
  tare_h.fill(0.0f);
  tare_n.fill(0.0f);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const Eigen::Vector3d Pr = static_cast<double>(z_ref.at(x, y)) * ray(x, y);
      const int gi = static_cast<int>((e1.dot(Pr) - gx0) / cell), gj = static_cast<int>((e2.dot(Pr) - gy0) / cell);
      if (gi < 0 || gj < 0 || gi >= gw || gj >= gh) continue;
      tare_h.at(gi, gj) += static_cast<float>(r.floor.height_of(Pr));
      tare_n.at(gi, gj) += 1.0f;
    }
  for (int j = 0; j < gh; ++j)
    for (int i = 0; i < gw; ++i)
      tare_h.at(i, j) = tare_n.at(i, j) > 0 ? tare_h.at(i, j) / tare_n.at(i, j) : kInf;
  fill_invalid(tare_h);
  auto tare_at = [&](double px, double py) {
    const double u = std::clamp((px - gx0) / cell - 0.5, 0.0, gw - 1.001), v = std::clamp((py - gy0) / cell - 0.5, 0.0, gh - 1.001);
    const int i = static_cast<int>(u), j = static_cast<int>(v);
    const double a = u - i, b = v - j;
    return (1 - b) * ((1 - a) * tare_h.at(i, j) + a * tare_h.at(i + 1, j)) + b * ((1 - a) * tare_h.at(i, j + 1) + a * tare_h.at(i + 1, j + 1));
  };

  t0 = stamp(r, "tare_grid", t0);
  // The integral and the prism cross-check read the same inputs and write
  // different fields: side by side.
  double ms_integrate = 0, ms_prism = 0;
  auto integrate = [&] {
    const auto t_start = std::chrono::steady_clock::now();
  // Integrate, and the statistics.
  double vol = 0, area = 0, hmax = 0;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      if (!region.at<std::uint8_t>(y, x)) continue;
      const double zr = z_ref.at(x, y), zl = z_filled.at(x, y);
      vol += zr * zr * zr - zl * zl * zl;
      if (core_region.at<std::uint8_t>(y, x)) area += zr * zr / std::fabs(r.floor.n.dot(ray(x, y)));
    }
  r.volume_m3 = vol / (3.0 * f * f);
  r.footprint_area_m2 = area / (f * f);
  {  // robust maximum of the vertical thickness above the tare under each
     // point, after a Gaussian of kMaxHeightSigmaPx: the maximum of raw values
     // is biased upwards by the disparity noise at the apex (+1..6 % on the
     // catalogue), too much smoothing rounds the apex down; 4.5 px balanced
     // the two on the catalogue (all 12 within 1 %). Only over the region's
     // bounding box.
    const cv::Rect box = cv::boundingRect(core_region) & cv::Rect(0, 0, W, H);
    const cv::Rect roi = cv::Rect(box.x - 14, box.y - 14, box.width + 28, box.height + 28) & cv::Rect(0, 0, W, H);
    cv::Mat hm(roi.height, roi.width, CV_32F, cv::Scalar(0));
    for (int y = roi.y; y < roi.y + roi.height; ++y)
      for (int x = roi.x; x < roi.x + roi.width; ++x) {
        if (!region.at<std::uint8_t>(y, x)) continue;
        const Eigen::Vector3d P = static_cast<double>(z_filled.at(x, y)) * ray(x, y);
        hm.at<float>(y - roi.y, x - roi.x) = static_cast<float>(r.floor.height_of(P) - tare_at(e1.dot(P), e2.dot(P)));
      }
    if (roi.width >= 5 && roi.height >= 5) {
      // normalised Gaussian over the region only (outside pixels weigh 0)
      cv::Mat w(hm.size(), CV_32F);
      for (int y = 0; y < hm.rows; ++y)
        for (int x = 0; x < hm.cols; ++x) w.at<float>(y, x) = region.at<std::uint8_t>(y + roi.y, x + roi.x) ? 1.0f : 0.0f;
      cv::GaussianBlur(hm, hm, {0, 0}, kMaxHeightSigmaPx);
      cv::GaussianBlur(w, w, {0, 0}, kMaxHeightSigmaPx);
      cv::divide(hm, cv::max(w, 1e-6), hm);
    }
    for (int y = roi.y; y < roi.y + roi.height; ++y)
      for (int x = roi.x; x < roi.x + roi.width; ++x)
        if (core_region.at<std::uint8_t>(y, x)) hmax = std::max(hmax, static_cast<double>(hm.at<float>(y - roi.y, x - roi.x)));
  }
  r.max_height_m = hmax;
  r.mean_height_m = r.footprint_area_m2 > 0 ? r.volume_m3 / r.footprint_area_m2 : 0;

    ms_integrate = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t_start).count();
  };
  auto prism = [&] {
    const auto t_start = std::chrono::steady_clock::now();
  // Cross-check: prisms over a Delaunay triangulation of the measured
  // points projected on the reference plane; triangles longer than
  // prism_max_edge x stride x GSD bridge a gap and are dropped.
  {
      struct Pt {
      double x, y, h, z;  // plane coordinates, height, depth (for the local GSD)
    };
    std::vector<Pt> pts;
    double minx = 1e9, miny = 1e9, maxx = -1e9, maxy = -1e9;
    const int s = std::max(1, p.prism_stride);
    for (int y = 0; y < H; y += s)
      for (int x = 0; x < W; x += s) {
        if (!region.at<std::uint8_t>(y, x) || !std::isfinite(z_load.at(x, y))) continue;
        const Eigen::Vector3d P = static_cast<double>(z_load.at(x, y)) * ray(x, y);
        const double px = e1.dot(P), py = e2.dot(P);
        const double h = r.floor.height_of(P) - tare_at(px, py);
        pts.push_back({px, py, h, P.z()});
        minx = std::min(minx, pts.back().x);
        maxx = std::max(maxx, pts.back().x);
        miny = std::min(miny, pts.back().y);
        maxy = std::max(maxy, pts.back().y);
      }
    if (pts.size() >= 3) {
      // a triangle bridges a gap when an edge is longer than prism_max_edge
      // point spacings at its own depth (the spacing grows with distance)
      const double edge_per_m = p.prism_max_edge * s / f;
      // Subdiv2D wants float coordinates in a rectangle: work in millimetres
      // relative to the bounding box.
      const double scale = 1000.0;
      cv::Subdiv2D sub(cv::Rect(-2, -2, static_cast<int>((maxx - minx) * scale) + 5, static_cast<int>((maxy - miny) * scale) + 5));
      // The triangle list gives corner coordinates; each is mapped back to
      // its point through the exact coordinates it was inserted with (a
      // point landing on an earlier one is that one).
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
      r.volume_prism_m3 = pv;
    }
  }
    ms_prism = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t_start).count();
  };
  ex.run(2, [&](int k) {
    if (k == 0)
      integrate();
    else
      prism();
  });
  r.times.emplace_back("integrate", ms_integrate);
  r.times.emplace_back("prism", ms_prism);
  (void)stamp(r, "integrate+prism", t0);
  return r;
}

}  // namespace sw::core
