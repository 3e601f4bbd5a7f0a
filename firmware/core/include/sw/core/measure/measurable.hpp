#pragma once
// Where the box can measure at all, one facility for every mode (volume,
// scrap, gradation).
//
// A rectified left pixel is measurable when it shows a point of the left
// raw frame, lies inside the matcher's trusted border, and its match lies
// inside the right raw frame for every depth of the working range: from
// the reference plane (the floor, a hopper's bottom) up to the highest the
// material may stand above it. Elsewhere the matcher's output is never
// trusted, whatever its cost: in the band at the left edge (x - d < 0 for
// the near end of the range) the right camera does not see the point, and
// a confident wrong disparity there is what a real rig produces.
#include "sw/core/geometry/rectification.hpp"
#include "sw/core/image/plane.hpp"
#include "sw/core/measure/plane_fit.hpp"

namespace sw::core {

// What the remap tables say of each rectified pixel: 1 where it falls
// outside its raw frame; and the border band the census window and the
// border replication make unreliable.
struct ViewCoverage {
  Gray8 outside_left, outside_right;
  int border_px = 4;
  [[nodiscard]] bool empty() const { return outside_left.empty(); }
};

// The working range: depths from the reference plane (lowered by
// `below_m`, for floors that sag below their fit) to the plane lifted by
// `above_m` towards the camera.
struct WorkingRange {
  double above_m = 0, below_m = 0;
};

// Pixels next to an unmeasurable one (the rectification's edge, the band)
// are not trusted either: their census window and the bilinear pair of
// their match reach across it (spikes of several millimetres were seen in
// the last column before a rectified frame's edge). The area is eroded by
// this many pixels.
inline constexpr int kMeasurableErodePx = 2;

// 1 where measurable, 0 elsewhere (W x H of the rectified frame). With an
// empty coverage only the border and the disparity range are tested.
[[nodiscard]] Gray8 measurable_area(const Rectification& rect, const ViewCoverage& cov, const Plane3& reference,
                                    const WorkingRange& range, int width, int height);

// Fraction of pixels set in `mask`.
[[nodiscard]] double set_fraction(const Gray8& mask);

}  // namespace sw::core
