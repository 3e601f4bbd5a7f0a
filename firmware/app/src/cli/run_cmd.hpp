#pragma once
#include <CLI/CLI.hpp>

namespace sw::app {
// `stereoweighd run --config FILE`: the appliance.
void add_run_command(CLI::App& app, int& exit_code);
}  // namespace sw::app
