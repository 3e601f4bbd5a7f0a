#include "cli/version_cmd.hpp"

#include <ostream>

#include "sw/core/simd/targets.hpp"
#include "sw/version.hpp"

namespace sw::app {

namespace {
#if defined(__aarch64__)
constexpr const char* kArch = "aarch64";
#elif defined(__x86_64__)
constexpr const char* kArch = "x86_64";
#else
constexpr const char* kArch = "unknown";
#endif
}  // namespace

void print_version(std::ostream& out) {
  out << "stereoweighd " << build::kVersion << "\n"
      << "git: " << build::kGitHash << "\n"
      << "build: " << build::kBuildType << "\n"
      << "arch: " << kArch << "\n"
      << "simd: " << core::simd::active_target() << "\n"
      << "sealed replay: " << (SW_SEALED_REPLAY ? "allowed (a development build)" : "refused") << "\n"
      << "simd-runnable:";
  for (auto t : core::simd::runnable_targets()) out << ' ' << core::simd::target_name(t);
  out << "\n";
}

}  // namespace sw::app
