#pragma once
// The hot kernels of the matcher, each with a SIMD version (Highway,
// dispatched) and a scalar twin. The tests hold one against the other bit for
// bit on random inputs, on every runnable target.
//
// Conventions shared by all kernels:
// - a disparity window has width w = 8 * k lanes (k >= 1), of uint16 values;
// - a path entry ("L" of one pixel on one path) is read through a pointer
//   to its first value with +inf in the lanes around the values that a
//   step reads (see sgm.cpp for the row layout that guarantees it).
#include <algorithm>
#include <cstddef>
#include <cstdint>

#include "sw/core/stereo/sgm.hpp"

namespace sw::core::kern {

inline constexpr std::uint16_t kInf = 0xFFFF;
inline constexpr int kUnit = 8;    // window widths are multiples of this
inline constexpr int kChunk = 16;  // the kernels' widest vector, in lanes

// +inf lanes in front of each path entry in a row buffer; an entry is read at
// shifts s with -kEntryPad < s and s + w < w_q + kEntryPad without a copy.
inline constexpr int kEntryPad = kChunk;

// --- matching cost -----------------------------------------------------
// cost[k] = popcount(left ^ rrev[k]) (+ the same for the second word), for
// k in [0, w). rrev points at the right census codes of disparities lo..,
// already reversed so that consecutive k are consecutive addresses.
// `invalid_from`/`invalid_to`: lanes [0, invalid_to) and [invalid_from, w)
// lie outside [min_disp, max_disp] and get kCostOutside instead; a window
// with no candidate lane at all gets kInf on every lane, so that its path
// entries are all +inf with a minimum of +inf, which the next pixel's step
// turns into a path start (L = C), as the 8-bit paths do.
inline constexpr std::uint16_t kCostOutside = 1024;
void cost_window(const std::uint32_t* rrev0, const std::uint32_t* rrev1, std::uint32_t left0, std::uint32_t left1,
                 int words, int w, int valid_begin, int valid_end, std::uint16_t* cost);
void cost_window_scalar(const std::uint32_t* rrev0, const std::uint32_t* rrev1, std::uint32_t left0,
                        std::uint32_t left1, int words, int w, int valid_begin, int valid_end, std::uint16_t* cost);
// cost_window of one whole window of w = 16 or 8 lanes, every lane a
// candidate (valid_begin = 0, valid_end = w): the slot sweep's interior
// pixels.
void cost_full16(const std::uint32_t* rrev0, const std::uint32_t* rrev1, std::uint32_t left0, std::uint32_t left1,
                 int words, std::uint16_t* cost);
void cost_full8(const std::uint32_t* rrev0, const std::uint32_t* rrev1, std::uint32_t left0, std::uint32_t left1,
                int words, std::uint16_t* cost);

// --- one path step (scalar: the definition the fused kernel below meets) --
// L[d] = C[d] + min(Lq[d], Lq[d-1] + P1, Lq[d+1] + P1, minq + P2) - minq
// with Lq read at `prev` (already offset by the window shift, so prev[0] is
// the predecessor's value at this pixel's first disparity), saturating.
// Writes L to `out`, adds it into `sum` (or stores it there when
// !accumulate: the first path of a sweep), returns min_d L[d].
std::uint16_t path_step_scalar(const std::uint16_t* cost, const std::uint16_t* prev, std::uint16_t minq,
                               std::uint16_t p1, std::uint16_t p2, int w, std::uint16_t* out, std::uint16_t* sum,
                               bool accumulate);

// Path start (no predecessor): L = C; adds into (or stores to) sum; returns min.
std::uint16_t path_start_scalar(const std::uint16_t* cost, int w, std::uint16_t* out, std::uint16_t* sum,
                                bool accumulate);

// All `paths` (2 or 4) paths of one pixel at once: for each j, path_step
// with prev[j], minq[j], p2[j] into out[j] (min into mins[j]); sum = the
// saturating sum of the paths' values. A path start is expressed as prev
// pointing at +inf lanes with minq = 0 and p2 = 0 (then L = C).
void pixel_paths(int paths, const std::uint16_t* cost, const std::uint16_t* const* prev, const std::uint16_t* minq,
                 const std::uint16_t* p2, std::uint16_t p1, int w, std::uint16_t* const* out, std::uint16_t* mins,
                 std::uint16_t* sum);
void pixel_paths_scalar(int paths, const std::uint16_t* cost, const std::uint16_t* const* prev,
                        const std::uint16_t* minq, const std::uint16_t* p2, std::uint16_t p1, int w,
                        std::uint16_t* const* out, std::uint16_t* mins, std::uint16_t* sum);

// --- paths in 8 bits (the byte sweep, byte_sweep.cpp) ---------------
// One pixel's step of a sweep's four paths with 8-bit values, each path a
// group of g = 8 or 16 lanes (a window g wide). pred (4 g bytes): group j
// holds path j's predecessor entry, 255 standing for +inf; shift[j] =
// lo - lo_q of that predecessor; p2[j] its P2; cost (g bytes, 255 =
// outside). With m_j the minimum of group j and q_j(i) = pred_j[i] for
// 0 <= i < g, else 255 (all saturating):
//   out_j[k] = cost[k] + (min(q_j(k+s), q_j(k+s-1) + p1, q_j(k+s+1) + p1,
//              m_j + p2_j) - m_j),   sum[k] = sum over j of out_j[k] (16 bits).
// Where the largest cost + 2 P2 stays below 255 (byte_paths_fit), this is
// pixel_paths of four paths with every value of 255 or more read as 255,
// and a predecessor entry of all +inf as a path start
// (Kernels.BytePixelIsPixelPathsBelow255 holds the two together).
void byte_pixel(int g, const std::uint8_t* pred, const int* shift, const std::uint8_t* p2, std::uint8_t p1,
                  const std::uint8_t* cost, std::uint8_t* out, std::uint16_t* sum);
void byte_pixel_scalar(int g, const std::uint8_t* pred, const int* shift, const std::uint8_t* p2, std::uint8_t p1,
                         const std::uint8_t* cost, std::uint8_t* out, std::uint16_t* sum);

// --- a row's step inputs (the byte sweep) ------------------------------
// What byte_pixel takes besides the paths, for every pixel of a row of a
// sweep in direction dir (+1: left to right and top down): group j < 3's
// predecessor is pixel clamp(x - 1 + j) of the previous row, group 3's
// pixel clamp(x - dir) of this row (clamped to [0, width)). Byte j of
// shifts[x] = lo[x] - lo of group j's predecessor, saturated to int8 (a
// shift past the window reads +inf on every lane already); byte j of
// p2s[x] = p2_by_step[img[x] - img of that predecessor] (the matcher's
// table, indexed -255..255; byte sweeps have P2 < 255). On a sweep's
// first row, lo_prev = lo and img_prev = img.
// The shifts of four predecessors as step_inputs packs them: a byte each,
// saturated to int8.
inline std::uint32_t pack_shifts(const int* s) {
  std::uint32_t r = 0;
  for (int j = 0; j < 4; ++j)
    r |= static_cast<std::uint32_t>(static_cast<std::uint8_t>(static_cast<std::int8_t>(std::clamp(s[j], -128, 127))))
         << (8 * j);
  return r;
}
struct StepRow {
  const std::int16_t* lo;
  const std::int16_t* lo_prev;
  const std::uint8_t* img;
  const std::uint8_t* img_prev;
  int width, dir;
  bool has_prev_row;
};
// The matcher's P2 table as max(trunc(num / (den + slope a)), least) for a
// step of size a, in float, which step_inputs evaluates in vectors where
// `exact` says that it gives the table's value for every step (else it
// reads the table pixel by pixel). Float quotients of integers below 2^24
// truncate to the integer quotient, so the adaptive P2 of SgmParams has an
// exact formula for every parameter set that validate() admits up to
// p2 * p2_gradient < 2^24.
struct P2Formula {
  float num = 0, den = 1, slope = 0;
  int least = 0;
  bool exact = false;
  [[nodiscard]] int at(int a) const {
    const float q = num / (den + slope * static_cast<float>(a));
    return std::max(static_cast<int>(q), least);
  }
};
// The matcher's P2 of every intensity step g = -255..255, at out[g + 255]:
// max(p1 + 1, adaptive ? p2 * gradient / (gradient + |g|) : p2) (SgmParams).
void p2_table(int p1, int p2, bool adaptive, int gradient, std::uint16_t* out);
// That table as a P2Formula, `exact` if it gives every entry.
P2Formula p2_formula(int p1, int p2, bool adaptive, int gradient, const std::uint16_t* p2_by_step);
void step_inputs(const StepRow& r, const std::uint16_t* p2_by_step, const P2Formula& f, std::uint32_t* shifts,
                 std::uint32_t* p2s);
void step_inputs_scalar(const StepRow& r, const std::uint16_t* p2_by_step, std::uint32_t* shifts, std::uint32_t* p2s);
// step_inputs_scalar of pixel x alone.
void step_inputs_pixel(const StepRow& r, const std::uint16_t* p2_by_step, int x, std::uint32_t* shifts,
                       std::uint32_t* p2s);

// --- winner take all ---------------------------------------------------
// Over the sums s on lanes [begin, end): the smallest sum, the
// first lane holding it, and the smallest sum outside best-1..best+1
// (kInf if none).
struct Winner {
  std::uint16_t best;
  int index;
  std::uint16_t second;
};
Winner select_winner(const std::uint16_t* s, int w, int begin, int end);
Winner select_winner_scalar(const std::uint16_t* s, int w, int begin, int end);

// Right-view winners: lane k of a left pixel with window start lo is right
// pixel xr = x - lo - k. `best`/`disp` point at that pixel's lane 0 in arrays
// indexed by j = W - 1 - xr (reversed, so lanes are consecutive). Where the
// sum s on a lane in [begin, end) is strictly below best, best and
// disp (= lo + k) are replaced.
void right_min(const std::uint16_t* s, int w, int begin, int end, int lo, std::uint16_t* best, std::uint16_t* disp);
void right_min_scalar(const std::uint16_t* s, int w, int begin, int end, int lo, std::uint16_t* best,
                      std::uint16_t* disp);

// Right-view winners kept in `banks` arrays of len lanes one after the
// other (left pixel x updating bank x % banks with right_min) merged into
// bank 0: per lane the smallest best, and among banks that have it the
// smallest disparity, which is what one array updated by every pixel in
// order of x would hold (the first pixel to reach a minimum keeps it, and
// for one right pixel a smaller x is a smaller disparity).
void merge_banks(std::uint16_t* best, std::uint16_t* disp, std::size_t len, int banks);

// right_min, then select_winner, on a whole window of w = 16 or 8 lanes
// (begin = 0, end = w): the slot sweep's common case in one kernel. Its
// twin is the two scalar kernels in that order.
Winner select_full16(const std::uint16_t* s, int lo, std::uint16_t* best, std::uint16_t* disp);
Winner select_full8(const std::uint16_t* s, int lo, std::uint16_t* best, std::uint16_t* disp);

// --- a winner's disparity ----------------------------------------------
// A pixel's decision from its window's winner (decide, decide.hpp): the
// integer disparity lo + index, or -1 where there is no winner or it is not
// unique (100 best > uniq second, uniq = 100 - the uniqueness percent);
// its value lo + index plus the sub-pixel offset (subpixel_offset with
// `fit`) of the sums at index - 1, index, index + 1 where both neighbours
// are lanes in [begin, end), else lo + index; +inf where d = -1.
struct Decision {
  int d;
  float v;
};
// select_winner and decide of eight consecutive pixels with whole windows
// of 8 lanes (s: 8 sums a pixel; begin = 0, end = 8), side by side in
// vectors: the selection's common case at full resolution. No right view.
void select_group8(const std::uint16_t* s, const std::int16_t* lo, SubpixelFit fit, unsigned uniq, int* d, float* v);
void select_group8_scalar(const std::uint16_t* s, const std::int16_t* lo, SubpixelFit fit, unsigned uniq, int* d,
                          float* v);

}  // namespace sw::core::kern
