#include "sw/core/simd/targets.hpp"

#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "simd/targets.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

HWY_BEFORE_NAMESPACE();
namespace sw::core::simd::HWY_NAMESPACE {
// Each compiled target answers with its own id; the dispatcher's choice is
// then exactly the code path every other kernel will take.
std::int64_t WhoAmI() { return HWY_TARGET; }
}  // namespace sw::core::simd::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace sw::core::simd {
HWY_EXPORT(WhoAmI);

std::string target_name(std::int64_t target) { return hwy::TargetName(target); }

std::string active_target() { return target_name(HWY_DYNAMIC_DISPATCH(WhoAmI)()); }

std::vector<std::int64_t> runnable_targets() { return hwy::SupportedAndGeneratedTargets(); }

ScopedTarget::ScopedTarget(std::int64_t target) { hwy::SetSupportedTargetsForTest(target); }
ScopedTarget::~ScopedTarget() { hwy::SetSupportedTargetsForTest(0); }
}  // namespace sw::core::simd
#endif
