#pragma once
#include <CLI/CLI.hpp>

namespace sw::app {
// `stereoweighd disparity LEFT RIGHT OUT.pfm --max-disp N ...`
void add_disparity_command(CLI::App& app, int& exit_code);
}  // namespace sw::app
