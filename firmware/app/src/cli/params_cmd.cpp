#include "cli/params_cmd.hpp"

#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "sw/service/files.hpp"
#include "sw/service/error.hpp"
#include "sw/service/param_set.hpp"
#include "exit_codes.hpp"

namespace sw::app {

void add_params_command(CLI::App& app, int& exit_code) {
  CLI::App* p = app.add_subcommand("params", "parameter-set files");
  p->require_subcommand(1);
  auto path = std::make_shared<std::string>();
  CLI::App* v = p->add_subcommand("verify", "check a parameter-set file as the firmware reads it");
  v->add_option("file", *path, "parameter-set file")->required();
  v->callback([path, &exit_code] {
    const std::optional<std::string> bytes = service::read_file(*path);
    if (!bytes) {
      std::cerr << "stereoweighd: cannot read " << *path << "\n";
      exit_code = kExitDamagedSet;
      return;
    }
    try {
      const service::ParamSet set = service::ParamSet::from_container(*bytes);
      nlohmann::json out = {{"id", set.id}, {"sha256", service::hex(set.sha256)},
                            {"schema_version", service::Schema::get().version()}, {"settings", set.settings()}};
      std::cout << out.dump() << "\n";
      exit_code = kExitDone;
    } catch (const service::ServiceError& e) {
      std::cerr << "stereoweighd: " << *path << ": " << e.what() << "\n";
      exit_code = kExitDamagedSet;
    }
  });
}

}  // namespace sw::app
