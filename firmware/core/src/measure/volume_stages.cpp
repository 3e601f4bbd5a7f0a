#include "sw/core/measure/volume_stages.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace sw::core {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr int kChangeWindowRadius = 7;  // 15 x 15: a few census windows

// Box mean over (2r + 1)^2 windows clipped at the frame, of the finite
// values: sliding sums along each row, then down the columns with one
// running sum per column (row-major, cache-friendly); sums in double, in a
// fixed order, so the same bits on every platform.
Plane<float> box_mean(const Plane<float>& v, int r, Executor& ex) {
  const int W = v.width(), H = v.height();
  Plane<float> rs(W, H, PlaneInit::kPixelsWritten);          // row-window sums
  Plane<std::uint16_t> rc(W, H, PlaneInit::kPixelsWritten);  // and counts
  constexpr int kBands = 2;  // rows, then columns, split between two workers: the same sums either way
  ex.run(kBands, [&](int band) {
    for (int y = band * H / kBands; y < (band + 1) * H / kBands; ++y) {
      const float* in = v.row(y);
      double sum = 0;
      int cnt = 0;
      auto add = [&](int x, int sign) {
        if (x < 0 || x >= W || !std::isfinite(in[x])) return;
        sum += sign * static_cast<double>(in[x]);
        cnt += sign;
      };
      for (int x = 0; x < r; ++x) add(x, 1);
      for (int x = 0; x < W; ++x) {
        add(x + r, 1);
        add(x - r - 1, -1);
        rs.at(x, y) = static_cast<float>(sum);
        rc.at(x, y) = static_cast<std::uint16_t>(cnt);
      }
    }
  });
  Plane<float> out(W, H, PlaneInit::kPixelsWritten);
  const double need = 0.5 * (2 * r + 1) * (2 * r + 1);
  ex.run(kBands, [&](int band) {
    const int x0 = band * W / kBands, x1 = (band + 1) * W / kBands;
    // counts as doubles: exact, and GCC 12 at -O3 warns falsely on a vector<int> freed here
    std::vector<double> sum(static_cast<std::size_t>(x1 - x0), 0.0), cnt(sum.size(), 0.0);
    auto add_row = [&](int y, int sign) {
      if (y < 0 || y >= H) return;
      const float* s_row = rs.row(y);
      const std::uint16_t* c_row = rc.row(y);
      for (int x = x0; x < x1; ++x) {
        sum[static_cast<std::size_t>(x - x0)] += sign * static_cast<double>(s_row[x]);
        cnt[static_cast<std::size_t>(x - x0)] += sign * static_cast<double>(c_row[x]);
      }
    };
    for (int y = 0; y < r; ++y) add_row(y, 1);
    for (int y = 0; y < H; ++y) {
      add_row(y + r, 1);
      add_row(y - r - 1, -1);
      const float* in = v.row(y);
      float* o = out.row(y);
      for (int x = x0; x < x1; ++x) {
        const double n = cnt[static_cast<std::size_t>(x - x0)];
        o[x] = std::isfinite(in[x]) && n >= need ? static_cast<float>(sum[static_cast<std::size_t>(x - x0)] / n) : kInf;
      }
    }
  });
  return out;
}

Plane<float> box_mean(const Plane<float>& v, int r) {
  SerialExecutor serial;
  return box_mean(v, r, serial);
}

// Robust sigma of the values in [centre - span, centre) (one side of the
// peak): 1.4826 x their median distance from the centre, the median read
// from a histogram of kSigmaBins bins (one pass, no copies; a bin is
// span / 4096, a quarter of a thousandth of a pixel at span 1).
constexpr int kSigmaBins = 4096;
// The noise floor's statistics read every second pixel of every second row:
// a quarter of the frame is 400 000 samples at 1.6 MP, and the floor's
// errors are correlated over 7 x 7 pixels anyway.
constexpr int kNoiseStride = 2;
double sigma_below(const Plane<float>& m, double centre, double span, const Gray8* skip = nullptr) {
  std::vector<long> hist(kSigmaBins, 0);
  long n = 0;
  const double scale = kSigmaBins / span;
  for (int y = 0; y < m.height(); y += kNoiseStride) {
    const float* row = m.row(y);
    for (int x = 0; x < m.width(); x += kNoiseStride) {
      if (skip && skip->at(x, y)) continue;
      const double d = centre - row[x];  // +inf values give -inf: out
      if (!(d > 0 && d <= span)) continue;
      ++hist[static_cast<std::size_t>(std::min(kSigmaBins - 1.0, d * scale))];
      ++n;
    }
  }
  if (n == 0) return 0;
  long c = 0;
  int b = 0;
  while (b < kSigmaBins - 1 && (c += hist[static_cast<std::size_t>(b)]) < (n + 1) / 2) ++b;
  return 1.4826 * (b + 0.5) / scale;
}

// The median of the values within `half` of `centre`, by a histogram as above.
double median_near(const Plane<float>& m, double centre, double half, const Gray8* skip = nullptr) {
  std::vector<long> hist(kSigmaBins, 0);
  long n = 0;
  const double scale = kSigmaBins / (2 * half);
  for (int y = 0; y < m.height(); y += kNoiseStride) {
    const float* row = m.row(y);
    for (int x = 0; x < m.width(); x += kNoiseStride) {
      if (skip && skip->at(x, y)) continue;
      const double d = row[x] - (centre - half);
      if (!(d >= 0 && d < 2 * half)) continue;
      ++hist[static_cast<std::size_t>(std::min(kSigmaBins - 1.0, d * scale))];
      ++n;
    }
  }
  if (n == 0) return centre;
  long c = 0;
  int b = 0;
  while (b < kSigmaBins - 1 && (c += hist[static_cast<std::size_t>(b)]) < (n + 1) / 2) ++b;
  return centre - half + (b + 0.5) / scale;
}

// A pixel that stands out of its 3 x 3 neighbourhood's median by more than
// `jump`: an isolated false match. A step (the edge of a plate, the side of
// a ball) is not one: the median of a pixel at a step is a value of its own
// side.
bool spike(const Plane<float>& m, int x, int y, double jump) {
  float v[9];
  int n = 0;
  for (int dy = -1; dy <= 1; ++dy)
    for (int dx = -1; dx <= 1; ++dx) {
      const int xx = x + dx, yy = y + dy;
      if (xx < 0 || yy < 0 || xx >= m.width() || yy >= m.height()) continue;
      const float a = m.at(xx, yy);
      if (std::isfinite(a)) v[n++] = a;
    }
  if (n < 5) return false;
  std::nth_element(v, v + n / 2, v + n);
  return std::fabs(m.at(x, y) - v[n / 2]) > jump;
}

}  // namespace

Plane<float> depth_from(const Disparity& d, double fb) {
  Plane<float> z(d.width(), d.height());
  for (int y = 0; y < d.height(); ++y)
    for (int x = 0; x < d.width(); ++x) {
      const float v = d.at(x, y);
      z.at(x, y) = std::isfinite(v) && v > 0.5f ? static_cast<float>(fb / v) : kInf;
    }
  return z;
}

Excess excess_over_reference(const Plane<float>& z_load, const Plane<float>& z_ref, const Gray8& measurable,
                             double fb, int radius, Executor* executor) {
  SerialExecutor serial;
  Executor& ex = executor ? *executor : serial;
  const int W = z_load.width(), H = z_load.height();
  Excess e;
  e.raw.reset(W, H, PlaneInit::kPixelsWritten);
  ex.run(2, [&](int band) {
    for (int y = band * H / 2; y < (band + 1) * H / 2; ++y)
      for (int x = 0; x < W; ++x) {
        const float zl = z_load.at(x, y), zr = z_ref.at(x, y);
        const bool ok = measurable.at(x, y) && std::isfinite(zl) && std::isfinite(zr) && zr > 0;
        e.raw.at(x, y) = ok ? static_cast<float>(fb / zl - fb / zr) : kInf;
      }
  });
  e.smooth = box_mean(e.raw, std::max(0, radius), ex);
  return e;
}

namespace {

// The empty floor's level: the peak of the smoothed excess's histogram
// (smoothed over 5 bins) within search_px of zero, refined to the median
// within 3 sigma of it, over the known pixels not in `skip`; `known`
// counts them. False when there is no peak (under a tenth of a per cent of
// them a bin).
bool floor_peak(const Plane<float>& s, const Gray8* skip, const NoiseFloorParams& p, double& centre, long& known) {
  const int bins = std::max(8, static_cast<int>(2 * p.search_px / p.bin_px));
  std::vector<double> hist(static_cast<std::size_t>(bins), 0.0);
  known = 0;
  for (int y = 0; y < s.height(); y += kNoiseStride)
    for (int x = 0; x < s.width(); x += kNoiseStride) {
      const float a = s.at(x, y);
      if (!std::isfinite(a) || (skip && skip->at(x, y))) continue;
      ++known;
      const double u = (a + p.search_px) / p.bin_px;
      if (u >= 0 && u < bins) hist[static_cast<std::size_t>(u)] += 1;
    }
  int best = -1;
  double best_v = 0;
  for (int b = 2; b + 2 < bins; ++b) {
    const double v = hist[static_cast<std::size_t>(b - 2)] + hist[static_cast<std::size_t>(b - 1)] +
                     hist[static_cast<std::size_t>(b)] + hist[static_cast<std::size_t>(b + 1)] +
                     hist[static_cast<std::size_t>(b + 2)];
    if (v > best_v) {
      best_v = v;
      best = b;
    }
  }
  if (known == 0 || best < 0 || best_v < 0.01 * static_cast<double>(known)) return false;
  centre = -p.search_px + (best + 0.5) * p.bin_px;
  const double sigma = std::max(p.min_sigma_px, sigma_below(s, centre, p.search_px, skip));
  centre = median_near(s, centre, 3 * sigma, skip);
  return true;
}

}  // namespace

NoiseFloor noise_floor(const Excess& e, const NoiseFloorParams& p) {
  NoiseFloor nf;
  const Plane<float>& s = e.smooth;
  double centre = 0;
  long known = 0;
  if (!floor_peak(s, nullptr, p, centre, known)) return nf;
  nf.found = true;
  nf.offset_px = centre;
  nf.sigma_px = std::max(p.min_sigma_px, sigma_below(s, centre, p.search_px));
  nf.sigma_raw_px = std::max(p.min_sigma_px, sigma_below(e.raw, centre, 2 * p.search_px));
  long empty = 0, below = 0;
  for (int y = 0; y < s.height(); y += kNoiseStride)
    for (int x = 0; x < s.width(); x += kNoiseStride) {
      const float a = s.at(x, y);
      if (!std::isfinite(a)) continue;
      empty += std::fabs(a - centre) < 3 * nf.sigma_px ? 1 : 0;
      below += a < centre - p.below_k * nf.sigma_px ? 1 : 0;
    }
  nf.empty_fraction = static_cast<double>(empty) / static_cast<double>(known);
  nf.below_fraction = static_cast<double>(below) / static_cast<double>(known);
  return nf;
}

namespace {

// `m` dilated by a (2r + 1)^2 square (past the frame's edge nothing is set):
// cv::dilate, exact on integers everywhere.
Gray8 dilated(const Gray8& m, int r) {
  const int W = m.width(), H = m.height();
  cv::Mat in(H, W, CV_8U), out;
  for (int y = 0; y < H; ++y) std::copy_n(m.row(y), W, in.ptr<std::uint8_t>(y));
  cv::dilate(in, out, cv::getStructuringElement(cv::MORPH_RECT, {2 * r + 1, 2 * r + 1}));
  Gray8 d(W, H, PlaneInit::kPixelsWritten);
  for (int y = 0; y < H; ++y) std::copy_n(out.ptr<std::uint8_t>(y), W, d.row(y));
  return d;
}

}  // namespace

NoiseFloor noise_floor_beyond(const Excess& e, const Gray8& region, int margin_px, double min_share,
                              const NoiseFloorParams& p) {
  NoiseFloor nf;
  const Gray8 near = dilated(region, margin_px);
  long view = 0, beyond = 0;
  for (int y = 0; y < e.smooth.height(); y += kNoiseStride)
    for (int x = 0; x < e.smooth.width(); x += kNoiseStride) view += std::isfinite(e.smooth.at(x, y)) ? 1 : 0;
  double centre = 0;
  if (!floor_peak(e.smooth, &near, p, centre, beyond) || static_cast<double>(beyond) < min_share * static_cast<double>(view))
    return nf;
  nf.found = true;
  nf.offset_px = centre;
  return nf;
}

Region find_region(const Excess& e, const NoiseFloor& nf, const RegionParams& p) {
  const Plane<float>& s = e.smooth;
  const int W = s.width(), H = s.height();
  Region r;
  r.low_px = nf.offset_px + std::max(p.min_threshold_px, p.low_k * nf.sigma_px);
  r.seed_px = nf.offset_px + std::max(2 * p.min_threshold_px, p.seed_k * nf.sigma_px);
  cv::Mat low(H, W, CV_8U), seed(H, W, CV_8U);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const float a = s.at(x, y);
      low.at<std::uint8_t>(y, x) = std::isfinite(a) && a > r.low_px ? 255 : 0;
      seed.at<std::uint8_t>(y, x) = std::isfinite(a) && a > r.seed_px ? 255 : 0;
    }
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(low, labels, stats, centroids, 4, CV_32S);
  std::vector<char> keep(static_cast<std::size_t>(n), 0);
  std::vector<long> under(static_cast<std::size_t>(n), 0);
  const double floor_px = nf.offset_px - p.false_k * nf.sigma_raw_px;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const auto l = static_cast<std::size_t>(labels.at<int>(y, x));
      if (seed.at<std::uint8_t>(y, x)) keep[l] = 1;
    }
  // false matches: the raw excess under the floor, counted over each
  // component grown by the box mean's radius (the smoothing spread them)
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const float a = e.raw.at(x, y);
      if (!std::isfinite(a)) continue;
      // a spike stands out of the box mean too: the cheap test first
      const float sm = e.smooth.at(x, y);
      const bool maybe_spike = labels.at<int>(y, x) > 0 && !(std::fabs(a - sm) <= 0.5 * p.false_jump_px);
      if (a >= floor_px && !(maybe_spike && spike(e.raw, x, y, p.false_jump_px))) continue;
      // each component within the box mean's reach counts the pixel once
      int seen[4] = {0, 0, 0, 0}, ns = 0;
      for (int dy = -3; dy <= 3; ++dy)
        for (int dx = -3; dx <= 3; ++dx) {
          const int xx = x + dx, yy = y + dy;
          if (xx < 0 || yy < 0 || xx >= W || yy >= H) continue;
          const int l = labels.at<int>(yy, xx);
          if (l == 0 || std::find(seen, seen + ns, l) != seen + ns) continue;
          if (ns < 4) seen[ns++] = l;
          ++under[static_cast<std::size_t>(l)];
        }
    }
  for (int l = 1; l < n; ++l) {
    const auto i = static_cast<std::size_t>(l);
    const long area = stats.at<int>(l, cv::CC_STAT_AREA);
    if (keep[i] && static_cast<double>(under[i]) > p.false_share * static_cast<double>(area)) {
      keep[i] = 0;
      r.false_px += area;
    }
  }
  cv::Mat region(H, W, CV_8U, cv::Scalar(0));
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const int l = labels.at<int>(y, x);
      if (l > 0 && keep[static_cast<std::size_t>(l)] && stats.at<int>(l, cv::CC_STAT_AREA) >= p.min_px)
        region.at<std::uint8_t>(y, x) = 255;
    }
  {  // close enclosed holes: what a flood from a frame around the image cannot reach (4-connected)
    cv::Mat outside(H + 2, W + 2, CV_8U, cv::Scalar(255));
    cv::Mat inner = outside(cv::Rect(1, 1, W, H));
    cv::bitwise_not(region, inner);
    cv::floodFill(outside, cv::Point(0, 0), cv::Scalar(0), nullptr, cv::Scalar(0), cv::Scalar(0), 4);
    region.setTo(255, inner);
  }
  // `region` is the core until grow_skirt adds its rings
  r.core.reset(W, H);
  r.region.reset(W, H);
  for (int y = 0; y < H; ++y) {
    const std::uint8_t* in = region.ptr<std::uint8_t>(y);
    for (int x = 0; x < W; ++x) {
      r.core.at(x, y) = r.region.at(x, y) = in[x] ? 1 : 0;
      r.core_px += r.core.at(x, y);
    }
  }
  r.region_px = r.core_px;
  return r;
}

namespace {

// Rings of one pixel around a region, read outwards one at a time:
// 8-connected breadth first over measurable pixels, each pixel's ring
// index kept (0 the region, -1 not reached).
class RingReader {
 public:
  RingReader(const Gray8& region, const Gray8& measurable) : measurable_(measurable), W_(region.width()), H_(region.height()) {
    ring_.assign(static_cast<std::size_t>(W_) * H_, -1);
    for (int y = 0; y < H_; ++y)
      for (int x = 0; x < W_; ++x)
        if (region.at(x, y)) {
          ring_[static_cast<std::size_t>(y) * W_ + x] = 0;
          front_.push_back(y * W_ + x);
        }
  }
  bool done() const { return front_.empty(); }
  int read() const { return k_; }
  // The next ring's sum of `values` over its known pixels, and their count.
  std::pair<double, long> next(const Plane<float>& values) {
    ++k_;
    next_.clear();
    double sum = 0;
    long known = 0;
    for (const std::int32_t q : front_) {
      const int x = q % W_, y = q / W_;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int xx = x + dx, yy = y + dy;
          if (xx < 0 || yy < 0 || xx >= W_ || yy >= H_) continue;
          const std::size_t i = static_cast<std::size_t>(yy) * W_ + xx;
          if (ring_[i] >= 0 || !measurable_.at(xx, yy)) continue;
          ring_[i] = k_;
          next_.push_back(static_cast<std::int32_t>(i));
          const float a = values.at(xx, yy);
          if (std::isfinite(a)) {
            sum += a;
            ++known;
          }
        }
    }
    std::swap(front_, next_);
    return {sum, known};
  }
  // Marks the pixels of rings 0..keep in `out`; returns their count.
  long mark(int keep, Gray8& out) const {
    long n = 0;
    for (int y = 0; y < H_; ++y)
      for (int x = 0; x < W_; ++x) {
        const std::int32_t k = ring_[static_cast<std::size_t>(y) * W_ + x];
        out.at(x, y) = k >= 0 && k <= keep;
        n += out.at(x, y);
      }
    return n;
  }

 private:
  const Gray8& measurable_;
  int W_, H_, k_ = 0;
  std::vector<std::int32_t> ring_, front_, next_;
};

// Ratio of successive terms of a geometric sequence, estimated from all of
// them: sum(m[1..]) / sum(m[..n-2]) (exact on one; no libm, whose last bit
// differs by platform). 0 for fewer than two terms.
double decay_ratio_of(const std::vector<double>& m) {
  if (m.size() < 2) return 0.0;
  double num = 0, den = 0;
  for (std::size_t i = 0; i + 1 < m.size(); ++i) {
    den += m[i];
    num += m[i + 1];
  }
  return den > 0 ? std::max(0.0, num / den) : 0.0;
}

}  // namespace

Skirt grow_skirt(const Excess& e, const NoiseFloor& nf, const Gray8& measurable, const SkirtParams& p, Region& reg) {
  Skirt sk;
  RingReader rings(reg.core, measurable);
  long boundary_known = 0;
  while (rings.read() < p.boundary_rings && !rings.done()) boundary_known += rings.next(e.raw).second;
  int keep = rings.read();
  sk.last_block_px = boundary_known;
  std::vector<double> means;  // of the significant blocks
  const double corr2 = static_cast<double>(p.corr_px) * p.corr_px;
  for (int below = 0; below < p.patience && !rings.done() && rings.read() < p.max_rings;) {
    double sum = 0;
    long known = 0;
    for (int i = 0; i < p.block_rings && !rings.done() && rings.read() < p.max_rings; ++i) {
      const auto [s, n] = rings.next(e.raw);
      sum += s;
      known += n;
    }
    const double m = known ? sum / static_cast<double>(known) - nf.offset_px : 0.0;
    const double detect = p.z * std::max(p.min_mean_px / p.z, nf.sigma_raw_px * std::sqrt(corr2 / static_cast<double>(std::max<long>(1, known))));
    if (known > 0 && m > detect) {
      means.push_back(m);
      keep = rings.read();
      sk.last_mean_px = m;
      sk.last_block_px = known;
      below = 0;
    } else {
      if (below == 0) sk.detect_px = detect;
      ++below;
    }
  }
  sk.rings = keep;
  sk.blocks = static_cast<int>(means.size());
  sk.decay_ratio = decay_ratio_of(means);
  reg.region_px = rings.mark(keep, reg.region);
  return sk;
}

Contact region_contact(const Gray8& core, const Gray8& measurable) {
  Contact c;
  const int W = core.width(), H = core.height();
  auto in = [&](int x, int y) { return x >= 0 && y >= 0 && x < W && y < H && core.at(x, y); };
  auto seen = [&](int x, int y) { return x >= 0 && y >= 0 && x < W && y < H && measurable.at(x, y); };
  constexpr int kDx[4] = {1, -1, 0, 0}, kDy[4] = {0, 0, 1, -1};
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      if (!core.at(x, y)) continue;
      bool edge = false, touch = !seen(x, y);
      for (int k = 0; k < 4; ++k) {
        const int xx = x + kDx[k], yy = y + kDy[k];
        if (in(xx, yy)) continue;
        edge = true;
        touch |= !seen(xx, yy);
      }
      if (!edge) continue;
      ++c.outline_px;
      c.outline.emplace_back(x, y);
      if (touch) {
        ++c.contact_px;
        c.contact.emplace_back(x, y);
      }
    }
  return c;
}

SkirtTail skirt_tail(const Rectification& rect, const Skirt& sk, const SkirtParams& sp, double camera_height) {
  const double z4 = camera_height * camera_height * camera_height * camera_height;
  const double dv = z4 / (rect.f * rect.f * rect.f * rect.baseline);
  const double n = static_cast<double>(sk.last_block_px);
  SkirtTail t;
  if (sk.blocks >= 2 && sk.decay_ratio > 0 && sk.decay_ratio <= kMaxDecayRatio) {
    t.correction_m3 = sk.last_mean_px * n * sk.decay_ratio / (1.0 - sk.decay_ratio) * dv;
    t.standard_m3 = 0.5 * t.correction_m3;
  } else {
    t.standard_m3 = sk.detect_px * n * sp.patience * dv / std::sqrt(3.0);
  }
  return t;
}

SkirtTail skirt_past_unmeasured(const Rectification& rect, const Region& reg, const Gray8& measurable, const Excess& e,
                                const NoiseFloor& nf, const Skirt& sk, const SkirtParams& sp, double camera_height) {
  const Contact edge = region_contact(reg.region, measurable);
  double sum_px = 0;
  for (const auto& [x, y] : edge.contact) {
    const float a = e.smooth.at(x, y);
    if (!reg.core.at(x, y) && std::isfinite(a)) sum_px += a - nf.offset_px;
  }
  SkirtTail t;
  if (sum_px <= 0) return t;
  const bool decays = sk.blocks >= 2 && sk.decay_ratio > 0 && sk.decay_ratio <= kMaxDecayRatio;
  const double r = decays ? sk.decay_ratio : kMaxDecayRatio;
  const double reach_px = sp.block_rings * (1.0 / (1.0 - r) - 0.5);
  const double z4 = camera_height * camera_height * camera_height * camera_height;
  const double v = sum_px * reach_px * z4 / (rect.f * rect.f * rect.f * rect.baseline);
  if (decays) {
    t.correction_m3 = v;
    t.standard_m3 = 0.5 * v;
  } else {
    t.standard_m3 = v / std::sqrt(3.0);
  }
  return t;
}

double largest_compact_blob(const Plane<float>& changed);

// The unmeasured area where a compact blob can be: the band at the left of
// the view (to the rightmost first-measurable pixel of a row, and a window
// more); elsewhere it is a border of a few pixels, too thin for one.
int band_columns(const Gray8& measurable) {
  int right = 0;
  for (int y = 0; y < measurable.height(); ++y) {
    int x = 0;
    while (x < measurable.width() && !measurable.at(x, y)) ++x;
    if (x < measurable.width()) right = std::max(right, x);
  }
  return std::min(measurable.width(), right + 2 * kChangeWindowRadius + 1);
}

double unmeasured_image_change(const Gray8& tare_left, const Gray8& load_left, const Gray8& measurable,
                               const Gray8& outside_left) {
  const int FW = load_left.width(), H = load_left.height();
  if (tare_left.width() != FW || tare_left.height() != H) return 0;
  const int W = band_columns(measurable);
  std::vector<int> hist(256, 0);
  long n = 0;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < FW; ++x)
      if (measurable.at(x, y)) {
        ++hist[static_cast<std::size_t>(std::abs(tare_left.at(x, y) - load_left.at(x, y)))];
        ++n;
      }
  int median = 0;
  for (long c = 0; median < 255 && (c += hist[static_cast<std::size_t>(median)]) < n / 2;) ++median;
  const int limit = std::max(kMinGreyChange, 4 * median);
  Plane<float> changed(W, H);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const bool in_band = !measurable.at(x, y) && (outside_left.empty() || !outside_left.at(x, y));
      changed.at(x, y) = !in_band ? kInf : std::abs(tare_left.at(x, y) - load_left.at(x, y)) > limit ? 1.0f : 0.0f;
    }
  return largest_compact_blob(changed) * W / FW;
}

double unmeasured_change(const Disparity& tare, const Disparity& load, const Gray8& measurable, const Gray8& outside_left,
                         double change_px) {
  const int FW = load.width(), H = load.height(), W = band_columns(measurable);
  // changed pixels of the unmeasured area inside the left view
  Plane<float> changed(W, H);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const bool in_band = !measurable.at(x, y) && (outside_left.empty() || !outside_left.at(x, y));
      const float a = tare.at(x, y), b = load.at(x, y);
      const bool fa = std::isfinite(a), fb = std::isfinite(b);
      changed.at(x, y) = !in_band || (!fa && !fb) ? kInf : (fa != fb || std::fabs(a - b) > change_px ? 1.0f : 0.0f);
    }
  return largest_compact_blob(changed) * W / FW;
}

// Where most of a 15 x 15 window changed (1, of 0 or 1; +inf not counted): a
// compact blob, not scattered noise; the largest connected one, as a share
// of the frame.
double largest_compact_blob(const Plane<float>& changed) {
  const int W = changed.width(), H = changed.height();
  const Plane<float> density = box_mean(changed, kChangeWindowRadius);
  cv::Mat dense(H, W, CV_8U);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const float d = density.at(x, y);
      dense.at<std::uint8_t>(y, x) = std::isfinite(d) && d > 0.5f ? 255 : 0;
    }
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(dense, labels, stats, centroids, 8, CV_32S);
  int largest = 0;
  for (int l = 1; l < n; ++l) largest = std::max(largest, stats.at<int>(l, cv::CC_STAT_AREA));
  return static_cast<double>(largest) / (static_cast<double>(W) * H);
}

void add_component(Uncertainty& u, const std::string& name, double standard_m3) {
  u.components.emplace_back(name, standard_m3);
  double s = 0;
  for (const auto& [n, v] : u.components) s += v * v;
  u.expanded_m3 = 2.0 * std::sqrt(s);
}

const std::vector<ReasonText>& inconsistency_table() {
  static const std::vector<ReasonText> t = {
      {kUnmeasuredContact, "unmeasured_contact", "the material region reaches the unmeasured area or the frame's edge: part of it is not seen"},
      {kPrismDisagrees, "prism_disagrees", "the grid integral and the prism sum disagree beyond their combined uncertainty"},
      {kFloorOffset, "floor_offset", "the empty floor is not on the reference: a tare from another scene, or the box moved"},
      {kNoEmptyFloor, "no_empty_floor", "no empty floor in view to check the reference against"},
      {kBelowReference, "below_reference", "part of the surface lies under the reference: false matches"},
      {kNoisy, "noisy", "the scene's disparity noise is beyond what the box stands behind"},
      {kCameraHeight, "camera_height", "the reference's distance from the camera disagrees with the declared mount height"},
      {kUnmeasuredChanged, "unmeasured_changed", "the unmeasured area changed since the tare: material may lie where the box cannot measure"},
  };
  return t;
}

std::vector<std::string> reason_names(std::uint32_t bits) {
  std::vector<std::string> out;
  for (const auto& r : inconsistency_table())
    if (bits & r.bit) out.emplace_back(r.name);
  return out;
}

}  // namespace sw::core
