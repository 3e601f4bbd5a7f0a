#include "sw/core/stereo/matcher.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "stereo/pyramid_rows.hpp"
#include "sw/core/error.hpp"
#include "sw/core/stereo/postprocess.hpp"
#include "sw/core/stereo/refine.hpp"

namespace sw::core {
namespace {
using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }
constexpr int kMinCoarseSize = 48;  // pixels: below this a level has too little context to match
}  // namespace

Gray8 downsample2(const Gray8& img) {
  Gray8 out(img.width() / 2, img.height() / 2, PlaneInit::kPixelsWritten);  // every pixel, below
  for (int y = 0; y < out.height(); ++y) pyramid_rows::halve_row(img.row(2 * y), img.row(2 * y + 1), out.width(), out.row(y));
  return out;
}

static WindowParams level_windows(const MatcherParams& p, int level) {
  WindowParams w = p.windows;
  if (level == 0 && p.finest_units > 0) w.min_units = w.max_units = p.finest_units;
  return w;
}

int auto_levels(int width, int height, int min_disp, int max_disp) {
  (void)min_disp;
  int l = 1;
  while ((max_disp >> (l - 1)) > kAutoCoarseRange && (std::min(width, height) >> l) >= kMinCoarseSize) ++l;
  return l;
}

MatchResult match(const Gray8& left, const Gray8& right, const MatcherParams& p, Executor& ex,
                  SgmWorkspace* workspace) {
  if (left.width() != right.width() || left.height() != right.height())
    throw Error(ErrorCode::kSizeMismatch, "left and right images differ in size (" + std::to_string(left.width()) + "x" +
                                              std::to_string(left.height()) + " vs " + std::to_string(right.width()) +
                                              "x" + std::to_string(right.height()) + ")");
  if (p.min_disp < 0 || p.max_disp <= p.min_disp || p.max_disp > 4095)
    throw Error(ErrorCode::kInvalidArgument, "disparity range must satisfy 0 <= min < max <= 4095");
  validate(p.sgm);
  const int levels = p.levels > 0 ? p.levels : auto_levels(left.width(), left.height(), p.min_disp, p.max_disp);
  if ((std::min(left.width(), left.height()) >> (levels - 1)) < 8)
    throw Error(ErrorCode::kInvalidArgument, "too many pyramid levels for this image size");

  MatchResult r;
  auto t0 = Clock::now();
  std::vector<Gray8> pl{}, pr{};
  // Level 0 is full resolution; copies are avoided by pointing at the inputs.
  std::vector<const Gray8*> L{&left}, R{&right};
  pl.resize(static_cast<std::size_t>(levels) - 1);
  pr.resize(static_cast<std::size_t>(levels) - 1);
  for (int l = 1; l < levels; ++l) {
    // the two views side by side
    ex.run(2, [&](int k) {
      (k == 0 ? pl : pr)[static_cast<std::size_t>(l) - 1] = downsample2(*(k == 0 ? L : R).back());
    });
    L.push_back(&pl[static_cast<std::size_t>(l) - 1]);
    R.push_back(&pr[static_cast<std::size_t>(l) - 1]);
  }
  r.times.emplace_back("pyramid", ms_since(t0));

  // The recovery judges on the full-resolution level's census when that is
  // the 5x5 (one level searched the whole range: nothing was lost).
  const bool recover = p.recover.enabled && levels > 1;
  CensusPair census0;
  Disparity coarse;
  for (int l = levels - 1; l >= 0; --l) {
    const int W = L[static_cast<std::size_t>(l)]->width(), H = L[static_cast<std::size_t>(l)]->height();
    const int lo = p.min_disp >> l;
    // The coarsest level of several stops at max_disp / 2^l rounded down:
    // its estimates only place the next level's windows, whose margin of
    // two reaches the rest, and 0..255 at 1/8 is then 32 disparities (one
    // 32-lane slot) instead of 33 (48 lanes).
    const bool coarsest = l == levels - 1 && l > 0;
    const int hi = coarsest ? std::max(lo + 1, p.max_disp >> l) : (p.max_disp + (1 << l) - 1) >> l;
    t0 = Clock::now();
    const DisparityWindows win = l == levels - 1 ? full_range_windows(W, H, lo, hi, &ex)
                                                 : windows_from_coarse(coarse, W, H, lo, hi, level_windows(p, l), &ex);
    const std::string tag = "L" + std::to_string(l) + ".";
    r.times.emplace_back(tag + "windows", ms_since(t0));
    r.levels.push_back({W, H, lo, hi, win.total(), static_cast<double>(win.total()) / (static_cast<double>(W) * H)});
    StageTimes st;
    CensusPair* keep = recover && l == 0 && p.sgm.census == CensusWindow::k5x5 ? &census0 : nullptr;
    Disparity d =
        sgm_match(*L[static_cast<std::size_t>(l)], *R[static_cast<std::size_t>(l)], win, p.sgm, ex, &st, workspace, keep);
    for (auto& [name, ms] : st) r.times.emplace_back(tag + name, ms);
    t0 = Clock::now();
    const int speckle = l == 0 ? p.speckle_size : p.coarse_speckle_size >> (2 * l);
    if (speckle > 0)
      (void)remove_speckles(d, speckle, std::max(1.0f, p.speckle_range / static_cast<float>(1 << l)));
    r.times.emplace_back(tag + "speckle", ms_since(t0));
    coarse = std::move(d);
  }
  if (recover) {
    t0 = Clock::now();
    if (census0.left.w[0].width() != left.width())  // not handed over: another census at full resolution
      ex.run(2, [&](int k) { (k == 0 ? census0.left : census0.right) = census(k == 0 ? left : right, CensusWindow::k5x5); });
    r.recovered = recover_thin_structures(census0.left, census0.right, p.min_disp, p.max_disp, p.recover, ex, coarse,
                                          workspace ? &workspace->recover : nullptr);
    r.times.emplace_back("recover", ms_since(t0));
  }
  if (p.refine) {
    t0 = Clock::now();
    StageTimes st;
    refine_subpixel(left, right, coarse, p.refine_radius, p.refine_iterations, ex, &st);
    for (auto& [name, ms] : st) r.times.emplace_back("refine." + name, ms);
    r.times.emplace_back("refine", ms_since(t0));
  }
  t0 = Clock::now();
  (void)fill_small_holes(coarse, p.fill_max_area, &r.filled);
  r.times.emplace_back("fill", ms_since(t0));
  r.disp = std::move(coarse);
  return r;
}

}  // namespace sw::core
