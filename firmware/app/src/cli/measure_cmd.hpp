#pragma once
#include <CLI/CLI.hpp>

namespace sw::app {
// `stereoweighd measure SCENE [--density KG_M3 | --material NAME] [--json] [--save-debug DIR]`
void add_measure_command(CLI::App& app, int& exit_code);
}  // namespace sw::app
