#pragma once
// The per-row loops of the photometric refinement, each dispatched to the
// best SIMD target, with a scalar twin over a range of pixels [x0, x1) that
// defines what it computes (the SIMD versions finish a row's tail with it).
#include <cstdint>

namespace sw::core::refine_rows {

// Gauss-Newton terms of one row: for pixel x with use[x], the right row
// (2 replicated pixels each side) sampled by a Catmull-Rom cubic at
// x - d[x], residual r = il[x] - IR, slope J = IR'; rj = r J, jj = J^2,
// jjd = J^2 d[x]; zeros where !use[x].
void terms(const float* il, const float* ir, int w, const float* d, const std::uint8_t* use, float* rj, float* jj,
           float* jjd);
void terms_scalar(const float* il, const float* ir, int w, int x0, int x1, const float* d, const std::uint8_t* use,
                  float* rj, float* jj, float* jjd);

// out[x] = in[x] + in[x+1] + ... + in[x+2r], added in that order (`in` has
// w + 2r values).
void window_sum(const float* in, int w, int r, float* out);
void window_sum_scalar(const float* in, int r, int x0, int x1, float* out);

// out[x] = rows[0][x] + rows[1][x] + ... + rows[n-1][x], added in that
// order (one pass: the window's rows are read once and the sum stored once).
void sum_rows(const float* const* rows, int n, int w, float* out);
void sum_rows_scalar(const float* const* rows, int n, int x0, int x1, float* out);

// One row of the update: dout = clamp((jjd - rj) / jj, start -+ max_step)
// where use and jj >= min_hessian, else din.
struct Update {
  const float* din;
  const std::uint8_t* use;
  const float* start;
  const float* rj;
  const float* jj;
  const float* jjd;
  float min_hessian, max_step;
  float* dout;
};
void update_row(const Update& u, int w);
void update_scalar(const Update& u, int x0, int x1);

// Pixels of row d (rows up and dn above and below; the image's first and
// last rows repeat) whose 4-neighbours are within `step` and whose diagonal
// neighbours are within 2 `step` of them, finite ones only: use[x] = 1,
// else 0. Neighbours past the row's ends repeat its end pixels.
void edges(const float* up, const float* d, const float* dn, int w, float step, std::uint8_t* use);
void edges_scalar(const float* up, const float* d, const float* dn, int w, int x0, int x1, float step,
                  std::uint8_t* use);

// Binomial 1-4-6-4-1 smoothing (sigma = 1 px) in integers, exact: along a
// row of grey levels (`in` has 2 replicated values before and after each
// end) into sums of up to 16 x 255, then down five such rows, normalised:
// out = (float(a + 4b + 6c + 4d + e) - offset) * scale (sums of up to
// 256 x 255, exact in float; one subtraction and one product per pixel).
void smooth_along(const std::uint8_t* in, int w, std::uint16_t* out);
void smooth_along_scalar(const std::uint8_t* in, int x0, int x1, std::uint16_t* out);
void smooth_down(const std::uint16_t* const* rows, int w, float offset, float scale, float* out);
void smooth_down_scalar(const std::uint16_t* const* rows, int x0, int x1, float offset, float scale, float* out);

// A row in its local frame (refine.cpp, normalise_locally): with h1, h2 the
// window sums of the grey levels and of their squares, m = h1 inv_n and
// v = h2 inv_n - m^2, out = (out - 256 m) / (256 max(sqrt(max(v, 0)),
// min_sd)), in that order (square root and division correctly rounded).
void local_frame(const std::int32_t* h1, const std::int32_t* h2, int w, float inv_n, float min_sd, float* out);
void local_frame_scalar(const std::int32_t* h1, const std::int32_t* h2, int x0, int x1, float inv_n, float min_sd,
                        float* out);

}  // namespace sw::core::refine_rows
