#pragma once
#include <CLI/CLI.hpp>

namespace sw::app {
// `stereoweighd run --config FILE`: the appliance.
void add_run_command(CLI::App& app, int& exit_code);
// `stereoweighd check-config --config FILE [--json]`: the run configuration
// checked as `run` checks it, without starting.
void add_check_config_command(CLI::App& app, int& exit_code);
}  // namespace sw::app
