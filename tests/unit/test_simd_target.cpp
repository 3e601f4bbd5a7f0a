#include <gtest/gtest.h>

#include "sw/core/simd/targets.hpp"

namespace sw::core::simd {
namespace {

// What the dispatcher should pick, derived from the CPU's own feature bits
// (cpuid on x86; on aarch64 NEON is the only target), not from Highway.
std::string expected_target() {
#if defined(__x86_64__)
  // compiled on x86: AVX3_DL, AVX2 and the scalar baseline (firmware/core/CMakeLists.txt)
  __builtin_cpu_init();
  if (__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
      __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512dq") &&
      __builtin_cpu_supports("avx512vnni") && __builtin_cpu_supports("avx512vbmi2") &&
      __builtin_cpu_supports("avx512bitalg") && __builtin_cpu_supports("avx512vpopcntdq"))
    return "AVX3_DL|AVX2";  // Highway also asks for VAES and VPCLMULQDQ, which cpu_supports cannot tell
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("bmi2") && __builtin_cpu_supports("fma")) return "AVX2";
  return "SCALAR";
#elif defined(__aarch64__)
  return "NEON";  // the only aarch64 target compiled (firmware/core/CMakeLists.txt), SVE CPU or not
#else
  return "EMU128";
#endif
}

TEST(SimdTarget, DispatcherPicksTheBestTargetOfThisCpu) {
  const std::string want = expected_target();
  const std::string got = active_target();
  EXPECT_NE(want.find(got), std::string::npos) << "expected " << want << ", dispatcher picked " << got;
  std::cout << "[ simd     ] active target: " << got << "\n";
}

TEST(SimdTarget, ScopedTargetForcesEachRunnableTarget) {
  for (auto t : runnable_targets()) {
    ScopedTarget force(t);
    EXPECT_EQ(active_target(), target_name(t));
  }
}

}  // namespace
}  // namespace sw::core::simd
