// The appliance loop: capture, measure, publish; on a period and on Modbus
// commands, one measurement at a time, faults counted and reported, the
// previous good result kept in force.
#include "run_cmd.hpp"

#include <signal.h>
#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>

#include <nlohmann/json.hpp>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <mutex>

#include "capture.hpp"
#include "measurer.hpp"
#include "modbus_map.hpp"
#include "modbus_server.hpp"
#include "params_apply.hpp"
#include "service_handlers.hpp"
#include "service_server.hpp"
#include "settings_keeper.hpp"
#include "sw/core/image/error.hpp"
#include "sw/core/image/png_io.hpp"
#include "sw/hal/camera.hpp"
#include "sw/hal/lines.hpp"
#include "thread_pool.hpp"
#include "watchdog.hpp"
#include "pictures.hpp"
#include "sw/version.hpp"
#include "sw/service/error.hpp"
#include <optional>
#include <deque>
#include <future>

namespace sw::app {
namespace {

namespace mm = modbus_map;
using json = nlohmann::json;

// Exit codes of `run` (documented in the README).
constexpr int kExitConfig = 20;    // the configuration is invalid
constexpr int kExitHardware = 21;  // a backend could not be opened
constexpr int kExitModbus = 22;    // the Modbus port could not be opened
constexpr int kExitStore = 23;     // the data directory (parameter store, event log) cannot be used
constexpr int kExitService = 24;   // the service port could not be opened
constexpr int kExitReboot = 75;    // asked to restart over the service port (systemd: Restart=always)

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
  json raw;  // the file, for the factory parameter set
};

// Validated at start: unknown keys and values out of range are refused
// with the key named, before anything touches hardware.
Config load_config(const std::string& path) {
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
  Config c;
  auto need = [&](const char* key) {
    if (!j.contains(key)) throw core::Error(core::ErrorCode::kFormat, path + ": missing key '" + key + "'");
    return j[key];
  };
  try {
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
    if (j.contains("modbus")) {
      const auto& m = j["modbus"];
      c.bind = m.value("bind", c.bind);
      c.port = m.value("port", c.port);
      if (m.contains("rtu")) {
        const auto& r = m["rtu"];
        c.rtu.device = r.at("device").get<std::string>();
        c.rtu.baud = r.value("baud", c.rtu.baud);
        const std::string par = r.value("parity", std::string("E"));
        c.rtu.parity = par.empty() ? 'E' : par[0];
        c.rtu.stop_bits = r.value("stop_bits", c.rtu.stop_bits);
        c.rtu.slave_id = r.value("slave_id", c.rtu.slave_id);
        c.rtu.rs485 = r.value("rs485", false);
      }
    }
    if (j.contains("schedule")) {
      c.period_s = j["schedule"].value("period_s", 0.0);
      c.on_gate_closed = j["schedule"].value("on_gate_closed", false);
    }
    if (j.contains("log")) {
      c.log_level = j["log"].value("level", c.log_level);
      if (j["log"].contains("modules"))
        for (auto it = j["log"]["modules"].begin(); it != j["log"]["modules"].end(); ++it)
          c.module_levels[it.key()] = it.value().get<std::string>();
    }
    if (j.contains("capture")) {
      const auto& k = j["capture"];
      c.capture.settle_ns = static_cast<std::int64_t>(k.value("settle_ms", 5.0) * 1e6);
      c.capture.pulse_ns = static_cast<std::int64_t>(k.value("pulse_us", 100.0) * 1e3);
      c.capture.timeout_ns = static_cast<std::int64_t>(k.value("timeout_ms", 1000.0) * 1e6);
      c.capture.skew_limit_ns = static_cast<std::int64_t>(k.value("skew_limit_us", 200.0) * 1e3);
      c.capture.retries = k.value("retries", 2);
      c.capture.led_max_duty = k.value("led_max_duty", 0.5);
    }
    c.material = j.value("material", c.material);
    c.threads = j.value("threads", c.threads);
    if (j.contains("watchdog")) c.stall_s = j["watchdog"].value("stall_s", c.stall_s);
  } catch (const json::exception& e) {
    throw core::Error(core::ErrorCode::kFormat, path + ": " + e.what());
  }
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
  range(c.period_s >= 0 && c.period_s <= 86400, "schedule.period_s must be 0..86400");
  range(c.capture.retries >= 0 && c.capture.retries <= 10, "capture.retries must be 0..10");
  range(c.capture.led_max_duty > 0 && c.capture.led_max_duty <= 1, "capture.led_max_duty must be in (0, 1]");
  range(c.capture.timeout_ns > 0 && c.capture.skew_limit_ns >= 0, "capture times must be positive");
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
  return c;
}

std::atomic<bool> g_stop{false};

// One logger per module, to stderr (journald reads it), levels from the config.
std::shared_ptr<spdlog::logger> module_logger(const std::string& name) {
  auto l = spdlog::get(name);
  return l ? l : spdlog::stderr_logger_mt(name);
}

void apply_log_levels(const Config& c) {
  for (const char* m : {"app", "capture", "measure", "modbus"}) {
    auto l = module_logger(m);
    const auto it = c.module_levels.find(m);
    l->set_level(spdlog::level::from_str(it != c.module_levels.end() ? it->second : c.log_level));
  }
}

// The first parameter set of a box: the configuration's calibration and
// settings, defaults for the rest. Used once, when the store is empty.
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

class Appliance : public ApplianceHooks {
 public:
  explicit Appliance(const Config& c)
      : c_(c), pool_(c.threads), wd_(static_cast<std::int64_t>(c.stall_s * 1e9)),
        keeper_({c.data_dir, c.event_log, c.seal_key_sha256}) {}

  int run() {
    std::string err;
    clock_ = hal::make_clock("monotonic");
    camera_ = hal::make_camera(c_.camera, *clock_, err);
    if (!camera_) return fail(kExitHardware, err);
    lines_ = hal::make_lines(c_.lines, *clock_, err);
    if (!lines_) return fail(kExitHardware, err);
    service::ParamSet factory;
    try {
      factory = factory_set(c_);
    } catch (const std::exception& e) {
      return fail(kExitConfig, std::string("factory parameter set: ") + e.what());
    }
    try {
      set_ = keeper_.open(factory);
    } catch (const std::exception& e) {
      return fail(kExitStore, "data directory " + c_.data_dir + ": " + e.what());
    }
    const auto id = keeper_.identity();
    log_app_->info("parameter set '{}' ({}, generation {}), audit counter {}, {}", id.set_id, id.set_state,
                   id.generation, id.audit_counter, id.sealed ? "sealed" : "unsealed");
    keeper_.on_apply([this](const service::ParamSet& p) {
      std::lock_guard lk(mu_);
      pending_ = p;
      cv_.notify_all();
    });
    material_ = set_.i("materials.default");
    build_measurer();
    capture_ = std::make_unique<CaptureCycle>(*camera_, *lines_, *clock_, capture_of(set_));
    pub_.material_index = static_cast<std::uint16_t>(material_);
    server_ = std::make_unique<ModbusServer>(c_.bind, c_.port, [this](int a, std::uint16_t v) { return on_write(a, v); });
    publish_status();  // the first client reads the real status (tare missing, sealed), not zeros
    if (!server_->start(err)) return fail(kExitModbus, err);
    if (!c_.rtu.device.empty()) {
      ModbusServer::Rtu rtu = c_.rtu;
      rtu.baud = set_.i("modbus.baud");
      rtu.parity = set_.s("modbus.parity")[0];
      rtu.slave_id = set_.i("modbus.slave_id");
      if (!server_->start_rtu(rtu, err)) return fail(kExitModbus, err);
      if (!err.empty()) log_modbus_->warn("{}", err);
      log_modbus_->info("modbus rtu on {} ({} baud, parity {}, {} stop, slave {})", rtu.device, rtu.baud, rtu.parity,
                        rtu.stop_bits, rtu.slave_id);
    }
    if (!c_.service_device.empty()) {
      register_service_handlers(service_, keeper_, *this, {build::kVersion, build::kGitHash});
      if (!service_.start(c_.service_device, c_.service_serial, err)) return fail(kExitService, "service port: " + err);
      log_app_->info("service port on {} ({} baud)", c_.service_device, c_.service_serial.baud);
    }
    publish_status();
    log_app_->info("stereoweighd running: camera {}, lines {}, modbus tcp {}:{}, period {} s", camera_->describe(),
                   lines_->describe(), c_.bind, c_.port, set_.f64("schedule.period_s"));
    wd_.start();
    loop();
    wd_.stop();
    service_.stop();
    server_->stop();
    log_app_->info("stereoweighd stopped");
    return exit_code_;
  }

  // ApplianceHooks (service port thread)
  bool trigger() override {
    std::lock_guard lk(mu_);
    trigger_ = true;
    cv_.notify_all();
    return true;
  }
  Result last_result() override {
    std::lock_guard lk(mu_);
    const Published& p = published_;
    return {p.seq, p.capture_time_ms, p.volume_m3, p.mass_kg, p.level_m, p.quality, p.status, p.fault_code};
  }
  std::uint32_t uptime_s() override {
    return static_cast<std::uint32_t>(std::chrono::duration_cast<std::chrono::seconds>(
                                          std::chrono::steady_clock::now() - started_).count());
  }
  std::string image_png(int kind, std::uint32_t* seq) override {
    std::lock_guard lk(pic_mu_);
    if (kind >= 6) {  // the last raw capture
      *seq = cap_seq_;
      if (cap_seq_ == 0) return {};
      auto& png = cap_png_[kind - 6];
      if (png.empty()) png = encode_gray_png(kind == 6 ? cap_l_ : cap_r_, c_.data_dir);
      return png;
    }
    *seq = pic_seq_;
    if (!pic_) return {};
    auto& png = png_cache_[kind];
    if (png.empty()) png = encode_picture(*pic_, kind, c_.data_dir);
    return png;
  }
  std::string selftest(bool* ok) override;
  TareReport take_tare(int count) override;
  SphereReport check_sphere() override;
  CaptureReport capture_raw() override;
  void reboot() override {
    log_app_->info("restart requested over the service port");
    exit_code_ = kExitReboot;
    g_stop = true;
    cv_.notify_all();
  }

 private:
  int fail(int code, const std::string& why) {
    log_app_->error("{}", why);
    return code;
  }

  // The stored tare of the set in force; else, for replay and demos, the
  // tare pair named in the configuration (taken anew at every start, never
  // stored).
  void build_measurer() {
    measurer_ = std::make_unique<Measurer>(calibration_of(set_), pool_, measurer_settings_of(set_));
    std::string why;
    if (auto t = keeper_.load_tare(&why)) {
      try {
        measurer_->set_tare_map(std::move(*t));
        log_measure_->info("stored tare {}... in force", set_.s("tare.sha256").substr(0, 16));
      } catch (const core::Error& e) {
        log_measure_->warn("stored tare refused: {}", e.what());
      }
    } else if (!set_.s("tare.sha256").empty()) {
      log_measure_->warn("{}: take a tare (command 2) with the hopper empty", why);
    }
    if (!measurer_->has_tare() && !c_.tare_left.empty()) {
      try {
        measurer_->set_tare(core::read_png_gray(c_.tare_left), core::read_png_gray(c_.tare_right));
      } catch (const core::Error& e) {
        log_measure_->warn("tare from the configuration refused: {}", e.what());
      }
    }
  }

  // Loop thread: a set that came into force (service port, Modbus) is applied
  // between cycles. A new calibration or matcher needs a new tare.
  void apply_pending() {
    std::optional<service::ParamSet> p;
    {
      std::lock_guard lk(mu_);
      p.swap(pending_);
    }
    if (!p) return;
    const bool rebuild = changes_measuring(set_, *p);
    set_ = *p;
    if (rebuild) {
      build_measurer();
      log_measure_->info("parameter set '{}' in force: measurer rebuilt", set_.id);
    } else {
      log_measure_->info("parameter set '{}' in force", set_.id);
    }
    std::lock_guard lk(mu_);  // selftest() uses capture_ from the service thread
    capture_ = std::make_unique<CaptureCycle>(*camera_, *lines_, *clock_, capture_of(set_));
  }

  // Runs on the Modbus thread: validate, queue, answer.
  int on_write(int address, std::uint16_t v) {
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
  int write_density(std::uint16_t v) {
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

  // Loop thread only: pub_ is the loop's; published_ the copy others read.
  void publish_status() {
    const Identity id = keeper_.identity();
    std::lock_guard lk(mu_);
    std::uint16_t s = pub_.status & static_cast<std::uint16_t>(~(mm::kStatus_measuring | mm::kStatus_tare_missing |
                                                                 mm::kStatus_sealed | mm::kStatus_params_trial));
    if (measuring_) s |= mm::kStatus_measuring;
    if (!measurer_->has_tare()) s |= mm::kStatus_tare_missing;
    if (id.sealed) s |= mm::kStatus_sealed;
    if (id.set_state == "trial") s |= mm::kStatus_params_trial;
    pub_.status = s;
    pub_.param_generation = static_cast<std::uint32_t>(id.generation);
    pub_.param_checksum = static_cast<std::uint32_t>(id.set_sha256[0]) << 24 | static_cast<std::uint32_t>(id.set_sha256[1]) << 16 |
                          static_cast<std::uint32_t>(id.set_sha256[2]) << 8 | id.set_sha256[3];
    pub_.audit_counter = static_cast<std::uint32_t>(id.audit_counter);
    pub_.density_kg_m3 = static_cast<std::uint16_t>(std::lround(set_.f64(density_key(material_))));
    published_ = pub_;
    server_->publish(pub_);
  }

  void set_fault(std::uint16_t code, std::uint16_t bit, std::uint32_t* counter) {
    if (counter) ++*counter;
    log_capture_->warn("fault {}", code);
    pub_.fault_code = code;
    pub_.status = static_cast<std::uint16_t>((pub_.status & ~kCycleBits) | bit | mm::kStatus_fault);
  }

  static constexpr std::uint16_t kCycleBits = mm::kStatus_fault | mm::kStatus_camera_timeout | mm::kStatus_sync_skew |
                                              mm::kStatus_dark_frame | mm::kStatus_frozen_frame | mm::kStatus_low_quality |
                                              mm::kStatus_inconsistent;

  void cycle(bool take_tare) {
    const auto t_capture = std::chrono::system_clock::now();
    CaptureOutcome o = capture_->capture();
    // Pairs discarded for skew count even when a later retry succeeds.
    pub_.count_sync_skew += static_cast<std::uint32_t>(o.skew_discarded);
    struct FaultRow {
      CaptureFault fault;
      std::uint16_t code, bit;
      std::uint32_t Published::*counter;  // null: already counted (skew, above)
    };
    static constexpr FaultRow kFaults[] = {
        {CaptureFault::kTimeout, mm::kFault_camera_timeout, mm::kStatus_camera_timeout, &Published::count_camera_timeout},
        {CaptureFault::kLines, mm::kFault_camera_timeout, mm::kStatus_camera_timeout, &Published::count_camera_timeout},
        {CaptureFault::kSkew, mm::kFault_sync_skew, mm::kStatus_sync_skew, nullptr},
        {CaptureFault::kDark, mm::kFault_dark_frame, mm::kStatus_dark_frame, &Published::count_dark_frame},
        {CaptureFault::kFrozen, mm::kFault_frozen_frame, mm::kStatus_frozen_frame, &Published::count_frozen_frame},
    };
    for (const FaultRow& f : kFaults)
      if (f.fault == o.fault) {
        set_fault(f.code, f.bit, f.counter ? &(pub_.*f.counter) : nullptr);
        return;
      }
    try {
      if (take_tare) {
        measurer_->set_tare(o.pair.left.image, o.pair.right.image);
        pub_.status = static_cast<std::uint16_t>(pub_.status & ~kCycleBits);
        pub_.fault_code = 0;
        try {
          keeper_.store_tare(measurer_->tare(), "modbus");
          log_measure_->info("tare taken and stored");
        } catch (const std::exception& e) {
          log_measure_->warn("tare taken but not stored (lost at the next restart): {}", e.what());
        }
        return;
      }
      if (!measurer_->has_tare()) {
        pub_.fault_code = mm::kFault_tare_missing;
        pub_.status |= mm::kStatus_fault;
        return;
      }
      const core::Material material = material_of(set_, material_);
      Measurement m = measurer_->measure(o.pair.left.image, o.pair.right.image, material);
      ++pub_.seq;
      ++pub_.measurements_total;
      pub_.capture_time_ms = static_cast<std::uint64_t>(
          std::chrono::duration_cast<std::chrono::milliseconds>(t_capture.time_since_epoch()).count());
      pub_.volume_m3 = static_cast<float>(m.volume.volume_m3);
      pub_.mass_kg = static_cast<float>(m.mass.mass_kg);
      pub_.level_m = static_cast<float>(m.volume.max_height_m);
      pub_.quality = static_cast<float>(m.volume.valid_fraction);
      pub_.material_index = static_cast<std::uint16_t>(material_);
      pub_.volume_u_m3 = static_cast<float>(m.volume.volume_u_m3);
      pub_.mass_u_kg = static_cast<float>(m.volume.volume_u_m3 * material.density_kg_m3);
      pub_.inconsistency = static_cast<std::uint16_t>(m.volume.inconsistent);
      if (m.volume.valid()) {
        pub_.fault_code = 0;
        pub_.status = static_cast<std::uint16_t>((pub_.status & ~kCycleBits & ~mm::kStatus_valid) | mm::kStatus_valid);
        good_cycle_ = true;
      } else {  // figures published, never as valid
        const auto reasons = core::reason_names(m.volume.inconsistent);
        std::string why;
        for (const auto& r : reasons) why += (why.empty() ? "" : ", ") + r;
        log_measure_->warn("measurement inconsistent: {}", why);
        set_fault(mm::kFault_inconsistent, mm::kStatus_inconsistent, &pub_.count_inconsistent);
        pub_.status = static_cast<std::uint16_t>(pub_.status & ~mm::kStatus_valid);
      }
      std::lock_guard pk(pic_mu_);
      pic_ = std::make_unique<Pictures>(Pictures{std::move(o.pair.left.image), std::move(o.pair.right.image), std::move(m)});
      pic_seq_ = pub_.seq;
      png_cache_.clear();
    } catch (const core::Error& e) {
      log_measure_->warn("measurement refused: {}", e.what());
      set_fault(mm::kFault_measure_refused, mm::kStatus_low_quality, &pub_.count_measure_failed);
    }
  }

  void loop() {
    auto next = std::chrono::steady_clock::now();
    while (!g_stop) {
      wd_.beat();
      apply_pending();
      const double period_s = set_.f64("schedule.period_s");
      const bool on_gate = set_.b("schedule.on_gate_closed");
      bool do_tare = false, do_measure = false;
      std::deque<std::function<void()>> jobs;
      {
        std::unique_lock lk(mu_);
        const auto wake = period_s > 0 ? std::min(next, std::chrono::steady_clock::now() + std::chrono::milliseconds(200))
                                       : std::chrono::steady_clock::now() + std::chrono::milliseconds(200);
        cv_.wait_until(lk, wake,
                       [this] { return trigger_ || tare_ || clear_ || g_stop || pending_.has_value() || !jobs_.empty(); });
        jobs.swap(jobs_);
        if (clear_) {
          clear_ = false;
          pub_.count_camera_timeout = pub_.count_sync_skew = pub_.count_dark_frame = pub_.count_frozen_frame =
              pub_.count_measure_failed = 0;
          pub_.fault_code = 0;
          pub_.status = static_cast<std::uint16_t>(pub_.status & ~kCycleBits);
        }
        bool gate_edge = false;
        if (on_gate) {
          const auto closed = lines_->get(hal::Input::kGateClosed);
          gate_edge = closed && *closed && !gate_was_closed_;
          if (closed) gate_was_closed_ = *closed;
          if (gate_edge) log_capture_->info("hopper gate closed: measuring");
        }
        const bool due = (period_s > 0 && std::chrono::steady_clock::now() >= next) || gate_edge;
        do_tare = tare_;
        do_measure = trigger_ || due;
        tare_ = trigger_ = false;
        if (due && !gate_edge) next += std::chrono::microseconds(static_cast<std::int64_t>(period_s * 1e6));
        if (due && next < std::chrono::steady_clock::now()) next = std::chrono::steady_clock::now();
        measuring_ = do_tare || do_measure || !jobs.empty();
      }
      publish_status();
      if (g_stop) break;
      for (auto& job : jobs) job();  // service-port work that captures (tare survey, sphere check)
      if (do_tare) cycle(true);
      if (do_measure) cycle(false);
      if (good_cycle_) {
        good_cycle_ = false;
        keeper_.on_good_cycle();
      }
      {
        std::lock_guard lk(mu_);
        measuring_ = false;
      }
      publish_status();
    }
  }

  Config c_;
  ThreadPool pool_;
  Watchdog wd_;
  SettingsKeeper keeper_;
  ServiceServer service_;
  service::ParamSet set_;                     // the set in force (loop thread)
  std::optional<service::ParamSet> pending_;  // under mu_
  std::deque<std::function<void()>> jobs_;    // under mu_: run by the loop between cycles
  std::unique_ptr<hal::Clock> clock_;
  std::unique_ptr<hal::CameraPair> camera_;
  std::unique_ptr<hal::Lines> lines_;
  std::unique_ptr<Measurer> measurer_;
  std::unique_ptr<CaptureCycle> capture_;
  std::unique_ptr<ModbusServer> server_;
  Published pub_, published_;
  std::mutex mu_;
  std::condition_variable cv_;
  bool trigger_ = false, tare_ = false, clear_ = false, measuring_ = false, gate_was_closed_ = false;
  bool good_cycle_ = false;
  std::shared_ptr<spdlog::logger> log_app_ = module_logger("app"), log_capture_ = module_logger("capture"),
                                  log_measure_ = module_logger("measure"), log_modbus_ = module_logger("modbus");
  int material_ = 1;
  int exit_code_ = 0;
  std::chrono::steady_clock::time_point started_ = std::chrono::steady_clock::now();
  std::mutex pic_mu_;
  std::unique_ptr<Pictures> pic_;
  std::uint32_t pic_seq_ = 0;
  std::map<int, std::string> png_cache_;
  core::Gray8 cap_l_, cap_r_;  // the last raw capture (under pic_mu_)
  std::uint32_t cap_seq_ = 0;
  std::string cap_png_[2];
};

// Runs f on the loop thread (which owns the camera and the measurer) and
// waits for it; its exception comes back here.
template <typename F>
auto on_loop(std::mutex& mu, std::condition_variable& cv, std::deque<std::function<void()>>& jobs, F f, int timeout_s) {
  using R = decltype(f());
  auto task = std::make_shared<std::packaged_task<R()>>(std::move(f));
  auto fut = task->get_future();
  {
    std::lock_guard lk(mu);
    jobs.emplace_back([task] { (*task)(); });
  }
  cv.notify_all();
  if (fut.wait_for(std::chrono::seconds(timeout_s)) != std::future_status::ready)
    throw service::ServiceError(service::Err::k_busy, "the box did not get to it within " + std::to_string(timeout_s) + " s");
  return fut.get();
}

ApplianceHooks::TareReport Appliance::take_tare(int count) {
  return on_loop(mu_, cv_, jobs_, [this, count] {
    std::vector<hal::FramePair> pairs;
    for (int i = 0; i < count; ++i) {
      CaptureOutcome o = capture_->capture();
      if (o.fault != CaptureFault::kNone)
        throw service::ServiceError(service::Err::k_busy, "capture " + std::to_string(i + 1) + " of " + std::to_string(count) +
                                                              " failed (fault " + std::to_string(static_cast<int>(o.fault)) +
                                                              "): see diag status");
      pairs.push_back(std::move(o.pair));
    }
    std::vector<std::pair<const core::Gray8*, const core::Gray8*>> views;
    for (const auto& p : pairs) views.emplace_back(&p.left.image, &p.right.image);
    core::TareSurvey s;
    try {
      s = measurer_->set_tare_median(views);
    } catch (const core::Error& e) {
      throw service::ServiceError(service::Err::k_out_of_range, e.what());
    }
    const service::ParamSet set = keeper_.store_tare(measurer_->tare(), "service");
    log_measure_->info("tare from {} captures: camera {:.4f} m above the reference, tilt {:.2f} deg, coverage {:.1f} %",
                       count, s.camera_height_m, s.tilt_deg, 100 * s.coverage);
    return TareReport{set.id, s.camera_height_m, s.tilt_deg, s.coverage, count};
  }, 10 + 10 * count);
}

ApplianceHooks::CaptureReport Appliance::capture_raw() {
  return on_loop(mu_, cv_, jobs_, [this] {
    CaptureOutcome o = capture_->capture();
    if (o.fault != CaptureFault::kNone)
      throw service::ServiceError(service::Err::k_busy, "capture failed (fault " + std::to_string(static_cast<int>(o.fault)) +
                                                            "): see diag status");
    std::lock_guard pk(pic_mu_);
    cap_l_ = std::move(o.pair.left.image);
    cap_r_ = std::move(o.pair.right.image);
    cap_png_[0].clear();
    cap_png_[1].clear();
    ++cap_seq_;
    return CaptureReport{cap_seq_, cap_l_.width(), cap_l_.height()};
  }, 15);
}

ApplianceHooks::SphereReport Appliance::check_sphere() {
  return on_loop(mu_, cv_, jobs_, [this] {
    const std::uint32_t before = pub_.seq;
    cycle(false);
    if (pub_.seq == before)
      throw service::ServiceError(service::Err::k_busy, "the measurement failed (fault " + std::to_string(pub_.fault_code) +
                                                            "): see diag status");
    std::lock_guard pk(pic_mu_);
    core::SphereFit f;
    try {
      f = measurer_->fit_reference_sphere(pic_->m);
    } catch (const core::Error& e) {
      throw service::ServiceError(service::Err::k_not_found, std::string("no sphere in view: ") + e.what());
    }
    return SphereReport{2 * f.radius_m, f.rms_m, f.points, pub_.seq};
  }, 60);
}

std::string Appliance::selftest(bool* ok) {
  // Exercises the hardware path once without measuring: LED and trigger
  // lines, both cameras, their sync skew and the exposure (mean level).
  std::lock_guard lk(mu_);
  if (measuring_) throw service::ServiceError(service::Err::k_busy, "measuring: try again in a moment");
  CaptureOutcome o = capture_->capture();
  nlohmann::json r;
  r["capture"] = o.fault == CaptureFault::kNone ? "ok" : "failed";
  r["fault"] = static_cast<int>(o.fault);
  r["skew_us"] = o.fault == CaptureFault::kNone ? static_cast<double>(std::abs(o.pair.left.timestamp_ns - o.pair.right.timestamp_ns)) / 1e3 : -1.0;
  r["skew_limit_us"] = set_.f64("capture.skew_limit_us");
  if (o.fault == CaptureFault::kNone) {
    double sum = 0;
    const core::Gray8& g = o.pair.left.image;
    for (int y = 0; y < g.height(); ++y)
      for (int x = 0; x < g.width(); ++x) sum += g.at(x, y);
    r["mean_level"] = sum / (1.0 * g.width() * g.height());
  }
  r["camera"] = camera_->describe();
  r["lines"] = lines_->describe();
  *ok = o.fault == CaptureFault::kNone;
  return r.dump();
}

}  // namespace

void add_run_command(CLI::App& app, int& exit_code) {
  auto path = std::make_shared<std::string>();
  CLI::App* c = app.add_subcommand("run", "the appliance: capture, measure, serve Modbus");
  c->add_option("--config", *path, "configuration file (JSON)")->required();
  c->callback([path, &exit_code] {
    Config cfg;
    try {
      cfg = load_config(*path);
    } catch (const core::Error& e) {
      spdlog::error("config: {}", e.what());
      exit_code = kExitConfig;
      return;
    }
    apply_log_levels(cfg);
    // SIGTERM / SIGINT end the loop cleanly (systemd stop, Ctrl-C).
    struct sigaction sa {};
    sa.sa_handler = [](int) { g_stop = true; };
    sigaction(SIGTERM, &sa, nullptr);
    sigaction(SIGINT, &sa, nullptr);
    try {
      Appliance a(cfg);
      exit_code = a.run();
      g_stop = false;
    } catch (const core::Error& e) {
      spdlog::error("{}", e.what());
      exit_code = kExitHardware;
    }
  });
}

}  // namespace sw::app
