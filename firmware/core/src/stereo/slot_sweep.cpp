// The slot sweep (slot_sweep-inl.h) for the finer levels' widths, 8 and 16, and
// its entry point, which hands the coarsest levels' widths to slot_sweep_coarse.cpp.
// The sweep itself is slot_sweep-inl.h.
#include "sgm_internal.hpp"

#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "stereo/slot_sweep.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#include "stereo/slot_sweep-inl.h"

HWY_BEFORE_NAMESPACE();
namespace sw::core::detail::HWY_NAMESPACE {

void SlotSweepFine(const SweepContext& c, int dir) {
  switch (slot_width(*c.win)) {
    case 8: return SweepWidth<8>(c, dir);
    default: return SweepWidth<16>(c, dir);
  }
}

}  // namespace sw::core::detail::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace sw::core::detail {
HWY_EXPORT(SlotSweepFine);
void slot_sweep(const SweepContext& c, int dir) {
  const int w = slot_width(*c.win);
  if (w == 8 || w == 16)
    HWY_DYNAMIC_DISPATCH(SlotSweepFine)(c, dir);
  else
    slot_sweep_coarse(c, dir);
}
}  // namespace sw::core::detail
#endif
