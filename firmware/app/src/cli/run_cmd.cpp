// `stereoweighd run --config FILE`: the configuration read and checked,
// the log levels set, the signals that stop the loop installed, the
// appliance run.
#include "cli/run_cmd.hpp"

#include <signal.h>

#include <memory>
#include <string>

#include "appliance/appliance.hpp"
#include "appliance/logging.hpp"
#include "appliance/run_config.hpp"
#include "sw/core/image/error.hpp"

namespace sw::app {

void add_run_command(CLI::App& app, int& exit_code) {
  auto path = std::make_shared<std::string>();
  CLI::App* c = app.add_subcommand("run", "the appliance: capture, measure, serve Modbus");
  c->add_option("--config", *path, "configuration file (JSON)")->required();
  c->callback([path, &exit_code] {
    Config cfg;
    try {
      cfg = load_config(*path);
    } catch (const core::Error& e) {
      spdlog::error("config: {}", e.what());
      exit_code = kExitConfig;
      return;
    }
    apply_log_levels(cfg);
    // SIGTERM / SIGINT end the loop cleanly (systemd stop, Ctrl-C).
    struct sigaction sa {};
    sa.sa_handler = [](int) { g_stop = true; };
    sigaction(SIGTERM, &sa, nullptr);
    sigaction(SIGINT, &sa, nullptr);
    try {
      Appliance a(cfg);
      exit_code = a.run();
      g_stop = false;
    } catch (const core::Error& e) {
      spdlog::error("{}", e.what());
      exit_code = kExitHardware;
    }
  });
}

}  // namespace sw::app
