#pragma once
#include <iosfwd>

namespace sw::app {
// `stereoweighd --version`: version, git hash, build type, architecture and
// the SIMD target the dispatcher selects on this CPU.
void print_version(std::ostream& out);
}  // namespace sw::app
