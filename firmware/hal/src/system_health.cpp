#include "sw/hal/system_health.hpp"

#include <sys/timex.h>

#include <fstream>

namespace sw::hal {
namespace {

std::optional<long long> read_number(const std::string& path, int base) {
  std::ifstream in(path);
  std::string text;
  if (!in || !(in >> text)) return std::nullopt;
  try {
    std::size_t used = 0;
    const long long v = std::stoll(text, &used, base);
    if (used != text.size()) return std::nullopt;
    return v;
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

// TIME_ERROR or STA_UNSYNC: no daemon has set the clock since the boot, or
// it lost its source (adjtimex(2)).
std::optional<bool> clock_synchronised() {
  timex t{};
  const int state = adjtimex(&t);
  if (state < 0) return std::nullopt;
  return state != TIME_ERROR && !(t.status & STA_UNSYNC);
}

}  // namespace

SystemHealth read_system_health(const HealthSources& from) {
  SystemHealth h;
  if (const auto m = read_number(from.soc_temp, 10)) h.soc_temp_c = static_cast<double>(*m) / 1000.0;
  if (const auto t = read_number(from.throttled, 16)) h.throttled = static_cast<std::uint32_t>(*t);
  h.clock_synchronised = clock_synchronised();
  return h;
}

}  // namespace sw::hal
