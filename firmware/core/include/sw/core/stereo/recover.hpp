#pragma once
// Thin-structure recovery: what the pyramid lost, found again at full
// resolution.
//
// A rod or a wire a few pixels wide vanishes from the coarse levels, and
// the full-resolution windows, placed around the coarse estimates, never
// reach its disparity: the matcher gives it the background's. Those pixels
// stand out by their census cost at the disparity they got. A pixel is a
// suspect when the cost of its 3x3 neighbourhood at its disparity is
// high in itself and against its surroundings; it is then tried at the
// disparities that are common around it (the peaks of the disparity
// histogram of its 3x3 tiles of 32 px: a structure is rarely lost
// everywhere along its length), and takes the best one when that costs
// clearly less, the right view agrees (the same search from the right
// pixel it lands on), and enough of its neighbours took the same. Work
// follows the suspects and the peaks, not the range; every step is in
// integers, so the result is the same on every architecture and executor.
//
// Off by default: at 1.6 MP it costs 12-13 ms on top of a 50-60 ms match
// (docs/disparity.md), which the speed target against OpenCV's 3WAY
// cannot carry yet.
#include <cstdint>
#include <vector>

#include "sw/core/image/plane.hpp"
#include "sw/core/stereo/census.hpp"
#include "sw/core/util/executor.hpp"

namespace sw::core {

struct RecoverParams {
  bool enabled = false;
  // Suspect: the 3x3 census cost (5x5 census, 24 bits a pixel) at the
  // pixel's disparity above suspect_bits a pixel (texture matched right
  // stays at 1-3 under sensor noise) and above 3/2 of the mean over its
  // 3x3 tiles (so that a weakly textured area, where every cost is high,
  // is not searched everywhere). Invalid pixels count as the full 24.
  // Judged on the pixels of even row and column; a suspect's 2x2 cell is
  // searched.
  int suspect_bits = 4;
  int tile = 32;            // px (even): the tiles of the surroundings and of the histogram
  int peaks = 4;            // peaks of the 3x3 tiles' histogram tried
  int reach = 1;            // each peak +- reach
  // Taken when the best candidate costs less than 3/4 of the current
  // disparity and at least min_agreeing of the 8 neighbours took a
  // disparity within 1 of it (a lone pixel is noise, a rod is a line).
  int min_agreeing = 3;
  int passes = 2;           // the second pass sees the first one's peaks
};

// Per-pixel memory the recovery keeps between calls, so that a box
// matching every few seconds does not clear 4 bytes a pixel each time: at
// rest every forward find is -1 and every flag 0, as each call leaves them.
struct RecoverWorkspace {
  std::vector<std::int16_t> fwd;
  std::vector<std::uint8_t> agree, confirmed;
};

// Replaces lost thin-structure disparities in `disp` (left view, full
// resolution, +inf = invalid) with integer ones from [min_disp, max_disp],
// judged on the 5x5 census images of the two views (the full-resolution
// level's own: the matcher hands them over); returns how many pixels
// changed. The sub-pixel refinement comes after. Throws
// Error(kInvalidArgument) for another census.
int recover_thin_structures(const CensusImage& left, const CensusImage& right, int min_disp, int max_disp,
                            const RecoverParams& p, Executor& ex, Disparity& disp, RecoverWorkspace* workspace = nullptr);

}  // namespace sw::core
