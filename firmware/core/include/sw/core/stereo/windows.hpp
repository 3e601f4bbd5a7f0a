#pragma once
// Per-pixel disparity search windows: the heart of the hierarchy.
//
// Pixel p searches the disparities lo(p) .. lo(p) + 8*units(p) - 1; the
// cost and sum volumes store exactly these, one after the other, so memory
// follows the windows, never W x H x D. The coarsest pyramid level gives
// every pixel the whole (scaled) range; finer levels derive each window from
// the coarse estimates around the pixel's parent (windows_from_coarse).
#include <cstdint>
#include <vector>

#include "sw/core/image/plane.hpp"
#include "sw/core/util/executor.hpp"
#include "sw/core/util/uninit_vector.hpp"

namespace sw::core {

struct DisparityWindows {
  int width = 0, height = 0;
  int min_disp = 0, max_disp = 0;  // the valid range at this level, inclusive
  int max_width = 0;               // widest window, lanes (multiple of 8)
  int uniform_width = 0;           // lanes, when every window has the same width; else 0
  // Sized and then written in full by the builders below.
  UninitVector<std::int16_t> lo;        // per pixel, first disparity of its window
  UninitVector<std::uint8_t> units;     // per pixel, window width / 8
  // Per pixel start in the volume, size W*H + 1; left empty when every
  // window has the same width (uniform_width), where pixel i starts at
  // uniform_width x i: every level with the default parameters, whose 6 MB
  // of offsets at 1.6 MP took longer to write than the windows themselves.
  UninitVector<std::uint32_t> offset;

  [[nodiscard]] std::size_t index(int x, int y) const { return static_cast<std::size_t>(y) * width + x; }
  [[nodiscard]] int w(std::size_t i) const { return 8 * units[i]; }
  // where pixel i's window starts in the volume (i = W*H: the end)
  [[nodiscard]] std::size_t start(std::size_t i) const {
    return uniform_width > 0 ? static_cast<std::size_t>(uniform_width) * i : offset[i];
  }
  [[nodiscard]] std::size_t total() const { return start(static_cast<std::size_t>(width) * height); }
};

struct WindowParams {
  int margin = 2;          // disparities added on both sides of the coarse min..max
  int neighbourhood = 1;   // coarse radius whose estimates bound the window
  // A fine level's window width in units of 8 lanes: at least min_units, at
  // most max_units (16 disparities; see docs/disparity.md).
  int min_units = 2;
  int max_units = 2;
};

// Every pixel gets [min_disp, max_disp] (rounded up to a multiple of 16).
// Both builders split their rows over `ex` when given one; the windows do
// not depend on it.
[[nodiscard]] DisparityWindows full_range_windows(int width, int height, int min_disp, int max_disp,
                                                  Executor* ex = nullptr);

// Fine-level windows from a coarse disparity map (half the size, values in
// coarse pixels, +inf = invalid): [2*min - margin, 2*max + margin] over the
// parent's neighbourhood; where the neighbourhood has no valid estimate the
// search widens to max_units around the nearest estimates, or to the full
// range if that fits.
[[nodiscard]] DisparityWindows windows_from_coarse(const Disparity& coarse, int width, int height, int min_disp,
                                                   int max_disp, const WindowParams& p, Executor* ex = nullptr);

}  // namespace sw::core
