#pragma once
// Runs a test body once per SIMD target this CPU can run, the dispatcher
// forced to that target, with the target's name in any failure.
#include <gtest/gtest.h>

#include "sw/core/simd/targets.hpp"

namespace sw::test {

template <typename F>
void for_each_target(F&& f) {
  for (auto t : core::simd::runnable_targets()) {
    core::simd::ScopedTarget force(t);
    SCOPED_TRACE(core::simd::target_name(t));
    f();
  }
}

}  // namespace sw::test
