#include "sw/core/measure/exposure.hpp"

#include <algorithm>

namespace sw::core {

Exposure exposure(const Gray8& im) {
  long long saturated = 0, dark = 0;
  for (int y = 0; y < im.height(); ++y) {
    const std::uint8_t* row = im.row(y);
    for (int x = 0; x < im.width(); ++x) {
      saturated += row[x] >= kSaturatedLevel;
      dark += row[x] <= kDarkLevel;
    }
  }
  const double n = static_cast<double>(im.width()) * im.height();
  if (n <= 0) return {};
  return {static_cast<double>(saturated) / n, static_cast<double>(dark) / n};
}

Exposure worse(const Exposure& a, const Exposure& b) {
  return {std::max(a.saturated, b.saturated), std::max(a.dark, b.dark)};
}

}  // namespace sw::core
