#pragma once
// The configuration of `stereoweighd run` (docs/run_config.md): one declared
// schema (declarations/run_config.json) checked by the parameter sets'
// validator, at start, before anything touches hardware.
#include <nlohmann/json.hpp>

#include <map>
#include <string>
#include <vector>

#include "exit_codes.hpp"
#include "modbus/modbus_server.hpp"
#include "run_config_decl.hpp"
#include "sw/hal/serial_port.hpp"
#include "sw/service/param_set.hpp"

namespace sw::app {

// Every key of the declaration by its name (decl::RunConfigValues, generated:
// modbus.rtu.baud is modbus_rtu_baud), and what is made of them.
struct Config : decl::RunConfigValues {
  ModbusServer::Rtu rtu;                             // modbus.rtu.*; device empty: no RTU
  std::map<std::string, std::string> module_levels;  // log.modules.* that are set, e.g. {"modbus": "debug"}
  hal::SerialSettings service_serial;                // service.baud
  nlohmann::json seeds = nlohmann::json::object();   // parameter-set key -> value, for the first set
  // event_log (inherited) holds the file in use: data_dir/events.log unless given.
  std::string config_sha256;  // of the file as read (every start logs it)
};

// The configuration's metrological items: what a sealed box must start with
// as it was sealed with. Backends and paths as written, files by their
// SHA-256 (a calibration or tare image replaced under its name is a change).
[[nodiscard]] std::map<std::string, std::string> metrological_items(const Config& c);

struct CheckedConfig {
  service::Validity status = service::Validity::kInvalid;
  Config config;                   // as it will be used, unless refused
  std::vector<std::string> notes;  // what was adjusted, or every reason for refusing
  nlohmann::json values;           // every key as it will be used (dotted), unless refused
};

// The file checked against the declaration. Throws core::Error(kIo) when it
// cannot be read and kFormat when it is not JSON; a bad key or value is a
// refusal in the result, not an exception.
[[nodiscard]] CheckedConfig check_config(const std::string& path);

// check_config, with a refusal thrown as core::Error(kInvalidArgument)
// naming every key at fault.
[[nodiscard]] CheckedConfig load_config(const std::string& path);

// The first parameter set of a box: the configuration's calibration and
// seeded settings, defaults for the rest. Used once, when the store is empty.
[[nodiscard]] service::ParamSet factory_set(const Config& c);

}  // namespace sw::app
