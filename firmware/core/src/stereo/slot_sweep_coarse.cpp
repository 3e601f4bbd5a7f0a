// The slot sweep (slot_sweep-inl.h) for a coarsest level's widths, 32 and 48.
// The sweep itself is slot_sweep-inl.h.
#include "sgm_internal.hpp"

#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "stereo/slot_sweep_coarse.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#include "stereo/slot_sweep-inl.h"

HWY_BEFORE_NAMESPACE();
namespace sw::core::detail::HWY_NAMESPACE {

void SlotSweepCoarse(const SweepContext& c, int dir) {
  switch (slot_width(*c.win)) {
    case 32: return SweepWidth<32>(c, dir);
    default: return SweepWidth<48>(c, dir);
  }
}

}  // namespace sw::core::detail::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace sw::core::detail {
HWY_EXPORT(SlotSweepCoarse);
void slot_sweep_coarse(const SweepContext& c, int dir) { HWY_DYNAMIC_DISPATCH(SlotSweepCoarse)(c, dir); }
}  // namespace sw::core::detail
#endif
