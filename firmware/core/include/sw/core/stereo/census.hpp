#pragma once
// Census transform (Zabih & Woodfill 1994): one bit per window pixel, set
// when that pixel is darker than the centre. The 5x5 window gives 24 bits in
// one 32-bit word, the 9x7 window 62 bits in two words of 31 bits each.
// Pixels outside the image replicate the border.
#include <array>
#include <cstdint>

#include "sw/core/image/plane.hpp"

namespace sw::core {

enum class CensusWindow { k5x5, k9x7 };

struct CensusImage {
  int words = 1;                         // 1 for 5x5, 2 for 9x7
  std::array<Plane<std::uint32_t>, 2> w; // w[0] always, w[1] for 9x7
};

// The SIMD kernel (dispatched to the best target of the CPU).
[[nodiscard]] CensusImage census(const Gray8& img, CensusWindow window);
// Its scalar twin: the reference the kernel must match bit for bit.
[[nodiscard]] CensusImage census_scalar(const Gray8& img, CensusWindow window);

// Hamming distance of two census codes: the matching cost.
inline int hamming(const CensusImage& a, int xa, int ya, const CensusImage& b, int xb, int yb) {
  int c = __builtin_popcount(a.w[0].at(xa, ya) ^ b.w[0].at(xb, yb));
  if (a.words == 2) c += __builtin_popcount(a.w[1].at(xa, ya) ^ b.w[1].at(xb, yb));
  return c;
}

}  // namespace sw::core
