// The SIMD row loops of the sub-pixel refinement against their scalar twins,
// bit for bit, on random rows of awkward widths (tails shorter than a
// vector), with invalid (+inf) disparities, zeros of both signs and values
// that land exactly on the clamps, for every target this CPU can run.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "../../firmware/core/src/stereo/refine_rows.hpp"
#include "each_target.hpp"
#include "sw/core/image/png_io.hpp"
#include "sw/core/stereo/matcher.hpp"
#include "sw/core/stereo/refine.hpp"
#include "appliance/thread_pool.hpp"

namespace sw::core::refine_rows {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

struct Rng {
  std::mt19937 g{2024};
  float uniform(float lo, float hi) { return std::uniform_real_distribution<float>(lo, hi)(g); }
  int pick(int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(g); }
};

using test::for_each_target;

// Bits, not values: -0 and +0 differ, as they do in the PFM.
void expect_same_bits(const std::vector<float>& got, const std::vector<float>& want, const char* what) {
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t i = 0; i < got.size(); ++i)
    ASSERT_EQ(std::memcmp(&got[i], &want[i], sizeof(float)), 0) << what << " at " << i << ": " << got[i] << " vs " << want[i];
}

// An image row with 2 replicated pixels each side, like refine.cpp's.
std::vector<float> padded_row(Rng& r, int w) {
  std::vector<float> v(static_cast<std::size_t>(w) + 4);
  for (int x = 0; x < w; ++x) v[static_cast<std::size_t>(x) + 2] = r.uniform(-2.5f, 2.5f);
  v[0] = v[1] = v[2];
  v[static_cast<std::size_t>(w) + 2] = v[static_cast<std::size_t>(w) + 3] = v[static_cast<std::size_t>(w) + 1];
  return v;
}

std::vector<float> disparities(Rng& r, int w) {
  std::vector<float> d(static_cast<std::size_t>(w));
  for (int x = 0; x < w; ++x) {
    const int kind = r.pick(0, 9);
    // past both ends of the row, exact whole values, invalid, and plain
    d[static_cast<std::size_t>(x)] = kind == 0   ? kInf
                                     : kind == 1 ? static_cast<float>(x) + r.uniform(0.0f, 3.0f)
                                     : kind == 2 ? static_cast<float>(r.pick(-3, 40))
                                     : kind == 3 ? static_cast<float>(x) - static_cast<float>(w) - 1.0f
                                                 : r.uniform(0.0f, 40.0f);
  }
  return d;
}

// A smooth surface's row: x - d moves by about one a pixel, so a vector's
// taps lie in one or two runs (the loads' case), sometimes three (the
// gathers'), with whole values, clamps at both ends and a few invalid pixels.
std::vector<float> smooth_disparities(Rng& r, int w) {
  std::vector<float> d(static_cast<std::size_t>(w));
  const float d0 = r.uniform(-5.0f, 45.0f), slope = r.uniform(-0.4f, 0.4f), jitter = r.uniform(0.0f, 0.3f);
  for (int x = 0; x < w; ++x) {
    float v = d0 + slope * static_cast<float>(x) + r.uniform(-jitter, jitter);
    if (r.pick(0, 19) == 0) v = std::round(v);
    if (r.pick(0, 49) == 0) v = kInf;
    d[static_cast<std::size_t>(x)] = v;
  }
  return d;
}

TEST(Refine, TermsMatchScalar) {
  Rng r;
  for (int trial = 0; trial < 400; ++trial) {
    const int w = r.pick(1, 90);
    const auto il = padded_row(r, w), ir = padded_row(r, w);
    const auto d = trial % 2 ? smooth_disparities(r, w) : disparities(r, w);
    std::vector<std::uint8_t> use(static_cast<std::size_t>(w));
    for (std::size_t x = 0; x < use.size(); ++x) use[x] = d[x] == kInf ? 0 : static_cast<std::uint8_t>(r.pick(0, 4) != 0);
    const auto n = static_cast<std::size_t>(w);
    std::vector<float> rj(n), jj(n), jjd(n);
    terms_scalar(il.data() + 2, ir.data() + 2, w, 0, w, d.data(), use.data(), rj.data(), jj.data(), jjd.data());
    for_each_target([&] {
      std::vector<float> grj(n, 9.0f), gjj(n, 9.0f), gjjd(n, 9.0f);
      terms(il.data() + 2, ir.data() + 2, w, d.data(), use.data(), grj.data(), gjj.data(), gjjd.data());
      expect_same_bits(grj, rj, "rj");
      expect_same_bits(gjj, jj, "jj");
      expect_same_bits(gjjd, jjd, "jjd");
    });
  }
}

TEST(Refine, WindowSumsAndRowSumsMatchScalar) {
  Rng r;
  for (int trial = 0; trial < 200; ++trial) {
    const int w = r.pick(1, 90), rad = r.pick(1, 4);
    std::vector<float> in(static_cast<std::size_t>(w + 2 * rad));
    for (auto& v : in) v = r.uniform(-1e3f, 1e3f) * (r.pick(0, 3) == 0 ? 1e-4f : 1.0f);
    std::vector<float> want(static_cast<std::size_t>(w));
    window_sum_scalar(in.data(), rad, 0, w, want.data());
    // 1 to 7 rows, as many as a window's rows inside the image
    const int n_rows = r.pick(1, 7);
    std::vector<std::vector<float>> rows(static_cast<std::size_t>(n_rows), std::vector<float>(static_cast<std::size_t>(w)));
    std::vector<const float*> row_ptrs;
    for (auto& row : rows) {
      for (auto& v : row) v = r.uniform(-1e3f, 1e3f) * (r.pick(0, 3) == 0 ? 1e-4f : 1.0f);
      row_ptrs.push_back(row.data());
    }
    std::vector<float> sum_want(static_cast<std::size_t>(w));
    sum_rows_scalar(row_ptrs.data(), n_rows, 0, w, sum_want.data());
    for_each_target([&] {
      std::vector<float> got(static_cast<std::size_t>(w), 9.0f);
      window_sum(in.data(), w, rad, got.data());
      expect_same_bits(got, want, "window sum");
      std::vector<float> sum(static_cast<std::size_t>(w), 9.0f);
      sum_rows(row_ptrs.data(), n_rows, w, sum.data());
      expect_same_bits(sum, sum_want, "row sum");
    });
  }
}

TEST(Refine, UpdateMatchesScalarIncludingClampsAndSignedZeros) {
  Rng r;
  for (int trial = 0; trial < 200; ++trial) {
    const int w = r.pick(1, 90);
    const auto n = static_cast<std::size_t>(w);
    std::vector<float> din(n), start(n), rj(n), jj(n), jjd(n);
    std::vector<std::uint8_t> use(n);
    for (std::size_t x = 0; x < n; ++x) {
      start[x] = r.pick(0, 5) == 0 ? 0.5f : r.uniform(0.0f, 40.0f);
      din[x] = start[x] + r.uniform(-0.5f, 0.5f);
      jj[x] = r.pick(0, 4) == 0 ? 0.5f : r.uniform(0.0f, 3.0f);  // at and around the threshold
      jjd[x] = jj[x] * (start[x] + r.uniform(-1.0f, 1.0f));
      rj[x] = r.uniform(-1.0f, 1.0f);
      if (r.pick(0, 6) == 0) {  // (-0 - +0) / jj = -0 at a lower clamp of +0 (start 0.5)
        jjd[x] = r.pick(0, 1) ? 0.0f : -0.0f;
        rj[x] = r.pick(0, 1) ? 0.0f : -0.0f;
      }
      use[x] = static_cast<std::uint8_t>(r.pick(0, 4) != 0);
    }
    std::vector<float> want(n);
    update_scalar({din.data(), use.data(), start.data(), rj.data(), jj.data(), jjd.data(), 0.5f, 0.5f, want.data()}, 0, w);
    for_each_target([&] {
      std::vector<float> got(n, 9.0f);
      update_row({din.data(), use.data(), start.data(), rj.data(), jj.data(), jjd.data(), 0.5f, 0.5f, got.data()}, w);
      expect_same_bits(got, want, "update");
    });
  }
}

TEST(Refine, EdgesSmoothingAndTheLocalFrameMatchScalar) {
  Rng r;
  for (int trial = 0; trial < 200; ++trial) {
    const int w = r.pick(1, 90);
    const auto n = static_cast<std::size_t>(w);
    std::vector<float> rows[3];
    for (auto& row : rows) {
      row.resize(n);
      for (auto& v : row) v = r.pick(0, 8) == 0 ? kInf : 10.0f + static_cast<float>(r.pick(0, 6)) * 0.5f;
    }
    std::vector<std::uint8_t> want(n), got(n);
    edges_scalar(rows[0].data(), rows[1].data(), rows[2].data(), w, 0, w, 1.0f, want.data());
    // grey levels with 2 replicated values each side; smoothed-along sums
    // of up to 16 x 255 for the pass down
    std::vector<std::uint8_t> grey(n + 4);
    for (int x = 0; x < w; ++x) grey[static_cast<std::size_t>(x) + 2] = static_cast<std::uint8_t>(r.pick(0, 255));
    grey[0] = grey[1] = grey[2];
    grey[n + 2] = grey[n + 3] = grey[n + 1];
    std::vector<std::uint16_t> five[5];
    for (auto& row : five) {
      row.resize(n);
      for (auto& v : row) v = static_cast<std::uint16_t>(r.pick(0, 4080));
    }
    const std::uint16_t* five_rows[5];
    for (int k = 0; k < 5; ++k) five_rows[k] = five[k].data();
    const float offset = r.uniform(0.0f, 65280.0f), scale = r.uniform(1e-5f, 1e-3f);
    std::vector<std::uint16_t> along_want(n);
    std::vector<float> down_want(n);
    smooth_along_scalar(grey.data() + 2, 0, w, along_want.data());
    smooth_down_scalar(five_rows, 0, w, offset, scale, down_want.data());
    // window sums of 225 grey levels and of their squares (a flat window,
    // whose variance rounds below zero, among them) and smoothed values
    std::vector<std::int32_t> h1(n), h2(n);
    std::vector<float> frame_in(n), frame_want(n);
    for (std::size_t i = 0; i < n; ++i) {
      h1[i] = static_cast<std::int32_t>(r.pick(0, 225 * 255));
      const double m = h1[i] / 225.0;
      h2[i] = r.pick(0, 4) == 0 ? static_cast<std::int32_t>(225 * m * m) : static_cast<std::int32_t>(225 * m * m + r.pick(0, 225 * 4000));
      frame_in[i] = frame_want[i] = static_cast<float>(r.pick(0, 65280));
    }
    local_frame_scalar(h1.data(), h2.data(), 0, w, 1.0f / 225.0f, 2.0f, frame_want.data());
    for_each_target([&] {
      std::fill(got.begin(), got.end(), 7);
      edges(rows[0].data(), rows[1].data(), rows[2].data(), w, 1.0f, got.data());
      ASSERT_EQ(got, want);
      std::vector<std::uint16_t> along(n, 9);
      std::vector<float> down(n, 9.0f);
      smooth_along(grey.data() + 2, w, along.data());
      smooth_down(five_rows, w, offset, scale, down.data());
      ASSERT_EQ(along, along_want);
      expect_same_bits(down, down_want, "down");
      std::vector<float> frame = frame_in;
      local_frame(h1.data(), h2.data(), w, 1.0f / 225.0f, 2.0f, frame.data());
      expect_same_bits(frame, frame_want, "local frame");
    });
  }
}

// The iterations run as one pipeline down each band of rows, and a band
// reads the K r rows past its ends from copies of the map as it was: the
// result must not depend on how many bands there are, even where a band is
// shorter than those K r rows (22 rows in up to 5 bands, K r up to 9).
TEST(Refine, PipelinedIterationsDoNotDependOnTheBands) {
  const std::string dir = std::string(SW_TEST_DATA) + "/middlebury/cones/";
  const Gray8 full_l = read_png_gray(dir + "left.png"), full_r = read_png_gray(dir + "right.png");
  constexpr int kRows = 22, kTop = 150;
  Gray8 l(full_l.width(), kRows), r(full_r.width(), kRows);
  for (int y = 0; y < kRows; ++y) {
    std::copy_n(full_l.row(kTop + y), l.width(), l.row(y));
    std::copy_n(full_r.row(kTop + y), r.width(), r.row(y));
  }
  MatcherParams p;
  p.max_disp = 63;
  p.refine = false;
  SerialExecutor serial;
  const Disparity start = match(l, r, p, serial).disp;
  auto refined = [&](int radius, int iterations, Executor& ex) {
    Disparity d(start.width(), start.height());
    for (int y = 0; y < start.height(); ++y) std::copy_n(start.row(y), start.width(), d.row(y));
    refine_subpixel(l, r, d, radius, iterations, ex);
    return d;
  };
  for (const int radius : {1, 3})
    for (const int iterations : {1, 2, 3}) {
      const Disparity want = refined(radius, iterations, serial);
      int moved = 0;
      for (int y = 0; y < kRows; ++y)
        for (int x = 0; x < start.width(); ++x) moved += want.at(x, y) != start.at(x, y) ? 1 : 0;
      EXPECT_GT(moved, start.width() * kRows / 10) << "radius " << radius << ", " << iterations << " iterations";
      for (const int threads : {2, 3, 5}) {
        app::ThreadPool pool(threads);
        const Disparity got = refined(radius, iterations, pool);
        for (int y = 0; y < kRows; ++y)
          ASSERT_EQ(std::memcmp(got.row(y), want.row(y), sizeof(float) * static_cast<std::size_t>(start.width())), 0)
              << "row " << y << ", radius " << radius << ", " << iterations << " iterations, " << threads << " threads";
      }
    }
}

}  // namespace
}  // namespace sw::core::refine_rows
