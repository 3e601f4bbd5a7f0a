// What a Modbus client may write (Modbus thread): commands and the
// material are queued for the loop; a density commits a parameter set.
#include "appliance/appliance.hpp"
#include "appliance/params_apply.hpp"
#include "sw/service/error.hpp"

namespace sw::app {
namespace mm = modbus_map;

int Appliance::on_write(int address, std::uint16_t v) {
  if (address == mm::kHr_density_kg_m3) return write_density(v);
  std::lock_guard lk(mu_);
  if (address == mm::kHr_command) {
    if (v == mm::kCommand_trigger) {
      trigger_ = true;
    } else if (v == mm::kCommand_take_tare) {
      if (measuring_) return MODBUS_EXCEPTION_SLAVE_OR_SERVER_BUSY;
      tare_ = true;
    } else if (v == mm::kCommand_clear_faults) {
      clear_ = true;
    } else {
      return MODBUS_EXCEPTION_ILLEGAL_DATA_VALUE;
    }
  } else if (address == mm::kHr_material) {
    if (v < mm::kMaterialMin || v > mm::kMaterialMax) return MODBUS_EXCEPTION_ILLEGAL_DATA_VALUE;
    if (measuring_) return MODBUS_EXCEPTION_SLAVE_OR_SERVER_BUSY;
    material_ = v;
  }
  cv_.notify_all();
  return 0;
}

// A density is part of the parameter set: writing it commits a new set,
// which the seal guards and the event log records.
int Appliance::write_density(std::uint16_t v) {
  int material = 0;
  {
    std::lock_guard lk(mu_);
    material = material_;
  }
  struct Row {
    service::Err err;
    int exception;
  };
  static constexpr Row kExceptions[] = {
      {service::Err::k_sealed, MODBUS_EXCEPTION_ILLEGAL_FUNCTION},
      {service::Err::k_out_of_range, MODBUS_EXCEPTION_ILLEGAL_DATA_VALUE},
      {service::Err::k_bad_request, MODBUS_EXCEPTION_ILLEGAL_DATA_VALUE},
      {service::Err::k_busy, MODBUS_EXCEPTION_SLAVE_OR_SERVER_BUSY},
  };
  try {
    keeper_.change(density_key(material), static_cast<double>(v), "modbus");
  } catch (const service::ServiceError& e) {
    log_modbus_->warn("density write refused: {}", e.what());
    for (const Row& r : kExceptions)
      if (r.err == e.code()) return r.exception;
    return MODBUS_EXCEPTION_SLAVE_OR_SERVER_FAILURE;
  }
  return 0;  // the loop wakes for the new set and publishes it
}

}  // namespace sw::app
