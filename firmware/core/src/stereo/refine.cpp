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
  UninitVector<float> v;  // two replicated pixels left and right of each row (all written by prepared)
  float* row(int y) { return v.data() + static_cast<std::size_t>(y) * (w + 4) + 2; }
  const float* row(int y) const { return v.data() + static_cast<std::size_t>(y) * (w + 4) + 2; }
};

// The two replicated pixels at each end of a FloatImage row.
void replicate_ends(float* r, int w) {
  r[-2] = r[-1] = r[0];
  r[w] = r[w + 1] = r[w - 1];
}

// The image smoothed by the binomial 1-4-6-4-1 (sigma = 1 px), separable,
// and normalised to (g - mean) / deviation of the image. The smoothing
// takes out the content near the sampling limit, where every interpolant's
// position error is largest. It runs in integers, exactly (not
// cv::GaussianBlur, whose SIMD paths may round differently per
// architecture), and the normalisation is one subtraction and one product
// per pixel in float: the same bits everywhere. Smoothing and normalising
// commute (the weights sum to 256 x 256); the mean and deviation come from
// exact integer sums. One pass: a ring of five rows smoothed along feeds
// each output row.
FloatImage prepared(const Gray8& img) {
  FloatImage f;
  f.w = img.width();
  f.h = img.height();
  f.v.resize(static_cast<std::size_t>(f.w + 4) * f.h);
  const auto w = static_cast<std::size_t>(f.w);
  std::uint64_t s = 0, ss = 0;
  for (int y = 0; y < f.h; ++y) {
    const refine_rows::RowMoments m = refine_rows::row_moments(img.row(y), f.w);
    s += m.sum;
    ss += m.sum_sq;
  }
  const double n = static_cast<double>(f.w) * f.h;
  const double mean = static_cast<double>(s) / n;
  const double sd = std::sqrt(std::max(1e-6, static_cast<double>(ss) / n - mean * mean));
  const auto offset = static_cast<float>(256.0 * mean), scale = static_cast<float>(1.0 / (256.0 * sd));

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
    refine_rows::smooth_down(rows, f.w, offset, scale, f.row(y));
    replicate_ends(f.row(y), f.w);
  }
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
  const std::size_t n = static_cast<std::size_t>(W) * H;
  UninitVector<float> start(n);  // both written in full, row by row, below
  // Pixels next to a disparity edge take part neither as a voter nor as a
  // refined value: a window across an edge would blend two surfaces.
  UninitVector<std::uint8_t> use(n);
  parallel_ranges(ex, H, ex.concurrency(), [&](int ya, int yb) {
    for (int y = ya; y < yb; ++y) {
      const float* d = disp.row(y);
      const float* up = disp.row(std::max(0, y - 1));
      const float* dn = disp.row(std::min(H - 1, y + 1));
      std::copy_n(d, W, start.data() + static_cast<std::size_t>(y) * W);
      refine_rows::edges(up, d, dn, W, kEdgeStep, use.data() + static_cast<std::size_t>(y) * W);
    }
  });

  lap("edges");
  // Each voter j linearises its residual at its own disparity d_j:
  // r_j(d) ~ r_j + J_j (d - d_j). The window's common d minimises the sum of
  // squares: d = (sum J^2 d_j - sum J r_j) / sum J^2.
  //
  // An iteration updates the map in place, and still every window sees only
  // the previous iteration's values: a row's terms read that row alone, and
  // a band updates row y only after the terms of rows up to y + r, so the
  // rows it reads later are not yet written. Only the r rows past each end
  // of a band belong to the neighbouring band, which may update them before
  // this band reads them: they are read from copies taken before the
  // iteration. (A second image-sized map, the earlier way, was faulted in
  // afresh every frame: ~1.3 ms at 1.6 MP.)
  const int r = radius, span = 2 * radius + 1;
  const int parts = std::max(1, std::min(ex.concurrency(), H));
  std::vector<int> band_start(static_cast<std::size_t>(parts) + 1);  // band i: rows band_start[i] .. [i + 1] - 1
  for (int i = 0; i <= parts; ++i)
    band_start[static_cast<std::size_t>(i)] = static_cast<int>(static_cast<long long>(H) * i / parts);
  // boundary i (between bands i - 1 and i): rows band_start[i] - r .. + r - 1
  std::vector<float> halo(static_cast<std::size_t>(parts) * static_cast<std::size_t>(2 * r) * static_cast<std::size_t>(W));
  auto halo_row = [&](int boundary, int y) {
    const int k = y - (band_start[static_cast<std::size_t>(boundary)] - r);
    return halo.data() + (static_cast<std::size_t>(boundary) * static_cast<std::size_t>(2 * r) + static_cast<std::size_t>(k)) *
                             static_cast<std::size_t>(W);
  };
  for (int it = 0; it < iterations; ++it) {
    for (int i = 1; i < parts; ++i)
      for (int y = std::max(0, band_start[static_cast<std::size_t>(i)] - r);
           y < std::min(H, band_start[static_cast<std::size_t>(i)] + r); ++y)
        std::copy_n(disp.row(y), W, halo_row(i, y));
    ex.run(parts, [&](int band) {
      const int y0 = band_start[static_cast<std::size_t>(band)], y1 = band_start[static_cast<std::size_t>(band) + 1];
      // the previous iteration's row yy: its own rows in place, the others' from the copies
      auto before = [&](int yy) -> const float* {
        if (yy < y0) return halo_row(band, yy);
        if (yy >= y1) return halo_row(band + 1, yy);
        return disp.row(yy);
      };
      const std::size_t Wp = static_cast<std::size_t>(W + 2 * r);
      Terms raw(Wp);                                     // one row, r zeros each side
      std::vector<Terms> ring(static_cast<std::size_t>(span), Terms(static_cast<std::size_t>(W)));
      Terms acc(static_cast<std::size_t>(W));
      std::vector<const float*> rows_rj(static_cast<std::size_t>(span)), rows_jj(rows_rj.size()), rows_jjd(rows_rj.size());
      const int first = std::max(0, y0 - r), last = std::min(H - 1, y1 - 1 + r);
      for (int yy = first; yy <= last; ++yy) {
        // residual IL(x) - IR(x - d); d(res)/d(d) = IR'(x - d)
        refine_rows::terms(il.row(yy), ir.row(yy), W, before(yy), use.data() + static_cast<std::size_t>(yy) * W,
                           raw.rj.data() + r, raw.jj.data() + r, raw.jjd.data() + r);
        Terms& h = ring[static_cast<std::size_t>(yy % span)];
        refine_rows::window_sum(raw.rj.data(), W, r, h.rj.data());
        refine_rows::window_sum(raw.jj.data(), W, r, h.jj.data());
        refine_rows::window_sum(raw.jjd.data(), W, r, h.jjd.data());
        const int y = yy - r;  // the row whose window is now complete
        if (y < y0 && yy != last) continue;
        for (int yo = std::max(y, y0); yo <= (yy == last ? y1 - 1 : y); ++yo) {
          // rows yo-r .. yo+r inside the image, top to bottom
          const int a = std::max(0, yo - r), b = std::min(H - 1, yo + r);
          for (int k = a; k <= b; ++k) {
            const Terms& t = ring[static_cast<std::size_t>(k % span)];
            rows_rj[k - a] = t.rj.data();
            rows_jj[k - a] = t.jj.data();
            rows_jjd[k - a] = t.jjd.data();
          }
          refine_rows::sum_rows(rows_rj.data(), b - a + 1, W, acc.rj.data());
          refine_rows::sum_rows(rows_jj.data(), b - a + 1, W, acc.jj.data());
          refine_rows::sum_rows(rows_jjd.data(), b - a + 1, W, acc.jjd.data());
          // in place: each value is read before it is written
          refine_rows::update_row({disp.row(yo), use.data() + static_cast<std::size_t>(yo) * W,
                                   start.data() + static_cast<std::size_t>(yo) * W, acc.rj.data(), acc.jj.data(),
                                   acc.jjd.data(), kMinHessian, kMaxStep, disp.row(yo)},
                                  W);
        }
      }
    });
    lap("iteration" + std::to_string(it + 1));
  }
}

}  // namespace sw::core
