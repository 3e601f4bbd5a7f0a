#pragma once
// The disparity engine: a pyramid of semi-global matchers. The coarsest
// level searches the whole (scaled) range; each finer level searches narrow
// per-pixel windows around the upsampled estimate (windows.hpp), so time and
// memory follow the windows, not the disparity range.
#include <string>
#include <vector>

#include "sw/core/image/plane.hpp"
#include "sw/core/stereo/recover.hpp"
#include "sw/core/stereo/sgm.hpp"
#include "sw/core/stereo/windows.hpp"
#include "sw/core/util/executor.hpp"

namespace sw::core {

struct MatcherParams {
  int min_disp = 0;
  int max_disp = 63;              // inclusive
  SgmParams sgm;
  int levels = 0;                 // 0: auto (coarsest range <= kAutoCoarseRange)
  WindowParams windows;
  // The full-resolution level's windows, units of 8 lanes (0: as `windows`).
  // 8 disparities there and 16 above: the coarser levels need the slack to
  // recover from their parents' mistakes (a narrow window there lost the
  // lab-3l scene's volume by 3.6 %), the finest does not, and it is three
  // quarters of the work (see docs/disparity.md).
  int finest_units = 1;
  // Speckle removal. On coarse levels it keeps mismatches from steering the
  // finer windows; at full resolution it was measured to cost accuracy
  // (removed speckles are refilled with the background by fill_small_holes,
  // fattening edges: tsukuba bad-2 3.3 % without, 4.2 % with 20 px), so it
  // is off there by default. On coarse levels it was measured to cost
  // accuracy as well (cones 4.45 % with 100 px, 4.17 % without), so it is
  // off by default too.
  int speckle_size = 0;           // full resolution, pixels (0 = off)
  int coarse_speckle_size = 0;    // in full-resolution pixels, scaled by 1/4 per level (0 = off)
  float speckle_range = 2.0f;     // px at full resolution (scaled by 1/2 per level)
  int fill_max_area = 400;        // enclosed holes up to this many pixels are filled
  RecoverParams recover;          // thin structures the pyramid lost, before the refinement (recover.hpp)
  bool refine = true;             // photometric sub-pixel refinement at full resolution
  int refine_radius = 3;          // window (2r+1)^2
  int refine_iterations = 2;
};

struct LevelInfo {
  int width, height, min_disp, max_disp;
  std::size_t volume_entries;     // sum of window widths
  double mean_window;             // mean window width (disparities)
};

struct MatchResult {
  Disparity disp;                 // +inf where invalid
  Gray8 filled;                   // 1 where a hole was filled
  StageTimes times;
  std::vector<LevelInfo> levels;  // coarsest first
  int recovered = 0;              // pixels changed by the thin-structure recovery
};

inline constexpr int kAutoCoarseRange = 48;

// Levels auto-chosen for a size and range (1 = no pyramid).
[[nodiscard]] int auto_levels(int width, int height, int min_disp, int max_disp);

// `workspace` (optional) keeps the large buffers between calls.
[[nodiscard]] MatchResult match(const Gray8& left, const Gray8& right, const MatcherParams& p, Executor& ex,
                                SgmWorkspace* workspace = nullptr);

// 2x2 box average, integer rounding (exact on every architecture).
[[nodiscard]] Gray8 downsample2(const Gray8& img);

}  // namespace sw::core
