#pragma once
// Semi-global matching (Hirschmueller 2008) on per-pixel disparity windows:
// census Hamming cost, 8 (or 4) aggregation paths, winner-take-all with a
// uniqueness test, a sub-pixel fit on the aggregated costs, and a
// left-right check against the right-view winners read from the same sums.
#include <string>
#include <utility>
#include <vector>

#include "sw/core/image/plane.hpp"
#include "sw/core/stereo/census.hpp"
#include "sw/core/stereo/recover.hpp"
#include "sw/core/stereo/windows.hpp"
#include "sw/core/util/executor.hpp"
#include "sw/core/util/large_buffer.hpp"

namespace sw::core {

enum class SubpixelFit { kNone, kParabola, kSymmetricV };

struct SgmParams {
  CensusWindow census = CensusWindow::k5x5;
  int paths = 8;             // 8, or 4 (horizontal and vertical only)
  int p1 = 7;                // penalty of a one-disparity step
  int p2 = 86;               // penalty of a larger jump (before adaptation)
  bool adaptive_p2 = true;   // P2 / (1 + |dI| / p2_gradient): jumps are cheaper across intensity edges
  int p2_gradient = 16;
  int uniqueness = 5;        // percent the second best (outside +-1) must exceed the best by
  int lr_tolerance = 1;      // |d_left - d_right| allowed, pixels
  SubpixelFit fit = SubpixelFit::kSymmetricV;
  // Levels whose windows are all 16 wide take a sweep with fixed entry
  // slots; false forces the general sweep (the tests compare the two).
  bool slot_sweep = true;
  // Such levels with windows 8 or 16 wide and 8 paths keep their path
  // values in 8 bits where the largest cost + 2 P2 stays below 255 (the
  // defaults: 24 + 172): the same bits, ~30 % less time at full
  // resolution (docs/disparity.md); false keeps
  // 16 bits (the tests compare the two).
  bool byte_paths = true;
  // In 8 bits, the first sweep to reach a row keeps its matching costs for
  // the second (a cost volume of a byte a lane: 12.7 MB at 1.6 MP): the
  // same bits, the costs computed once instead of twice; false makes each
  // sweep compute its own (the tests compare the two).
  bool shared_costs = true;
};

// Throws Error(kInvalidArgument) with the reason when a parameter is out of
// range. In particular P2 is bounded so that 8 path sums of a window with
// a candidate cannot saturate 16 bits: that keeps the result independent of the order paths are summed
// in, hence of the thread count.
void validate(const SgmParams& p);

using StageTimes = std::vector<std::pair<std::string, double>>;  // stage, milliseconds

// Memory a matcher keeps between calls (grow-only), so that a box matching
// every few seconds does not fault in a fresh cost volume each time.
struct SgmWorkspace {
  LargeBuffer<std::uint16_t> volume;  // the path sums
  LargeBuffer<std::uint8_t> costs;    // the byte sweep's shared costs (SgmParams::shared_costs)
  RecoverWorkspace recover;           // the thin-structure recovery's (recover.hpp)
};

// Whether sgm_match keeps this level's path values in 8 bits: byte_paths
// and slot_sweep set, 8 paths, windows all 8 or 16 wide, the largest cost
// + 2 P2 below 255 (32 a census word), and a SIMD target.
[[nodiscard]] bool byte_paths_apply(const SgmParams& p, const DisparityWindows& windows);

// The census images of a level's two views.
struct CensusPair {
  CensusImage left, right;
};

// One pyramid level. Returns the left disparity (+inf where invalid).
// `census` (optional) receives the level's census images (the
// thin-structure recovery judges on them).
[[nodiscard]] Disparity sgm_match(const Gray8& left, const Gray8& right, const DisparityWindows& windows,
                                  const SgmParams& params, Executor& ex, StageTimes* times = nullptr,
                                  SgmWorkspace* workspace = nullptr, CensusPair* census = nullptr);

}  // namespace sw::core
