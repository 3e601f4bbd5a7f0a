#pragma once
// One row of the image pyramid's 2x2 box reduction (downsample2 in
// matcher.cpp), dispatched to the best SIMD target, with the scalar twin
// that defines it (integers: the same bytes on every target).
#include <cstdint>

namespace sw::core::pyramid_rows {

// out[x] = (a[2x] + a[2x+1] + b[2x] + b[2x+1] + 2) >> 2 for x in [0, w):
// a and b are two consecutive rows of the finer image (2w pixels read).
void halve_row(const std::uint8_t* a, const std::uint8_t* b, int w, std::uint8_t* out);
void halve_row_scalar(const std::uint8_t* a, const std::uint8_t* b, int x0, int x1, std::uint8_t* out);

}  // namespace sw::core::pyramid_rows
