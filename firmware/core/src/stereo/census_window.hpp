#pragma once
// Window offsets shared by the census kernel and its scalar twin, so that the
// two can only differ in how they compute, never in what.
#include <algorithm>
#include <array>
#include <cstdint>
#include <vector>

#include "sw/core/stereo/census.hpp"

namespace sw::core::detail {

struct Offset {
  int dx, dy;
};

// Row-major window without its centre, split into words of at most 31 bits
// (31, not 32, so a word never depends on the sign bit in any lane type).
inline std::vector<std::vector<Offset>> census_words(CensusWindow window) {
  const int rw = window == CensusWindow::k5x5 ? 2 : 4;
  const int rh = window == CensusWindow::k5x5 ? 2 : 3;
  std::vector<Offset> all;
  for (int dy = -rh; dy <= rh; ++dy)
    for (int dx = -rw; dx <= rw; ++dx)
      if (dx != 0 || dy != 0) all.push_back({dx, dy});
  std::vector<std::vector<Offset>> words;
  for (std::size_t i = 0; i < all.size(); i += 31)
    words.emplace_back(all.begin() + static_cast<std::ptrdiff_t>(i),
                       all.begin() + static_cast<std::ptrdiff_t>(std::min(all.size(), i + 31)));
  return words;
}

inline int census_radius_x(CensusWindow w) { return w == CensusWindow::k5x5 ? 2 : 4; }
inline int census_radius_y(CensusWindow w) { return w == CensusWindow::k5x5 ? 2 : 3; }

// The image with a replicated border of (rx, ry), so both implementations
// read the same bytes and the kernel never branches on the border.
Gray8 pad_replicate(const Gray8& img, int rx, int ry);

// Codes of pixels [x0, x1) of one row and one census word, one pixel at a
// time: the definition the SIMD kernel meets (it finishes a row's tail with
// it). `centre` points at the padded row of the centre pixels (offset by
// rx), `stride` is the padded stride.
void census_row_scalar(const std::uint8_t* centre, std::size_t stride, const Offset* offs, int n_offs, int x0, int x1,
                       std::uint32_t* out);

}  // namespace sw::core::detail
