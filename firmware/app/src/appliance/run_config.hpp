#pragma once
// The configuration of `stereoweighd run` (README, "Configuration"): read
// and checked at start, before anything touches hardware; unknown keys and
// values out of range are refused with the key named.
#include <nlohmann/json.hpp>

#include <map>
#include <string>

#include "appliance/capture.hpp"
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
  std::string camera = "replay:", lines = "sim", calibration, tare_left, tare_right;
  std::string bind = "127.0.0.1";
  int port = 1502;
  ModbusServer::Rtu rtu;  // device empty: no RTU
  double period_s = 0;  // 0: on command only
  bool on_gate_closed = false;  // measure when the hopper gate input closes
  CaptureParams capture;
  int material = 1;
  int threads = 2;
  double stall_s = 20;
  std::string log_level = "info";
  std::map<std::string, std::string> module_levels;  // e.g. {"modbus": "debug"}
  std::string data_dir, event_log;
  std::string service_device;
  hal::SerialSettings service_serial;
  std::string seal_key_sha256;
  nlohmann::json raw;  // the file, for the factory parameter set
};

// Throws core::Error (kIo, kFormat, kInvalidArgument) naming the key.
[[nodiscard]] Config load_config(const std::string& path);

// The first parameter set of a box: the configuration's calibration and
// settings, defaults for the rest. Used once, when the store is empty.
[[nodiscard]] service::ParamSet factory_set(const Config& c);

}  // namespace sw::app
