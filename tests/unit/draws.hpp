#pragma once
// How many random draws a statistical test makes. Under the sanitizers
// (SW_SANITIZE, a Debug build about ten times slower) one draw checks the
// memory and the arithmetic of the path; the spread over many draws is the
// Release builds' to check (host and aarch64 run them all).
#include <cstddef>
#include <initializer_list>
#include <vector>

namespace sw::test {

#ifdef SW_SANITIZED
inline constexpr bool kSanitized = true;
#else
inline constexpr bool kSanitized = false;
#endif

// `all` in Release, its first element alone under the sanitizers.
template <typename T>
std::vector<T> draws(std::initializer_list<T> all) {
  std::vector<T> v(all);
  if (kSanitized) v.resize(1);
  return v;
}

}  // namespace sw::test
