#include "sw/core/stereo/refine.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace sw::core {
namespace {

// Below this summed squared gradient (normalised units) a window has no
// texture to refine from: keep the cost-curve estimate.
constexpr float kMinHessian = 0.5f;
// A refined value stays within this distance of the cost-curve estimate, so
// one bad window cannot throw a pixel far.
constexpr float kMaxStep = 0.5f;
// Neighbours differing by more than this (per step of 4-neighbour distance)
// mark a disparity edge.
constexpr float kEdgeStep = 1.0f;

struct FloatImage {
  int w = 0, h = 0;
  std::vector<float> v;  // two replicated pixels left and right of each row
  float* row(int y) { return v.data() + static_cast<std::size_t>(y) * (w + 4) + 2; }
  const float* row(int y) const { return v.data() + static_cast<std::size_t>(y) * (w + 4) + 2; }
};

FloatImage normalised(const Gray8& img) {
  // Sums from the histogram: integers, exact in double, so the same mean
  // and deviation as summing the pixels; then one value per grey level.
  std::array<std::uint64_t, 256> hist{};
  for (int y = 0; y < img.height(); ++y) {
    const std::uint8_t* r = img.row(y);
    for (int x = 0; x < img.width(); ++x) ++hist[r[x]];
  }
  double s = 0, ss = 0;
  for (int g = 0; g < 256; ++g) {
    s += static_cast<double>(hist[static_cast<std::size_t>(g)]) * g;
    ss += static_cast<double>(hist[static_cast<std::size_t>(g)]) * g * g;
  }
  const double n = static_cast<double>(img.width()) * img.height();
  const double mean = s / n;
  const double sd = std::sqrt(std::max(1e-6, ss / n - mean * mean));
  std::array<float, 256> value{};
  for (int g = 0; g < 256; ++g) value[static_cast<std::size_t>(g)] = static_cast<float>((g - mean) / sd);
  FloatImage f;
  f.w = img.width();
  f.h = img.height();
  f.v.resize(static_cast<std::size_t>(f.w + 4) * f.h);
  for (int y = 0; y < f.h; ++y) {
    float* r = f.row(y);
    const std::uint8_t* g = img.row(y);
    for (int x = 0; x < f.w; ++x) r[x] = value[g[x]];
    r[-2] = r[-1] = r[0];
    r[f.w] = r[f.w + 1] = r[f.w - 1];
  }
  return f;
}

// Binomial 1-4-6-4-1 (sigma = 1 px) smoothing in place, separable, fixed
// order of operations (not cv::GaussianBlur, whose SIMD paths may sum in a
// different order per architecture). It takes out the content near the
// sampling limit, where every interpolant's position error is largest.
void smooth(FloatImage& f) {
  std::vector<float> tmp(static_cast<std::size_t>(f.w));
  for (int y = 0; y < f.h; ++y) {
    float* r = f.row(y);
    for (int x = 0; x < f.w; ++x) tmp[static_cast<std::size_t>(x)] = (r[x - 2] + 4.0f * r[x - 1] + 6.0f * r[x] + 4.0f * r[x + 1] + r[x + 2]) * 0.0625f;
    for (int x = 0; x < f.w; ++x) r[x] = tmp[static_cast<std::size_t>(x)];
    r[-2] = r[-1] = r[0];
    r[f.w] = r[f.w + 1] = r[f.w - 1];
  }
  std::vector<float> col(static_cast<std::size_t>(f.w) * f.h);
  for (int y = 0; y < f.h; ++y) {
    const float* a = f.row(std::max(0, y - 2));
    const float* b = f.row(std::max(0, y - 1));
    const float* c = f.row(y);
    const float* d = f.row(std::min(f.h - 1, y + 1));
    const float* e = f.row(std::min(f.h - 1, y + 2));
    float* o = col.data() + static_cast<std::size_t>(y) * f.w;
    for (int x = 0; x < f.w; ++x) o[x] = (a[x] + 4.0f * b[x] + 6.0f * c[x] + 4.0f * d[x] + e[x]) * 0.0625f;
  }
  for (int y = 0; y < f.h; ++y) {
    float* r = f.row(y);
    const float* o = col.data() + static_cast<std::size_t>(y) * f.w;
    for (int x = 0; x < f.w; ++x) r[x] = o[x];
    r[-2] = r[-1] = r[0];
    r[f.w] = r[f.w + 1] = r[f.w - 1];
  }
}

// Catmull-Rom cubic interpolation along a row at position u, with its
// derivative: the value and slope of the same interpolant, so Gauss-Newton
// sees a consistent model. Its position error is far below that of linear
// interpolation (Keys 1981), which is what biased the first version of this
// stage. Rows carry 2 replicated pixels on each side.
struct Sample {
  float v, dv;
};
inline Sample cubic(const float* row, int w, float u) {
  u = std::clamp(u, 0.0f, static_cast<float>(w - 1));
  const int i = std::min(static_cast<int>(u), w - 2 < 0 ? 0 : w - 2);
  const float t = u - static_cast<float>(i);
  const float p0 = row[i - 1], p1 = row[i], p2 = row[i + 1], p3 = row[i + 2];
  const float a = -0.5f * p0 + 1.5f * p1 - 1.5f * p2 + 0.5f * p3;
  const float b = p0 - 2.5f * p1 + 2.0f * p2 - 0.5f * p3;
  const float c = -0.5f * p0 + 0.5f * p2;
  return {((a * t + b) * t + c) * t + p1, (3.0f * a * t + 2.0f * b) * t + c};
}

// Window sums of one iteration's normal equations, streamed: each band of
// rows keeps the horizontal (2r+1)-sums of the residual terms of its last
// 2r+1 rows in a ring and adds them vertically, so nothing image-sized is
// written but the result. Every sum adds its 2r+1 terms in one fixed order
// (no running sums): the bits do not depend on where a band starts, hence
// on the thread count, nor on the architecture.
struct Terms {
  std::vector<float> rj, jj, jjd;  // J r, J^2, J^2 d, per pixel of one row
  explicit Terms(std::size_t n) : rj(n, 0.0f), jj(n, 0.0f), jjd(n, 0.0f) {}
};

// out[x] = in[x - r] + ... + in[x + r], fixed order; `in` has r zeros on
// both sides.
void hsum(const float* in, int W, int r, float* out) {
  for (int x = 0; x < W; ++x) out[x] = in[x];
  for (int k = 1; k <= 2 * r; ++k)
    for (int x = 0; x < W; ++x) out[x] += in[x + k];
}

}  // namespace

void refine_subpixel(const Gray8& left, const Gray8& right, Disparity& disp, int radius, int iterations, Executor& ex,
                     StageTimes* times) {
  using Clock = std::chrono::steady_clock;
  auto t0 = Clock::now();
  auto lap = [&](const std::string& stage) {
    const auto t = Clock::now();
    if (times) times->emplace_back(stage, std::chrono::duration<double, std::milli>(t - t0).count());
    t0 = t;
  };
  const int W = disp.width(), H = disp.height();
  FloatImage il, ir;
  ex.run(2, [&](int k) {
    FloatImage& f = k == 0 ? il : ir;
    f = normalised(k == 0 ? left : right);
    smooth(f);
  });
  lap("images");
  const std::size_t n = static_cast<std::size_t>(W) * H;
  std::vector<float> start(n);
  // Pixels next to a disparity edge take part neither as a voter nor as a
  // refined value: a window across an edge would blend two surfaces.
  std::vector<std::uint8_t> use(n, 0);
  parallel_ranges(ex, H, ex.concurrency(), [&](int ya, int yb) {
    for (int y = ya; y < yb; ++y) {
      const float* d = disp.row(y);
      const float* up = disp.row(std::max(0, y - 1));
      const float* dn = disp.row(std::min(H - 1, y + 1));
      std::copy_n(d, W, start.data() + static_cast<std::size_t>(y) * W);
      std::uint8_t* u = use.data() + static_cast<std::size_t>(y) * W;
      // |e - d| <= step is false for an invalid (+inf) neighbour too
      auto near = [](float e, float dv, float step) { return std::fabs(e - dv) <= step ? 1 : 0; };
      for (int x = 0; x < W; ++x) {
        const int xl = std::max(0, x - 1), xr = std::min(W - 1, x + 1);
        const float v = d[x];
        const int ok = near(d[xl], v, kEdgeStep) & near(d[xr], v, kEdgeStep) & near(up[x], v, kEdgeStep) &
                       near(dn[x], v, kEdgeStep) & near(up[xl], v, 2 * kEdgeStep) & near(up[xr], v, 2 * kEdgeStep) &
                       near(dn[xl], v, 2 * kEdgeStep) & near(dn[xr], v, 2 * kEdgeStep);
        u[x] = static_cast<std::uint8_t>(ok & (v != std::numeric_limits<float>::infinity() ? 1 : 0));
      }
    }
  });

  lap("edges");
  // Each voter j linearises its residual at its own disparity d_j:
  // r_j(d) ~ r_j + J_j (d - d_j). The window's common d minimises the sum of
  // squares: d = (sum J^2 d_j - sum J r_j) / sum J^2. An iteration reads
  // `from` and writes `to`, so bands never see each other's updates.
  Disparity other(W, H);
  const int r = radius, span = 2 * radius + 1;
  for (int it = 0; it < iterations; ++it) {
    const Disparity& from = it % 2 == 0 ? disp : other;
    Disparity& to = it % 2 == 0 ? other : disp;
    parallel_ranges(ex, H, ex.concurrency(), [&](int y0, int y1) {
      const std::size_t Wp = static_cast<std::size_t>(W + 2 * r);
      Terms raw(Wp);                                     // one row, r zeros each side
      std::vector<Terms> ring(static_cast<std::size_t>(span), Terms(static_cast<std::size_t>(W)));
      Terms acc(static_cast<std::size_t>(W));
      const int first = std::max(0, y0 - r), last = std::min(H - 1, y1 - 1 + r);
      for (int yy = first; yy <= last; ++yy) {
        // residual IL(x) - IR(x - d); d(res)/d(d) = IR'(x - d)
        const float* d = from.row(yy);
        const std::uint8_t* u = use.data() + static_cast<std::size_t>(yy) * W;
        for (int x = 0; x < W; ++x) {
          const std::size_t i = static_cast<std::size_t>(x + r);
          if (!u[x]) {
            raw.rj[i] = raw.jj[i] = raw.jjd[i] = 0.0f;
            continue;
          }
          const Sample sr = cubic(ir.row(yy), W, static_cast<float>(x) - d[x]);
          const float res = il.row(yy)[x] - sr.v;
          raw.rj[i] = res * sr.dv;
          raw.jj[i] = sr.dv * sr.dv;
          raw.jjd[i] = raw.jj[i] * d[x];
        }
        Terms& h = ring[static_cast<std::size_t>(yy % span)];
        hsum(raw.rj.data(), W, r, h.rj.data());
        hsum(raw.jj.data(), W, r, h.jj.data());
        hsum(raw.jjd.data(), W, r, h.jjd.data());
        const int y = yy - r;  // the row whose window is now complete
        if (y < y0 && yy != last) continue;
        for (int yo = std::max(y, y0); yo <= (yy == last ? y1 - 1 : y); ++yo) {
          // rows yo-r .. yo+r inside the image, top to bottom
          const int a = std::max(0, yo - r), b = std::min(H - 1, yo + r);
          const Terms& t0 = ring[static_cast<std::size_t>(a % span)];
          std::copy(t0.rj.begin(), t0.rj.end(), acc.rj.begin());
          std::copy(t0.jj.begin(), t0.jj.end(), acc.jj.begin());
          std::copy(t0.jjd.begin(), t0.jjd.end(), acc.jjd.begin());
          for (int k = a + 1; k <= b; ++k) {
            const Terms& t = ring[static_cast<std::size_t>(k % span)];
            for (int x = 0; x < W; ++x) {
              acc.rj[static_cast<std::size_t>(x)] += t.rj[static_cast<std::size_t>(x)];
              acc.jj[static_cast<std::size_t>(x)] += t.jj[static_cast<std::size_t>(x)];
              acc.jjd[static_cast<std::size_t>(x)] += t.jjd[static_cast<std::size_t>(x)];
            }
          }
          const float* din = from.row(yo);
          float* dout = to.row(yo);
          const std::uint8_t* uo = use.data() + static_cast<std::size_t>(yo) * W;
          const float* st = start.data() + static_cast<std::size_t>(yo) * W;
          for (int x = 0; x < W; ++x) {
            const std::size_t i = static_cast<std::size_t>(x);
            float v = din[x];
            if (uo[x] && acc.jj[i] >= kMinHessian)
              v = std::clamp((acc.jjd[i] - acc.rj[i]) / acc.jj[i], st[x] - kMaxStep, st[x] + kMaxStep);
            dout[x] = v;
          }
        }
      }
    });
    lap("iteration" + std::to_string(it + 1));
  }
  if (iterations % 2 == 1) disp = std::move(other);
}

}  // namespace sw::core
