#include "sw/hal/lines.hpp"

#include <nlohmann/json.hpp>

#include <fstream>

#if SW_HAVE_GPIOD
#include "gpiod_lines.hpp"
#endif

namespace sw::hal {

std::optional<bool> SimLines::get(Input input) {
  if (inputs_.empty()) return std::nullopt;
  std::ifstream in(inputs_);
  if (!in) return false;  // no file: contacts open
  try {
    const auto j = nlohmann::json::parse(in);
    return j.value(input == Input::kGateClosed ? "gate_closed" : "service", false);
  } catch (const std::exception&) {
    return std::nullopt;  // a half-written file: no reading this time
  }
}

std::unique_ptr<Lines> make_lines(const std::string& spec, Clock& clock, std::string& error) {
  if (spec == "sim") return std::make_unique<SimLines>(clock);
  const std::string kSimInputs = "sim:inputs=";
  if (spec.rfind(kSimInputs, 0) == 0) return std::make_unique<SimLines>(clock, spec.substr(kSimInputs.size()));
  const std::string kGpiod = "gpiod:";
  if (spec.rfind(kGpiod, 0) == 0) {
#if SW_HAVE_GPIOD
    return make_gpiod_lines(spec.substr(kGpiod.size()), error);
#else
    error = "this build has no libgpiod backend";
    return nullptr;
#endif
  }
  error = "unknown lines backend '" + spec + "' (known: sim, gpiod:CHIP:trigger=N,led=M)";
  return nullptr;
}

}  // namespace sw::hal
