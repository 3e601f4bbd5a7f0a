#pragma once
// The per-parent step of windows_from_coarse (windows.cpp): a coarse row's
// parents turned into their children's windows, dispatched to the best SIMD
// target, with a scalar twin over [x0, x1) that defines what it computes.
// Floor, ceil and integer arithmetic only: every target gets the same
// windows (tests/unit/test_windows_rows.cpp holds the two together).
#include <algorithm>
#include <cstdint>

#include "kernels.hpp"

namespace sw::core::windows_rows {

// Units (of kern::kUnit lanes) a window of `span` disparities takes: at
// least one.
inline int units_for(int span) { return std::max(1, (span + kern::kUnit - 1) / kern::kUnit); }

// What every parent of a level shares (disparities at the fine level).
struct Rule {
  int margin;          // added on both sides of 2 x the coarse min..max
  int lo_min, hi_max;  // the level's valid range, inclusive
  int full;            // hi_max - lo_min + 1
  int widest;          // the widest window allowed, lanes (a multiple of 8)
  int narrowest;       // the narrowest, lanes (a multiple of 8, at most widest)
};

// Parent x of a coarse row: mn[x], mx[x] are the min and max of the valid
// estimates over its neighbourhood (+inf and -inf where there is none),
// own[x] its own estimate (+inf if invalid), wmn[x], wmx[x] the same bounds
// over the wider neighbourhood, read only where mn[x] is +inf. Writes the
// first disparity lo[x] and the width in units ch[x] of its children's
// window: [2 mn - margin, 2 mx + margin], at least `narrowest` lanes from
// there; wider than `widest`, `widest`
// lanes centred on the parent's own estimate (or from the near side if it
// has none); without a valid neighbour, around the wider neighbourhood's
// bounds, else the whole range (capped at `widest`); the whole range
// whenever it fits and the window would reach it; kept inside the range
// where it fits.
void parent_windows(const float* mn, const float* mx, const float* own, const float* wmn, const float* wmx, int n,
                    const Rule& r, std::int16_t* lo, std::uint8_t* ch);
void parent_windows_scalar(const float* mn, const float* mx, const float* own, const float* wmn, const float* wmx,
                           int x0, int x1, const Rule& r, std::int16_t* lo, std::uint8_t* ch);

}  // namespace sw::core::windows_rows
