#pragma once
// Filters on a disparity map (+inf = invalid).
#include "sw/core/image/plane.hpp"
#include "sw/core/util/executor.hpp"

namespace sw::core {

// Invalidates connected regions (4-neighbours within `max_diff` px) of at
// most `max_size` pixels: the speckles that mismatches leave. As
// cv::filterSpeckles, which lives in calib3d (not available on the box).
// Returns the number of pixels invalidated.
int remove_speckles(Disparity& disp, int max_size, float max_diff);

// Fills invalid regions that are small (at most `max_area` pixels) and
// enclosed (not touching the image border): each pixel takes the smaller of
// the nearest valid disparities to its left and right on its row, i.e. the
// farther surface, which is what an occlusion or a mismatch next to an edge
// hides (Hirschmueller 2008, sec. 3.4). Larger or open holes stay invalid:
// there the box reports missing data instead of inventing a surface.
// `filled` (optional, same size) gets 1 where a value was filled.
// Returns the number of pixels filled.
int fill_small_holes(Disparity& disp, int max_area, Gray8* filled = nullptr);

// The fraction of the pixels of `img` inside [x0, x1) x [y0, y1), not
// marked in `skip` (optional, same size: nonzero = leave out), whose
// (2 rx + 1) x (2 ry + 1) neighbourhood (the census window; clamped at the
// borders) holds a single grey level. Their census codes carry no
// information: whatever disparity the matcher gives them was carried in by
// the aggregation paths from elsewhere. 0 when no pixel is counted.
double flat_fraction(const Gray8& img, int rx, int ry, int x0, int y0, int x1, int y1, const Gray8* skip, Executor& ex);

}  // namespace sw::core
