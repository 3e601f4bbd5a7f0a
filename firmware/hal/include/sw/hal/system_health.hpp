#pragma once
// The board's own health beside each result: the SoC's temperature, the
// Raspberry Pi firmware's throttling flags and whether the system clock is
// synchronised (a result's timestamp before that is the board's guess:
// the Pi has no battery-backed clock). Each is unknown where the system
// does not say.
#include <cstdint>
#include <optional>
#include <string>

namespace sw::hal {

struct SystemHealth {
  std::optional<double> soc_temp_c;          // thermal zone 0
  std::optional<std::uint32_t> throttled;    // the firmware's get_throttled bits (Pi: under-voltage 0x1, throttled 0x4, ...)
  std::optional<bool> clock_synchronised;    // the kernel's view (adjtimex): an NTP or PTP daemon disciplines it
};

struct HealthSources {
  // millidegrees Celsius, as the kernel's thermal zones give it
  std::string soc_temp = "/sys/class/thermal/thermal_zone0/temp";
  // Raspberry Pi kernels: the firmware's throttling word in hex
  std::string throttled = "/sys/devices/platform/soc/soc:firmware/get_throttled";
};

[[nodiscard]] SystemHealth read_system_health(const HealthSources& from = {});

}  // namespace sw::hal
