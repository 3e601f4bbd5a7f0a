#include "appliance/run_config.hpp"

#include <spdlog/spdlog.h>

#include <fstream>
#include <set>

#include "appliance/params_apply.hpp"
#include "modbus_map.hpp"
#include "sw/core/geometry/calibration.hpp"
#include "sw/core/image/error.hpp"
#include "sw/service/error.hpp"
#include "sw/service/param_set.hpp"

namespace sw::app {
namespace {

namespace mm = modbus_map;
using json = nlohmann::json;

json read_json(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw core::Error(core::ErrorCode::kIo, "cannot read config " + path);
  json j;
  try {
    j = json::parse(in);
  } catch (const std::exception& e) {
    throw core::Error(core::ErrorCode::kFormat, path + ": not JSON: " + e.what());
  }
  const std::set<std::string> known = {"camera", "lines", "calibration", "tare", "modbus", "schedule", "capture",
                                       "material", "threads", "watchdog", "log", "data_dir", "event_log", "service"};
  for (auto it = j.begin(); it != j.end(); ++it)
    if (!known.count(it.key())) throw core::Error(core::ErrorCode::kFormat, path + ": unknown key '" + it.key() + "'");
  return j;
}

void parse_modbus(const json& m, Config& c) {
  c.bind = m.value("bind", c.bind);
  c.port = m.value("port", c.port);
  if (!m.contains("rtu")) return;
  const auto& r = m["rtu"];
  c.rtu.device = r.at("device").get<std::string>();
  c.rtu.baud = r.value("baud", c.rtu.baud);
  const std::string par = r.value("parity", std::string("E"));
  c.rtu.parity = par.empty() ? 'E' : par[0];
  c.rtu.stop_bits = r.value("stop_bits", c.rtu.stop_bits);
  c.rtu.slave_id = r.value("slave_id", c.rtu.slave_id);
  c.rtu.rs485 = r.value("rs485", false);
}

// The configuration's capture and schedule keys are the parameter schema's
// (declarations/param_schema.json, "capture.*", "schedule.*"): a key left
// out takes the schema's default, and a value is checked by the schema's
// own validator, as a parameter set's is.
json declared(const json& section, const std::string& key, const std::string& path) {
  const service::Schema& schema = service::Schema::get();
  const std::string name = key.substr(key.find('.') + 1);
  json v = section.contains(name) ? section[name] : schema.find(key)->def;
  try {
    schema.check(key, v);
  } catch (const service::ServiceError& e) {
    throw core::Error(core::ErrorCode::kInvalidArgument, path + ": " + e.what());
  }
  return v;
}

void parse_capture(const json& k, const std::string& path, CaptureParams& c) {
  auto get = [&](const char* key) { return declared(k, key, path).get<double>(); };
  c.settle_ns = static_cast<std::int64_t>(get("capture.settle_ms") * 1e6);
  c.pulse_ns = static_cast<std::int64_t>(get("capture.pulse_us") * 1e3);
  c.timeout_ns = static_cast<std::int64_t>(get("capture.timeout_ms") * 1e6);
  c.skew_limit_ns = static_cast<std::int64_t>(get("capture.skew_limit_us") * 1e3);
  c.retries = declared(k, "capture.retries", path).get<int>();
  c.led_max_duty = get("capture.led_max_duty");
}

void parse_log(const json& l, Config& c) {
  c.log_level = l.value("level", c.log_level);
  if (l.contains("modules"))
    for (auto it = l["modules"].begin(); it != l["modules"].end(); ++it) c.module_levels[it.key()] = it.value().get<std::string>();
}

Config parse(const json& j, const std::string& path) {
  Config c;
  auto need = [&](const char* key) {
    if (!j.contains(key)) throw core::Error(core::ErrorCode::kFormat, path + ": missing key '" + key + "'");
    return j[key];
  };
  c.raw = j;
  c.camera = need("camera").get<std::string>();
  c.data_dir = need("data_dir").get<std::string>();
  c.event_log = j.value("event_log", c.data_dir + "/events.log");
  if (j.contains("service")) {
    const auto& s = j["service"];
    c.service_device = s.value("device", std::string());
    c.service_serial.baud = s.value("baud", 115200);
    c.seal_key_sha256 = s.value("seal_key_sha256", std::string());
  }
  c.lines = j.value("lines", c.lines);
  c.calibration = need("calibration").get<std::string>();
  if (j.contains("tare")) {
    c.tare_left = j["tare"].at("left").get<std::string>();
    c.tare_right = j["tare"].at("right").get<std::string>();
  }
  if (j.contains("modbus")) parse_modbus(j["modbus"], c);
  const json none = json::object();
  const json& schedule = j.contains("schedule") ? j["schedule"] : none;
  c.period_s = declared(schedule, "schedule.period_s", path).get<double>();
  c.on_gate_closed = declared(schedule, "schedule.on_gate_closed", path).get<bool>();
  if (j.contains("log")) parse_log(j["log"], c);
  parse_capture(j.contains("capture") ? j["capture"] : none, path, c.capture);
  c.material = j.value("material", c.material);
  c.threads = j.value("threads", c.threads);
  if (j.contains("watchdog")) c.stall_s = j["watchdog"].value("stall_s", c.stall_s);
  return c;
}

void check_ranges(const Config& c, const std::string& path) {
  auto range = [&](bool ok, const std::string& what) {
    if (!ok) throw core::Error(core::ErrorCode::kInvalidArgument, path + ": " + what);
  };
  range(c.port > 0 && c.port < 65536, "modbus.port must be 1..65535");
  if (!c.rtu.device.empty()) {
    range(c.rtu.parity == 'N' || c.rtu.parity == 'E' || c.rtu.parity == 'O', "modbus.rtu.parity must be N, E or O");
    range(c.rtu.stop_bits == 1 || c.rtu.stop_bits == 2, "modbus.rtu.stop_bits must be 1 or 2");
    range(c.rtu.slave_id >= 1 && c.rtu.slave_id <= 247, "modbus.rtu.slave_id must be 1..247");
    range(c.rtu.baud >= 1200 && c.rtu.baud <= 921600, "modbus.rtu.baud must be 1200..921600");
  }
  range(c.material >= mm::kMaterialMin && c.material <= mm::kMaterialMax, "material must be 0..2");
  range(c.threads >= 1 && c.threads <= 64, "threads must be 1..64");
  range(c.stall_s > 0, "watchdog.stall_s must be > 0");
  range(c.seal_key_sha256.empty() || (c.seal_key_sha256.size() == 64 &&
                                      c.seal_key_sha256.find_first_not_of("0123456789abcdef") == std::string::npos),
        "service.seal_key_sha256 must be 64 lower-case hex digits (sha256sum of the key)");
  for (const auto& [m, lv] : c.module_levels) {
    range(m == "app" || m == "capture" || m == "measure" || m == "modbus", "log.modules: unknown module '" + m + "'");
    range(spdlog::level::from_str(lv) != spdlog::level::off || lv == "off", "log level '" + lv + "' unknown");
  }
  range(spdlog::level::from_str(c.log_level) != spdlog::level::off || c.log_level == "off", "log.level unknown");
}

}  // namespace

Config load_config(const std::string& path) {
  const json j = read_json(path);
  Config c;
  try {
    c = parse(j, path);
  } catch (const json::exception& e) {
    throw core::Error(core::ErrorCode::kFormat, path + ": " + e.what());
  }
  check_ranges(c, path);
  return c;
}

service::ParamSet factory_set(const Config& c) {
  service::ParamSet p = with_calibration(service::ParamSet::defaults(), core::read_calibration(c.calibration));
  const auto ms = [](std::int64_t ns) { return static_cast<double>(ns) / 1e6; };
  const auto us = [](std::int64_t ns) { return static_cast<double>(ns) / 1e3; };
  p = p.with("capture.settle_ms", ms(c.capture.settle_ns)).with("capture.pulse_us", us(c.capture.pulse_ns));
  p = p.with("capture.timeout_ms", ms(c.capture.timeout_ns)).with("capture.skew_limit_us", us(c.capture.skew_limit_ns));
  p = p.with("capture.retries", c.capture.retries).with("capture.led_max_duty", c.capture.led_max_duty);
  p = p.with("schedule.period_s", c.period_s).with("schedule.on_gate_closed", c.on_gate_closed);
  p = p.with("materials.default", c.material);
  p = p.with("modbus.slave_id", c.rtu.slave_id).with("modbus.baud", c.rtu.baud);
  p = p.with("modbus.parity", std::string(1, c.rtu.parity));
  p.id = "factory";
  return p;
}

}  // namespace sw::app
