// What a Modbus client may write (Modbus threads): commands and the
// material are queued for the loop; a density commits a parameter set.
#include "appliance/appliance.hpp"
#include "appliance/params_apply.hpp"
#include "sw/service/error.hpp"

namespace sw::app {
namespace mm = modbus_map;

// A write is taken whole or not at all: every register is checked first
// (under the lock, against the state the loop leaves), then the density,
// the only one that can fail in the taking (the store), is committed, then
// the others are queued. A register that the check refuses, or a density
// the keeper refuses, leaves every register of the write as it was.
int Appliance::on_write(int address, const std::vector<std::uint16_t>& values) {
  const bool sealed = keeper_.sealed();
  int density = -1, ex = 0;
  std::string why;  // a refusal the event log keeps
  {
    std::lock_guard lk(mu_);
    for (std::size_t k = 0; k < values.size() && !ex; ++k) {
      const int a = address + static_cast<int>(k);
      if (a == mm::kHr_density_kg_m3) density = values[k];
      else ex = check_register(a, values[k], sealed, &why);
    }
  }
  if (!why.empty()) {
    log_modbus_->warn("take tare refused: {}", why);
    log_refusal("zero_out_of_range", "modbus", why);
  }
  if (ex) return ex;
  if (density >= 0)
    if (const int refused = write_density(static_cast<std::uint16_t>(density))) return refused;
  std::lock_guard lk(mu_);
  for (std::size_t k = 0; k < values.size(); ++k)
    if (const int a = address + static_cast<int>(k); a != mm::kHr_density_kg_m3) take_register(a, values[k]);
  cv_.notify_all();
  return 0;
}

int Appliance::check_register(int address, std::uint16_t v, bool sealed, std::string* why) const {
  if (address == mm::kHr_command) {
    if (v == mm::kCommand_take_tare && measuring_) return MODBUS_EXCEPTION_SLAVE_OR_SERVER_BUSY;
    if (v == mm::kCommand_take_tare && sealed && view_beyond_zero_range(why)) return MODBUS_EXCEPTION_SLAVE_OR_SERVER_BUSY;
    if (v != mm::kCommand_trigger && v != mm::kCommand_take_tare && v != mm::kCommand_clear_faults)
      return MODBUS_EXCEPTION_ILLEGAL_DATA_VALUE;
  } else if (address == mm::kHr_material) {
    if (v < mm::kMaterialMin || v > mm::kMaterialMax) return MODBUS_EXCEPTION_ILLEGAL_DATA_VALUE;
    if (measuring_) return MODBUS_EXCEPTION_SLAVE_OR_SERVER_BUSY;
  }
  return 0;
}

void Appliance::take_register(int address, std::uint16_t v) {
  if (address == mm::kHr_command) {
    trigger_ |= v == mm::kCommand_trigger;
    tare_ |= v == mm::kCommand_take_tare;
    clear_ |= v == mm::kCommand_clear_faults;
  } else if (address == mm::kHr_material) {
    material_ = v;
  }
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
  } catch (const std::exception& e) {  // the store or the event log could not write
    log_modbus_->error("density write failed: {}", e.what());
    return MODBUS_EXCEPTION_SLAVE_OR_SERVER_FAILURE;
  }
  return 0;  // the loop wakes for the new set and publishes it
}

}  // namespace sw::app
