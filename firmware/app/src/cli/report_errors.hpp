#pragma once
// How an offline command ends: its own exit code, or a core::Error's message
// on stderr and the error's exit code (exit_codes.hpp); any other exception
// is an invalid argument (CLI11 and the standard library throw those).
#include <cstdio>
#include <exception>

#include "exit_codes.hpp"
#include "sw/core/error.hpp"

namespace sw::app {

template <typename Run>
int report_errors(const char* command, Run&& run) {
  try {
    return run();
  } catch (const core::Error& e) {
    std::fprintf(stderr, "stereoweighd %s: %s\n", command, e.what());
    return exit_code_of(e.code());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "stereoweighd %s: %s\n", command, e.what());
    return exit_code_of(core::ErrorCode::kInvalidArgument);
  }
}

}  // namespace sw::app
