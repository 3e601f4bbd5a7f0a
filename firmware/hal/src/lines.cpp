#include "sw/hal/lines.hpp"

namespace sw::hal {

std::unique_ptr<Lines> make_lines(const std::string& spec, Clock& clock, std::string& error) {
  if (spec == "sim") return std::make_unique<SimLines>(clock);
  error = "unknown lines backend '" + spec + "' (known: sim)";
  return nullptr;
}

}  // namespace sw::hal
