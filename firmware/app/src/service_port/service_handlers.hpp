#pragma once
// The service port's messages, each a few lines over the settings keeper and
// the appliance (docs/protocol.md). Registered on a ServiceServer.
#include <cstdint>
#include <string>

#include "service_decl.hpp"
#include "service_port/service_server.hpp"
#include "service_port/settings_keeper.hpp"

namespace sw::app {

// What the service port asks of the running appliance.
class ApplianceHooks {
 public:
  virtual ~ApplianceHooks() = default;
  virtual bool trigger() = 0;
  struct Result {
    std::uint32_t seq = 0;
    std::uint64_t time_ms = 0;
    double volume_m3 = 0, mass_kg = 0, level_m = 0, quality = 0;
    std::uint16_t status = 0, fault_code = 0;
  };
  virtual Result last_result() = 0;
  virtual std::uint32_t uptime_s() = 0;
  // PNG of picture `kind` of the last measurement or capture; empty if there
  // is none. `seq` receives the measurement or capture it belongs to.
  virtual std::string image_png(service::decl::ImageKind kind, std::uint32_t* seq) = 0;
  virtual std::string selftest(bool* ok) = 0;
  struct TareReport {
    std::string set_id;
    double camera_height_m = 0, tilt_deg = 0, coverage = 0;
    int captures = 0;
  };
  // Each throws service::ServiceError (busy, a capture fault, a refused tare).
  virtual TareReport take_tare(int count) = 0;
  struct SphereReport {
    double diameter_m = 0, rms_m = 0;
    int points = 0;
    std::uint32_t seq = 0;
  };
  virtual SphereReport check_sphere() = 0;
  struct CaptureReport {
    std::uint32_t seq = 0;
    int width = 0, height = 0;
  };
  virtual CaptureReport capture_raw() = 0;
  virtual void reboot() = 0;
};

struct FirmwareId {
  std::string version, hash;
};

void register_service_handlers(ServiceServer& server, SettingsKeeper& keeper, ApplianceHooks& box, const FirmwareId& fw);

}  // namespace sw::app
