#include "appliance/logging.hpp"

#include <spdlog/sinks/stdout_sinks.h>

namespace sw::app {

std::shared_ptr<spdlog::logger> module_logger(const std::string& name) {
  auto l = spdlog::get(name);
  return l ? l : spdlog::stderr_logger_mt(name);
}

void apply_log_levels(const Config& c) {
  for (const char* m : kLogModules) {
    auto l = module_logger(m);
    const auto it = c.module_levels.find(m);
    l->set_level(spdlog::level::from_str(it != c.module_levels.end() ? it->second : c.log_level));
  }
}

}  // namespace sw::app
