#pragma once
// The configuration of `stereoweighd run` (docs/run_config.md): one declared
// schema (declarations/run_config.json) checked by the parameter sets'
// validator, at start, before anything touches hardware.
#include <nlohmann/json.hpp>

#include <map>
#include <string>
#include <vector>

#include "modbus/modbus_server.hpp"
#include "sw/hal/serial_port.hpp"
#include "sw/service/param_set.hpp"

namespace sw::app {

// Exit codes of `run` (documented in the README).
inline constexpr int kExitConfig = 20;    // the configuration is invalid
inline constexpr int kExitHardware = 21;  // a backend could not be opened
inline constexpr int kExitModbus = 22;    // the Modbus port could not be opened
inline constexpr int kExitStore = 23;     // the data directory (parameter store, event log) cannot be used
inline constexpr int kExitService = 24;   // the service port could not be opened
inline constexpr int kExitReboot = 75;    // asked to restart over the service port (systemd restarts it)

struct Config {
  std::string camera, lines, calibration, tare_left, tare_right;  // tare empty: none at start
  std::string bind;
  int port = 0;
  ModbusServer::Rtu rtu;  // device empty: no RTU
  int threads = 1;
  double stall_s = 0;
  std::string log_level;
  std::map<std::string, std::string> module_levels;  // e.g. {"modbus": "debug"}
  std::string data_dir, event_log;
  std::string service_device;  // empty: no service port
  hal::SerialSettings service_serial;
  std::string seal_key_sha256;
  nlohmann::json seeds = nlohmann::json::object();  // parameter-set key -> value, for the first set
};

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
