#pragma once
// A row's next invalid (non-finite) or valid disparity, the scans behind hole
// filling (postprocess.cpp), dispatched to the best SIMD target: most of a
// map is valid, and a scalar test per pixel cost more than the filling.
namespace sw::core::row_scan {

// The first x in [from, w) with row[x] not finite, else w.
int next_invalid(const float* row, int from, int w);
int next_invalid_scalar(const float* row, int from, int w);
// The first x in [from, w) with row[x] finite, else w (the end of a hole:
// a blind strip along the left border is a long one).
int next_valid(const float* row, int from, int w);
int next_valid_scalar(const float* row, int from, int w);

}  // namespace sw::core::row_scan
