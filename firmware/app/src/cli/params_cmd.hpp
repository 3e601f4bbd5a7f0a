#pragma once
#include <CLI/CLI.hpp>

namespace sw::app {
// `stereoweighd params verify FILE`: the firmware's own judgement of a
// parameter-set file (exit 0 intact, 6 damaged or of an unknown schema),
// so a set built on a laptop can be checked by the code that will read it.
void add_params_command(CLI::App& app, int& exit_code);
}  // namespace sw::app
