#pragma once
// One logger per module of the appliance, to stderr (journald reads it).
#include <spdlog/spdlog.h>

#include <memory>
#include <string>

#include "appliance/run_config.hpp"

namespace sw::app {

// The modules a configuration may set a level for (log.modules).
inline constexpr const char* kLogModules[] = {"app", "capture", "measure", "modbus"};

[[nodiscard]] std::shared_ptr<spdlog::logger> module_logger(const std::string& name);
// Each module's level: its own from log.modules, else log.level.
void apply_log_levels(const Config& c);

}  // namespace sw::app
