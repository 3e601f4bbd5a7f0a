#include "sw/core/stereo/refine.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <string>
#include <vector>

#include "stereo/refine_rows.hpp"
#include "sw/core/util/uninit_vector.hpp"

namespace sw::core {
namespace {

// Below this summed squared gradient (locally normalised units) a window
// has no texture to refine from: keep the cost-curve estimate. Globally
// normalised, a third of a low-contrast floor fell under it and kept the
// cost-curve fit's locking (+-0.1 px); locally normalised, hardly a window
// does (a tenth of it refined the same volume to 0.01 %).
constexpr float kMinHessian = 0.5f;
// A refined value stays within this distance of the cost-curve estimate, so
// one bad window cannot throw a pixel far.
constexpr float kMaxStep = 0.5f;
// Neighbours differing by more than this (per step of 4-neighbour distance)
// mark a disparity edge.
constexpr float kEdgeStep = 1.0f;

struct FloatImage {
  int w = 0, h = 0;
  UninitVector<float> v;  // two replicated pixels left and right of each row (all written by prepared)
  float* row(int y) { return v.data() + static_cast<std::size_t>(y) * (w + 4) + 2; }
  const float* row(int y) const { return v.data() + static_cast<std::size_t>(y) * (w + 4) + 2; }
};

// The two replicated pixels at each end of a FloatImage row.
void replicate_ends(float* r, int w) {
  r[-2] = r[-1] = r[0];
  r[w] = r[w + 1] = r[w - 1];
}

// Each pixel's photometric frame: the mean and deviation of the smoothed
// image over the (2 kLocalRadius + 1)^2 pixels around it. The two cameras
// see a surface through different parts of their lenses (vignetting), with
// their own gain and offset and the same ambient light: a global
// normalisation leaves a local gain and offset mismatch, and its residual,
// correlated with the gradient, moved the estimate by up to a tenth of a
// pixel in blobs of the texture's size (0.09 px deviation of a 15 px mean,
// against 0.06 with the mismatch taken out of the render). Locally
// normalised, a shifted copy stays a shifted copy whatever the gain and
// offset. 15 x 15: twice the refinement's window, so the frame barely moves
// within it. kMinLocalSd: a window flatter than two grey levels is noise and
// is not scaled up further.
constexpr int kLocalRadius = 7;
constexpr float kMinLocalSd = 2.0f;

// The binomial 1-4-6-4-1 smoothing (sigma = 1 px), separable, in
// integers, exactly (not cv::GaussianBlur, whose SIMD paths may round
// differently per architecture): one pass, a ring of five rows smoothed
// along feeding each output row; the sums (up to 256 x 255) are exact in
// float. The smoothing takes out the content near the sampling limit,
// where every interpolant's position error is largest.
FloatImage smoothed(const Gray8& img) {
  FloatImage f;
  f.w = img.width();
  f.h = img.height();
  f.v.resize(static_cast<std::size_t>(f.w + 4) * f.h);
  const auto w = static_cast<std::size_t>(f.w);
  std::vector<std::uint8_t> padded(w + 4);
  std::array<std::vector<std::uint16_t>, 5> ring;
  for (auto& r : ring) r.resize(w);
  auto smooth_row_along = [&](int y) {
    const std::uint8_t* g = img.row(y);
    std::copy_n(g, w, padded.data() + 2);
    padded[0] = padded[1] = g[0];
    padded[w + 2] = padded[w + 3] = g[w - 1];
    refine_rows::smooth_along(padded.data() + 2, f.w, ring[static_cast<std::size_t>(y % 5)].data());
  };
  for (int y = 0; y < std::min(2, f.h); ++y) smooth_row_along(y);
  for (int y = 0; y < f.h; ++y) {
    if (y + 2 < f.h) smooth_row_along(y + 2);
    const std::uint16_t* rows[5];
    for (int k = 0; k < 5; ++k) rows[k] = ring[static_cast<std::size_t>(std::clamp(y - 2 + k, 0, f.h - 1) % 5)].data();
    refine_rows::smooth_down(rows, f.w, 0.0f, 1.0f, f.row(y));
  }
  return f;
}

// The smoothed image in its local frame, in place: (s - 256 mean) /
// (256 max(deviation, kMinLocalSd)), the mean and deviation those of the
// grey levels over the window (the smoothing's weights sum to 256; any
// smooth frame serves, as long as both images get the same). The window
// sums are exact integers (at most 225 x 255^2 < 2^24, so exact in float
// too), slid down the columns and along the rows, rows and columns past
// the ends repeated; the rest is one fixed sequence of IEEE operations per
// pixel (correctly rounded square root and division, refine_rows::
// local_frame): the same bits everywhere.
void normalise_locally(const Gray8& img, FloatImage& f) {
  const int W = f.w, H = f.h, R = kLocalRadius, span = 2 * R + 1;
  const float inv_n = 1.0f / static_cast<float>(span * span);
  std::vector<std::int32_t> c1(static_cast<std::size_t>(W + 2 * R), 0), c2(c1.size(), 0);  // column sums, ends repeated
  std::vector<std::int32_t> h1(static_cast<std::size_t>(W)), h2(h1.size());
  auto column_add = [&](int y, std::int32_t sign) {
    const std::uint8_t* g = img.row(std::clamp(y, 0, H - 1));
    for (int x = 0; x < W; ++x) {
      const std::int32_t v = g[x];
      c1[static_cast<std::size_t>(x + R)] += sign * v;
      c2[static_cast<std::size_t>(x + R)] += sign * v * v;
    }
  };
  for (int k = -R; k <= R; ++k) column_add(k, 1);
  for (int y = 0; y < H; ++y) {
    if (y > 0) {
      column_add(y + R, 1);
      column_add(y - 1 - R, -1);
    }
    for (int k = 0; k < R; ++k) {
      c1[static_cast<std::size_t>(k)] = c1[static_cast<std::size_t>(R)];
      c2[static_cast<std::size_t>(k)] = c2[static_cast<std::size_t>(R)];
      c1[static_cast<std::size_t>(W + R + k)] = c1[static_cast<std::size_t>(W + R - 1)];
      c2[static_cast<std::size_t>(W + R + k)] = c2[static_cast<std::size_t>(W + R - 1)];
    }
    std::int32_t s1 = 0, s2 = 0;
    for (int k = 0; k < span; ++k) {
      s1 += c1[static_cast<std::size_t>(k)];
      s2 += c2[static_cast<std::size_t>(k)];
    }
    for (int x = 0; x < W; ++x) {
      h1[static_cast<std::size_t>(x)] = s1;
      h2[static_cast<std::size_t>(x)] = s2;
      if (x + 1 < W) {
        s1 += c1[static_cast<std::size_t>(x + span)] - c1[static_cast<std::size_t>(x)];
        s2 += c2[static_cast<std::size_t>(x + span)] - c2[static_cast<std::size_t>(x)];
      }
    }
    float* out = f.row(y);
    refine_rows::local_frame(h1.data(), h2.data(), W, inv_n, kMinLocalSd, out);
    replicate_ends(out, W);
  }
}

FloatImage prepared(const Gray8& img) {
  FloatImage f = smoothed(img);
  normalise_locally(img, f);
  return f;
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
    f = prepared(k == 0 ? left : right);
  });
  lap("images");
  if (iterations < 1) return;
  // Each voter j linearises its residual at its own disparity d_j:
  // r_j(d) ~ r_j + J_j (d - d_j). The window's common d minimises the sum of
  // squares: d = (sum J^2 d_j - sum J r_j) / sum J^2.
  //
  // The iterations run as one pipeline down each band of rows: a row of
  // iteration k's map is made as soon as the window sums of the rows up to
  // r below it are complete, and goes straight into iteration k + 1, so the
  // images, the edge mask and the map are read from memory once for all
  // iterations (a pass per iteration streamed them from memory each time).
  // Iteration k's rows are kept in a ring of 2r + 2 until iteration k + 1
  // has used them; the last iteration writes the map in place. The map it
  // overwrites is the start (the clamp's centre) and the first iteration's
  // input: row y is written after every iteration has read it, as the
  // iterations trail each other by r rows. A band works on the rows of K r
  // past each of its ends too (iteration k makes (K - k) r rows more each
  // side, for the next one's windows); those belong to the neighbouring
  // band, which may overwrite them: they are read from copies taken before
  // (with one row more, for the edge mask of the last).
  //
  // Pixels next to a disparity edge take part neither as a voter nor as a
  // refined value: a window across an edge would blend two surfaces. The
  // mask of a row is made from the map as it was when the first iteration
  // takes the row in, and kept in a ring until the last has made it.
  const int r = radius, span = 2 * radius + 1, K = iterations, reach = K * radius + 1;
  const int parts = std::max(1, std::min(ex.concurrency(), H));
  std::vector<int> band_start(static_cast<std::size_t>(parts) + 1);  // band i: rows band_start[i] .. [i + 1] - 1
  for (int i = 0; i <= parts; ++i)
    band_start[static_cast<std::size_t>(i)] = static_cast<int>(static_cast<long long>(H) * i / parts);
  // boundary i (between bands i - 1 and i): rows band_start[i] - reach .. + reach - 1
  const auto Ws = static_cast<std::size_t>(W);
  std::vector<float> halo(static_cast<std::size_t>(parts) * static_cast<std::size_t>(2 * reach) * Ws);
  auto halo_row = [&](int boundary, int y) {
    const int k = y - (band_start[static_cast<std::size_t>(boundary)] - reach);
    return halo.data() + (static_cast<std::size_t>(boundary) * static_cast<std::size_t>(2 * reach) + static_cast<std::size_t>(k)) * Ws;
  };
  for (int i = 1; i < parts; ++i)
    for (int y = std::max(0, band_start[static_cast<std::size_t>(i)] - reach);
         y < std::min(H, band_start[static_cast<std::size_t>(i)] + reach); ++y)
      std::copy_n(disp.row(y), W, halo_row(i, y));

  ex.run(parts, [&](int band) {
    const int y0 = band_start[static_cast<std::size_t>(band)], y1 = band_start[static_cast<std::size_t>(band) + 1];
    // the map as it was before the iterations: the band's own rows in place
    // (not yet overwritten when read), the others' from the copies
    auto before = [&](int yy) -> const float* {
      if (yy < y0) return halo_row(band, yy);
      if (yy >= y1) return halo_row(band + 1, yy);
      return disp.row(yy);
    };
    const int use_rows = K * r + 2;
    std::vector<std::uint8_t> use(static_cast<std::size_t>(use_rows) * Ws);
    auto use_row = [&](int yy) { return use.data() + static_cast<std::size_t>(yy % use_rows) * Ws; };
    struct Stage {
      int lo, hi;                // the rows it makes
      Terms raw, acc;            // one row's terms (r zeros each side), one row's window sums
      std::vector<Terms> ring;   // the horizontal sums of the last 2r + 1 rows
      std::vector<float> made;   // its rows, a ring of 2r + 2 (not for the last stage)
      std::vector<const float*> rows_rj, rows_jj, rows_jjd;
    };
    std::vector<Stage> stages;
    stages.reserve(static_cast<std::size_t>(K));
    for (int k = 0; k < K; ++k) {
      const int extra = (K - 1 - k) * r;
      stages.push_back({std::max(0, y0 - extra), std::min(H, y1 + extra), Terms(static_cast<std::size_t>(W + 2 * r)),
                        Terms(Ws), std::vector<Terms>(static_cast<std::size_t>(span), Terms(Ws)),
                        std::vector<float>(k + 1 < K ? static_cast<std::size_t>(span + 1) * Ws : 0),
                        std::vector<const float*>(static_cast<std::size_t>(span)),
                        std::vector<const float*>(static_cast<std::size_t>(span)),
                        std::vector<const float*>(static_cast<std::size_t>(span))});
    }
    auto made_row = [&](int k, int y) { return stages[static_cast<std::size_t>(k)].made.data() + static_cast<std::size_t>(y % (span + 1)) * Ws; };
    // Row yy of iteration k's input, d: its terms, and every row of
    // iteration k whose window is then complete, passed on.
    auto push = [&](auto& self, int k, int yy, const float* d) -> void {
      Stage& s = stages[static_cast<std::size_t>(k)];
      // residual IL(x) - IR(x - d); d(res)/d(d) = IR'(x - d)
      refine_rows::terms(il.row(yy), ir.row(yy), W, d, use_row(yy), s.raw.rj.data() + r, s.raw.jj.data() + r,
                         s.raw.jjd.data() + r);
      Terms& h = s.ring[static_cast<std::size_t>(yy % span)];
      refine_rows::window_sum(s.raw.rj.data(), W, r, h.rj.data());
      refine_rows::window_sum(s.raw.jj.data(), W, r, h.jj.data());
      refine_rows::window_sum(s.raw.jjd.data(), W, r, h.jjd.data());
      const int last = std::min(H - 1, s.hi - 1 + r);
      const int y = yy - r;  // the row whose window is now complete
      if (y < s.lo && yy != last) return;
      for (int yo = std::max(y, s.lo); yo <= (yy == last ? s.hi - 1 : y); ++yo) {
        // rows yo-r .. yo+r inside the image, top to bottom
        const int a = std::max(0, yo - r), b = std::min(H - 1, yo + r);
        for (int q = a; q <= b; ++q) {
          const Terms& t = s.ring[static_cast<std::size_t>(q % span)];
          s.rows_rj[static_cast<std::size_t>(q - a)] = t.rj.data();
          s.rows_jj[static_cast<std::size_t>(q - a)] = t.jj.data();
          s.rows_jjd[static_cast<std::size_t>(q - a)] = t.jjd.data();
        }
        refine_rows::sum_rows(s.rows_rj.data(), b - a + 1, W, s.acc.rj.data());
        refine_rows::sum_rows(s.rows_jj.data(), b - a + 1, W, s.acc.jj.data());
        refine_rows::sum_rows(s.rows_jjd.data(), b - a + 1, W, s.acc.jjd.data());
        const float* din = k == 0 ? before(yo) : made_row(k - 1, yo);
        float* dout = k + 1 == K ? disp.row(yo) : made_row(k, yo);
        // the last iteration in place: each value is read before it is written
        refine_rows::update_row({din, use_row(yo), before(yo), s.acc.rj.data(), s.acc.jj.data(), s.acc.jjd.data(),
                                 kMinHessian, kMaxStep, dout},
                                W);
        if (k + 1 < K) self(self, k + 1, yo, dout);
      }
    };
    for (int yy = std::max(0, stages[0].lo - r); yy <= std::min(H - 1, stages[0].hi - 1 + r); ++yy) {
      refine_rows::edges(before(std::max(0, yy - 1)), before(yy), before(std::min(H - 1, yy + 1)), W, kEdgeStep, use_row(yy));
      push(push, 0, yy, before(yy));
    }
  });
  lap("iterations");
}

}  // namespace sw::core
