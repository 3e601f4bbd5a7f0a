// `stereoweighd run --config FILE`: the configuration read and checked,
// the log levels set, the signals that stop the loop installed, the
// appliance run.
#include "cli/run_cmd.hpp"

#include <signal.h>

#include <iostream>
#include <memory>
#include <string>

#include "appliance/appliance.hpp"
#include "appliance/logging.hpp"
#include "appliance/run_config.hpp"
#include "sw/core/error.hpp"
#include "sw/service/files.hpp"
#include "sw/service/sha256.hpp"
#include "exit_codes.hpp"

namespace sw::app {

void add_run_command(CLI::App& app, int& exit_code) {
  auto path = std::make_shared<std::string>();
  CLI::App* c = app.add_subcommand("run", "the appliance: capture, measure, serve Modbus");
  c->add_option("--config", *path, "configuration file (JSON)")->required();
  c->callback([path, &exit_code] {
    Config cfg;
    try {
      const CheckedConfig checked = load_config(*path);
      cfg = checked.config;
      cfg.config_sha256 = service::hex(service::sha256(service::read_file(*path).value_or("")));
      apply_log_levels(cfg);
      for (const auto& n : checked.notes) module_logger("app")->warn("config {}: {}", *path, n);
    } catch (const core::Error& e) {
      spdlog::error("config: {}", e.what());
      exit_code = kExitConfig;
      return;
    }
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

void add_check_config_command(CLI::App& app, int& exit_code) {
  struct Options {
    std::string path;
    bool json = false;
  };
  auto o = std::make_shared<Options>();
  CLI::App* c = app.add_subcommand("check-config", "check a run configuration as `run` does, without starting");
  c->add_option("--config", o->path, "configuration file (JSON)")->required();
  c->add_flag("--json", o->json, "the verdict, the notes and every key as it would be used, as JSON");
  c->callback([o, &exit_code] {
    static const char* const kVerdict[] = {"valid", "adjusted", "refused"};
    try {
      const CheckedConfig r = check_config(o->path);
      const char* verdict = kVerdict[static_cast<int>(r.status)];
      if (o->json) {
        std::cout << nlohmann::json{{"status", verdict}, {"notes", r.notes}, {"values", r.values}}.dump(1) << "\n";
      } else {
        std::cout << o->path << ": " << verdict << "\n";
        for (const auto& n : r.notes) std::cout << "  " << n << "\n";
      }
      exit_code = r.status == service::Validity::kInvalid ? kExitConfig : kExitDone;
    } catch (const core::Error& e) {
      std::cerr << "check-config: " << e.what() << "\n";
      exit_code = kExitConfig;
    }
  });
}

}  // namespace sw::app
