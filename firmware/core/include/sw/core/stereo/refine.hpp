#pragma once
// Photometric sub-pixel refinement of a disparity map.
//
// Cost-curve fits (parabola, V) lock estimates towards whole pixels; a flat
// tare floor at one fractional disparity turns that bias into a height
// offset under the whole footprint. This stage estimates the fractional part
// from the intensities themselves: Gauss-Newton on the disparity, with the
// left image sampled at x + delta/2 and the right at x - n - delta/2 (n the
// whole part), so that both are interpolated at the same fractional offset
// and the interpolation's own bias cancels (symmetric sampling); the normal
// equations are summed over a (2r+1)^2 window with box filters, each pixel
// contributing at its own current disparity, which is exact for a locally
// constant disparity and costs O(1) per pixel and iteration.
// Images are normalised globally (mean, standard deviation) first, so a gain
// and offset mismatch between the two cameras does not bias the estimate.
// Floating point in a fixed order, no fused multiply-add: identical bits on
// x86-64 and aarch64.
#include "sw/core/image/plane.hpp"
#include "sw/core/stereo/sgm.hpp"
#include "sw/core/util/executor.hpp"

namespace sw::core {

// Refines every finite value of `disp` in place; a value moves at most one
// pixel from where it started, and not at all where the window has no
// texture.
void refine_subpixel(const Gray8& left, const Gray8& right, Disparity& disp, int radius, int iterations, Executor& ex,
                     StageTimes* times = nullptr);

}  // namespace sw::core
