#include "appliance/run_config.hpp"

#include <fstream>
#include <thread>

#include "appliance/logging.hpp"
#include "appliance/params_apply.hpp"
#include "run_config_decl.hpp"
#include "sw/core/geometry/calibration.hpp"
#include "sw/core/error.hpp"
#include "sw/service/files.hpp"
#include "sw/service/sha256.hpp"

namespace sw::app {
namespace {

using json = nlohmann::json;

const service::Schema& run_schema() {
  static const service::Schema s(json::parse(decl::kRunConfigJson));
  return s;
}

json read_json(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw core::Error(core::ErrorCode::kIo, "cannot read config " + path);
  try {
    return json::parse(in);
  } catch (const std::exception& e) {
    throw core::Error(core::ErrorCode::kFormat, path + ": not JSON: " + e.what());
  }
}

// The declaration's adjustment rules: what the board can use instead.
const std::map<std::string, service::Adjuster>& adjusters() {
  static const std::map<std::string, service::Adjuster> rules = {
      {"cores", [](const json& v) {
         const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
         return json(std::min(v.get<int>(), cores));
       }},
      {"baud", [](const json& v) { return json(hal::nearest_baud(v.get<int>())); }},
  };
  return rules;
}

// Rules across keys, which a table of single fields cannot state.
void check_across(const json& v, std::vector<std::string>& notes) {
  if (v["tare.left"].get<std::string>().empty() != v["tare.right"].get<std::string>().empty())
    notes.emplace_back("tare.left and tare.right go together: give both or neither");
}

Config config_of(const json& v) {
  Config c;
  static_cast<decl::RunConfigValues&>(c) = decl::run_config_values(v);
  c.rtu = {c.modbus_rtu_device, c.modbus_rtu_baud, c.modbus_rtu_parity[0], c.modbus_rtu_stop_bits,
           c.modbus_rtu_slave_id, c.modbus_rtu_rs485};
  for (const char* m : kLogModules)
    if (const std::string lv = v.at(std::string("log.modules.") + m).get<std::string>(); !lv.empty()) c.module_levels[m] = lv;
  c.service_serial.baud = c.service_baud;
  if (c.event_log.empty()) c.event_log = c.data_dir + "/events.log";
  for (const auto& f : run_schema().fields())
    if (!f.param.empty()) c.seeds[f.param] = v.at(f.key);
  return c;
}

}  // namespace

CheckedConfig check_config(const std::string& path) {
  const service::Validated v = run_schema().validate(read_json(path), adjusters());
  if (v.status == service::Validity::kInvalid) return {v.status, {}, v.notes, {}};
  std::vector<std::string> across;
  check_across(v.values, across);
  if (!across.empty()) return {service::Validity::kInvalid, {}, across, {}};
  return {v.status, config_of(v.values), v.notes, v.values};
}

CheckedConfig load_config(const std::string& path) {
  CheckedConfig c = check_config(path);
  if (c.status != service::Validity::kInvalid) return c;
  std::string why;
  for (const auto& n : c.notes) why += (why.empty() ? "" : "; ") + n;
  throw core::Error(core::ErrorCode::kInvalidArgument, path + ": " + why);
}

std::map<std::string, std::string> metrological_items(const Config& c) {
  const auto file = [](const std::string& p) -> std::string {
    if (p.empty()) return "none";
    const auto bytes = service::read_file(p);
    return bytes ? "sha256 " + service::hex(service::sha256(*bytes)) : "missing " + p;
  };
  return {{"calibration", file(c.calibration)}, {"tare.left", file(c.tare_left)}, {"tare.right", file(c.tare_right)},
          {"camera", c.camera},                 {"data_dir", c.data_dir},       {"event_log", c.event_log},
          {"seal_key", c.service_seal_key_sha256}};
}

service::ParamSet factory_set(const Config& c) {
  service::ParamSet p = with_calibration(service::ParamSet::defaults(), core::read_calibration(c.calibration));
  for (auto it = c.seeds.begin(); it != c.seeds.end(); ++it) p = p.with(it.key(), it.value());
  p.id = "factory";
  return p;
}

}  // namespace sw::app
