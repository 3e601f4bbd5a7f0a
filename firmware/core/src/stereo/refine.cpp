#include "sw/core/stereo/refine.hpp"

#include <algorithm>
#include <cmath>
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
  double s = 0, ss = 0;
  for (int y = 0; y < img.height(); ++y)
    for (int x = 0; x < img.width(); ++x) {
      s += img.at(x, y);
      ss += double{img.at(x, y)} * img.at(x, y);
    }
  const double n = static_cast<double>(img.width()) * img.height();
  const double mean = s / n;
  const double sd = std::sqrt(std::max(1e-6, ss / n - mean * mean));
  FloatImage f;
  f.w = img.width();
  f.h = img.height();
  f.v.assign(static_cast<std::size_t>(f.w + 4) * f.h, 0.0f);
  for (int y = 0; y < f.h; ++y) {
    float* r = f.row(y);
    for (int x = 0; x < f.w; ++x) r[x] = static_cast<float>((img.at(x, y) - mean) / sd);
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

// In-place separable box sums of radius r (zero outside the image) of
// several arrays at once, as running sums: add the entering value, subtract
// the leaving one. Fixed order, so identical bits on every architecture.
void box_sums(std::vector<std::vector<float>*> arrays, int W, int H, int r, Executor& ex) {
  const std::size_t n = static_cast<std::size_t>(W) * H;
  std::vector<std::vector<float>> tmp(arrays.size(), std::vector<float>(n));
  parallel_ranges(ex, H, ex.concurrency(), [&](int y0, int y1) {
    for (std::size_t a = 0; a < arrays.size(); ++a)
      for (int y = y0; y < y1; ++y) {
        const float* s = arrays[a]->data() + static_cast<std::size_t>(y) * W;
        float* d = tmp[a].data() + static_cast<std::size_t>(y) * W;
        float acc = 0.0f;
        for (int k = 0; k < std::min(r, W); ++k) acc += s[k];
        for (int x = 0; x < W; ++x) {
          if (x + r < W) acc += s[x + r];
          d[x] = acc;
          if (x - r >= 0) acc -= s[x - r];
        }
      }
  });
  // vertical: per column strip, running sums down the rows
  parallel_ranges(ex, W, ex.concurrency(), [&](int x0, int x1) {
    const int cw = x1 - x0;
    std::vector<float> acc(static_cast<std::size_t>(cw));
    for (std::size_t a = 0; a < arrays.size(); ++a) {
      std::fill(acc.begin(), acc.end(), 0.0f);
      const float* s = tmp[a].data();
      float* d = arrays[a]->data();
      for (int k = 0; k < std::min(r, H); ++k)
        for (int x = 0; x < cw; ++x) acc[static_cast<std::size_t>(x)] += s[static_cast<std::size_t>(k) * W + x0 + x];
      for (int y = 0; y < H; ++y) {
        if (y + r < H) {
          const float* in = s + static_cast<std::size_t>(y + r) * W + x0;
          for (int x = 0; x < cw; ++x) acc[static_cast<std::size_t>(x)] += in[x];
        }
        float* o = d + static_cast<std::size_t>(y) * W + x0;
        for (int x = 0; x < cw; ++x) o[x] = acc[static_cast<std::size_t>(x)];
        if (y - r >= 0) {
          const float* out = s + static_cast<std::size_t>(y - r) * W + x0;
          for (int x = 0; x < cw; ++x) acc[static_cast<std::size_t>(x)] -= out[x];
        }
      }
    }
  });
}

}  // namespace

void refine_subpixel(const Gray8& left, const Gray8& right, Disparity& disp, int radius, int iterations, Executor& ex) {
  const int W = disp.width(), H = disp.height();
  FloatImage il, ir;
  ex.run(2, [&](int k) {
    FloatImage& f = k == 0 ? il : ir;
    f = normalised(k == 0 ? left : right);
    smooth(f);
  });
  const std::size_t n = static_cast<std::size_t>(W) * H;
  std::vector<float> start(n), rj(n), jj(n), jjd(n);
  // Pixels next to a disparity edge take part neither as a voter nor as a
  // refined value: a window across an edge would blend two surfaces.
  std::vector<std::uint8_t> use(n, 0);
  parallel_ranges(ex, H, ex.concurrency(), [&](int ya, int yb) {
  for (int y = ya; y < yb; ++y)
    for (int x = 0; x < W; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * W + x;
      const float d = disp.at(x, y);
      start[i] = d;
      if (!std::isfinite(d)) continue;
      bool smooth_here = true;
      for (int dy = -1; dy <= 1 && smooth_here; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int xx = x + dx, yy = y + dy;
          if (xx < 0 || yy < 0 || xx >= W || yy >= H) continue;
          const float e = disp.at(xx, yy);
          if (!std::isfinite(e) || std::fabs(e - d) > kEdgeStep * static_cast<float>(std::abs(dx) + std::abs(dy))) {
            smooth_here = false;
            break;
          }
        }
      use[i] = smooth_here ? 1 : 0;
    }
  });

  for (int it = 0; it < iterations; ++it) {
    // Each voter j linearises its residual at its own disparity d_j:
    // r_j(d) ~ r_j + J_j (d - d_j). The window's common d minimises the sum
    // of squares: d = (sum J^2 d_j - sum J r_j) / sum J^2.
    parallel_ranges(ex, H, ex.concurrency(), [&](int y0, int y1) {
      for (int y = y0; y < y1; ++y) {
        const float* d = disp.row(y);
        for (int x = 0; x < W; ++x) {
          const std::size_t i = static_cast<std::size_t>(y) * W + x;
          if (!use[i]) {
            rj[i] = jj[i] = jjd[i] = 0.0f;
            continue;
          }
          // residual IL(x) - IR(x - d); d(res)/d(d) = IR'(x - d)
          const Sample sr = cubic(ir.row(y), W, static_cast<float>(x) - d[x]);
          const float res = il.row(y)[x] - sr.v;
          const float jac = sr.dv;
          rj[i] = res * jac;
          jj[i] = jac * jac;
          jjd[i] = jj[i] * d[x];
        }
      }
    });
    box_sums({&rj, &jj, &jjd}, W, H, radius, ex);
    parallel_ranges(ex, H, ex.concurrency(), [&](int y0, int y1) {
      for (int y = y0; y < y1; ++y) {
        float* d = disp.row(y);
        for (int x = 0; x < W; ++x) {
          const std::size_t i = static_cast<std::size_t>(y) * W + x;
          if (!use[i] || jj[i] < kMinHessian) continue;
          const float target = (jjd[i] - rj[i]) / jj[i];
          d[x] = std::clamp(target, start[i] - kMaxStep, start[i] + kMaxStep);
        }
      }
    });
  }
}

}  // namespace sw::core
