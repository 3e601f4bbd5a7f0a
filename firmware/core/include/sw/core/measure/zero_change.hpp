#pragma once
// Two disparity maps of the same view, the tare in force and a candidate,
// compared pixel by pixel: the volume between them, the share of the view
// both know, and the tare's working volume (the capacity of a box that
// declares none). A sealed box takes a new tare only within its
// zero-setting range (OIML R 76-1:2006, 4.5.1: the zero-setting devices
// together move the zero by no more than 4 % of Max, i.e. +-2 % about the
// initial zero); the appliance judges the net by the measurement itself,
// as the pixel sum counts every mismatch (app/appliance/measurer.hpp).
#include "sw/core/geometry/rectification.hpp"
#include "sw/core/image/plane.hpp"

namespace sw::core {

struct ZeroChange {
  // The candidate's surface above the old one (+) and below it (-): per
  // pixel the slice of its viewing pyramid between the two depths, summed
  // where both maps know the pixel. Noise of the two maps cancels in net.
  double net_m3 = 0, added_m3 = 0, removed_m3 = 0;
  // The old tare's working volume: per pixel the slice from its depth up
  // to work_height_fraction of that depth nearer the camera (the volume the
  // box can measure, the capacity when none is declared).
  double working_m3 = 0;
  // Pixels known in both maps, as a share of those known in the old tare.
  double compared_fraction = 0;
};

// Throws Error(kSizeMismatch) when the maps differ in size.
[[nodiscard]] ZeroChange zero_change(const Rectification& rect, const Disparity& old_tare, const Disparity& candidate,
                                     double work_height_fraction);

}  // namespace sw::core
