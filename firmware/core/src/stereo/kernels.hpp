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
#include <cstddef>
#include <cstdint>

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

// --- paths in 8 bits (the narrow sweep, narrow_sweep.cpp) ---------------
// One pixel's step of a sweep's four paths with 8-bit values, each path a
// group of g = 8 or 16 lanes (a window g wide). pred (4 g bytes): group j
// holds path j's predecessor entry, 255 standing for +inf; shift[j] =
// lo - lo_q of that predecessor; p2[j] its P2; cost (g bytes, 255 =
// outside). With m_j the minimum of group j and q_j(i) = pred_j[i] for
// 0 <= i < g, else 255 (all saturating):
//   out_j[k] = cost[k] + (min(q_j(k+s), q_j(k+s-1) + p1, q_j(k+s+1) + p1,
//              m_j + p2_j) - m_j),   sum[k] = sum over j of out_j[k] (16 bits).
// Where the largest cost + 2 P2 stays below 255 (narrow_paths_fit), this is
// pixel_paths of four paths with every value of 255 or more read as 255,
// and a predecessor entry of all +inf as a path start
// (Kernels.NarrowPixelIsPixelPathsBelow255 holds the two together).
void narrow_pixel(int g, const std::uint8_t* pred, const int* shift, const std::uint8_t* p2, std::uint8_t p1,
                  const std::uint8_t* cost, std::uint8_t* out, std::uint16_t* sum);
void narrow_pixel_scalar(int g, const std::uint8_t* pred, const int* shift, const std::uint8_t* p2, std::uint8_t p1,
                         const std::uint8_t* cost, std::uint8_t* out, std::uint16_t* sum);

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

// right_min, then select_winner, on a whole window of w = 16 or 8 lanes
// (begin = 0, end = w): the slot sweep's common case in one kernel. Its
// twin is the two scalar kernels in that order.
Winner select_full16(const std::uint16_t* s, int lo, std::uint16_t* best, std::uint16_t* disp);
Winner select_full8(const std::uint16_t* s, int lo, std::uint16_t* best, std::uint16_t* disp);

}  // namespace sw::core::kern
