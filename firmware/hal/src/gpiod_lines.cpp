#include "gpiod_lines.hpp"

#include <stdexcept>

namespace sw::hal {

std::unique_ptr<Lines> make_gpiod_lines(const std::string& spec, std::string& error) {
  const auto colon = spec.find(':');
  if (colon == std::string::npos) {
    error = "gpiod spec must be CHIP:trigger=N,led=M[,...], got '" + spec + "'";
    return nullptr;
  }
  try {
    const Wiring w = parse_wiring(spec.substr(colon + 1));
    const std::string chip = spec.substr(0, colon);
    auto driver = open_gpiod_driver(chip, "gpiod:" + spec);
    if (!driver) {
      error = "gpiod: cannot open " + chip + " (no GPIO chip with that name, label or path)";
      return nullptr;
    }
    return std::make_unique<WiredLines>(std::move(driver), w);
  } catch (const std::exception& e) {
    error = std::string("gpiod: ") + e.what();
    return nullptr;
  }
}

}  // namespace sw::hal
