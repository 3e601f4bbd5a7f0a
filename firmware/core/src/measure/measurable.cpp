#include "sw/core/measure/measurable.hpp"

#include <Eigen/Core>
#include <cmath>
#include <vector>

namespace sw::core {
namespace {

// Whether rectified right column u (real) of row y shows the right raw
// frame: both pixels of the bilinear pair inside the trusted border.
bool right_sees(const ViewCoverage& cov, int width, int y, double u) {
  if (!(u >= cov.border_px)) return false;  // floor(u) < border for every u below it
  const int xr = static_cast<int>(u);        // u > 0: truncation is the floor
  if (xr + 1 >= width - cov.border_px) return false;
  if (cov.empty()) return true;
  return cov.outside_right.at(xr, y) == 0 && cov.outside_right.at(xr + 1, y) == 0;
}

}  // namespace

Gray8 measurable_area(const Rectification& rect, const ViewCoverage& cov, const Plane3& reference,
                      const WorkingRange& range, int width, int height) {
  Gray8 m(width, height);
  const double fb = rect.f * rect.baseline;
  const int b = cov.border_px;
  const double c_near = reference.c + range.above_m, c_far = reference.c - range.below_m;
  for (int y = b; y < height - b; ++y) {
    // n . ray is linear along the row: (n.x (x - cx) + n.y (y - cy)) / f + n.z
    const double row = reference.n.y() * (y - rect.cy) / rect.f + reference.n.z();
    const double step = reference.n.x() / rect.f;
    const std::uint8_t* outside = cov.empty() ? nullptr : cov.outside_left.row(y);
    std::uint8_t* out = m.row(y);
    for (int x = b; x < width - b; ++x) {
      if (outside && outside[x]) continue;
      // the depth along this ray of the plane at height h is c_h / (n . ray),
      // so the disparity there is fB (n . ray) / c_h
      const double nr = row + step * (x - rect.cx);
      const double z_near = c_near / nr, z_far = c_far / nr;
      out[x] = z_near > 0 && z_far > 0 && right_sees(cov, width, y, x - fb / z_near) &&
               right_sees(cov, width, y, x - fb / z_far);
    }
  }
  // erode (square window of 2 k + 1, as a row then a column pass counting
  // the unmeasurable pixels in a sliding window; the frame's edge counts as
  // unmeasurable), so no pixel next to the unmeasured area counts
  const int k = kMeasurableErodePx, win = 2 * k + 1;
  Gray8 rows(width, height, PlaneInit::kPixelsWritten), e(width, height, PlaneInit::kPixelsWritten);
  for (int y = 0; y < height; ++y) {
    const std::uint8_t* in = m.row(y);
    std::uint8_t* o = rows.row(y);
    int bad = k;  // the k pixels left of x = 0
    for (int x = 0; x < k && x < width; ++x) bad += in[x] ? 0 : 1;
    for (int x = 0; x < width; ++x) {
      bad += x + k < width ? (in[x + k] ? 0 : 1) : 1;  // enters
      o[x] = bad == 0;
      bad -= x - k >= 0 ? (in[x - k] ? 0 : 1) : 1;     // leaves
    }
  }
  std::vector<int> bad(static_cast<std::size_t>(width), k);
  auto add_row = [&](int y, int sign) {
    if (y < 0 || y >= height) {
      for (int& v : bad) v += sign;
      return;
    }
    const std::uint8_t* in = rows.row(y);
    for (int x = 0; x < width; ++x) bad[static_cast<std::size_t>(x)] += sign * (in[x] ? 0 : 1);
  };
  for (int y = 0; y < k; ++y) add_row(y, 1);
  for (int y = 0; y < height; ++y) {
    add_row(y + k, 1);
    std::uint8_t* o = e.row(y);
    for (int x = 0; x < width; ++x) o[x] = bad[static_cast<std::size_t>(x)] == 0;
    add_row(y - k, -1);
  }
  (void)win;
  return e;
}

double set_fraction(const Gray8& mask) {
  if (mask.empty()) return 0;
  long n = 0;
  for (int y = 0; y < mask.height(); ++y)
    for (int x = 0; x < mask.width(); ++x) n += mask.at(x, y) ? 1 : 0;
  return static_cast<double>(n) / (static_cast<double>(mask.width()) * mask.height());
}

}  // namespace sw::core
