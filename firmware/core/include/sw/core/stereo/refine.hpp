#pragma once
// Photometric sub-pixel refinement of a disparity map.
//
// Cost-curve fits (parabola, V) lock estimates towards whole pixels; a flat
// tare floor at one fractional disparity turns that bias into a height
// offset under the whole footprint. This stage estimates the fractional part
// from the intensities themselves: Gauss-Newton on IL(x) - IR(x - d), the
// right image sampled by a Catmull-Rom cubic after a binomial smoothing of
// both; the normal equations are summed over a (2r+1)^2 window, each pixel
// contributing at its own current disparity, which is exact for a locally
// constant disparity. Each image is normalised locally first (mean and
// deviation over 15 x 15 pixels), so a gain and offset mismatch between the
// two cameras, vignetting included, does not bias the estimate. The row loops are SIMD (refine_rows.cpp);
// floating point runs in a fixed order, no fused multiply-add: identical
// bits on every target, x86-64 and aarch64 (docs/disparity.md).
#include "sw/core/image/plane.hpp"
#include "sw/core/stereo/sgm.hpp"
#include "sw/core/util/executor.hpp"

namespace sw::core {

// Refines every finite value of `disp` in place; a value moves at most half
// a pixel from where it started, and not at all next to a disparity step or
// where the window has no texture.
void refine_subpixel(const Gray8& left, const Gray8& right, Disparity& disp, int radius, int iterations, Executor& ex,
                     StageTimes* times = nullptr);

}  // namespace sw::core
