#pragma once
// The portable SIMD layer is Google Highway (Debian's libhwy 1.0.3): every
// hot kernel is one source compiled for each target of the architecture
// (NEON on aarch64, AVX2/AVX3_DL on x86-64, plus the portable EMU128)
// and picked at run time for the CPU it runs on.
#include <cstdint>
#include <string>
#include <vector>

namespace sw::core::simd {

// Name of the target the dispatcher selects on this CPU ("NEON", "AVX2", ...).
[[nodiscard]] std::string active_target();
// Every target compiled into this binary that this CPU can run.
[[nodiscard]] std::vector<std::int64_t> runnable_targets();
[[nodiscard]] std::string target_name(std::int64_t target);

// Forces dispatch to one target for the lifetime of the object (tests use it
// to run each compiled kernel against its scalar twin).
class ScopedTarget {
 public:
  explicit ScopedTarget(std::int64_t target);
  ~ScopedTarget();
  ScopedTarget(const ScopedTarget&) = delete;
  ScopedTarget& operator=(const ScopedTarget&) = delete;
};

}  // namespace sw::core::simd
