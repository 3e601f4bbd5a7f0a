#include "sw/hal/lines.hpp"

#if SW_HAVE_GPIOD
#include "gpiod_lines.hpp"
#endif

namespace sw::hal {

std::unique_ptr<Lines> make_lines(const std::string& spec, Clock& clock, std::string& error) {
  if (spec == "sim") return std::make_unique<SimLines>(clock);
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
